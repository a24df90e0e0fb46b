"""The structural check: which transitions may already hold right after each reset
(symbolically, else on sampled points of the guard surface), and the cycles they form
(possible instant loops)."""
from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy

from hybrid import CompiledAutomaton
from hybrid.model import TIME, symbol

from .findings import InstantEdge, ZenoRun
from .guards import guard_at
from .tuning import BOUNDARY_TOL, HOLD_TOL, NEWTON_STEPS, SURFACE_SAMPLES


def _on_surface(a, k: int, expr: sympy.Expr) -> sympy.Expr:
    """``expr`` after k's reset and on k's guard surface (solved for one state
    variable where k's guard is linear in it); unchanged where that is impossible."""
    tk = a.transitions[k]
    gk = sympy.expand(a.expand(tk.guard.function))
    reset = {symbol(n): a.expand(e) for n, e in tk.reset}
    G = sympy.expand(expr.xreplace(reset)) if reset else sympy.expand(expr)
    if G.is_number:
        return G
    for name in a.state:
        s = symbol(name)
        if not gk.has(s):
            continue
        slope = sympy.diff(gk, s)
        if slope.has(s) or slope == 0:
            continue
        # Valid when k's reset leaves s alone or is written in the pre-jump state.
        sol = sympy.expand(s - gk / slope)      # g_k = 0 <=> s = sol
        return sympy.expand(G.xreplace({s: sol}))
    return G


def _number(a, e: sympy.Expr) -> float | None:
    if not e.is_number:
        e = a.substitute_parameters(e)
        if not e.is_number:
            return None
    try:
        return float(e)
    except (TypeError, ValueError):
        return None


def _symbolic_edge(a, k: int, m: int) -> str | None:
    """"always", "never", "boundary" or None (undecided) for k's reset then m's guard.

    "boundary": m's guard is exactly zero after k's reset and the flow of k's target
    mode drives it to fire (its rate along that flow is negative): sliding, chatter
    or an instant loop.  On the boundary with a rate >= 0 the flow leaves: "never".
    """
    tm = a.transitions[m]
    if tm.guard.either:
        return "never"        # a surface crossed either way never holds on entry
    if tm.provided is not None:
        return None
    try:
        gm = a.expand(tm.guard.function)
        value = _number(a, _on_surface(a, k, gm))
        if value is None:
            return None
        if abs(value) > HOLD_TOL:
            return "always" if value < 0 else "never"
        flow = a.mode(tm.source).flow
        rate = sympy.diff(gm, TIME) + sum(sympy.diff(gm, symbol(n)) * a.expand(f)
                                          for n, f in zip(a.state, flow))
        r = _number(a, _on_surface(a, k, rate))
    except (TypeError, ValueError, ZeroDivisionError, sympy.SympifyError):
        return None
    if r is None:
        return None
    return "boundary" if r < 0 else "never"


def _project(compiled, k, X, R, P) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps onto g_k = 0 along the state gradient; (X, converged)."""
    n = X.shape[1]
    t = np.zeros(n)
    X = X.copy()
    with np.errstate(all="ignore"):
        for _ in range(NEWTON_STEPS):
            g = guard_at(compiled, k, t, X, R, P)
            grad = np.empty_like(X)
            for j in range(X.shape[0]):
                h = 1e-6 * (1 + np.abs(X[j]))
                Xp, Xm = X.copy(), X.copy()
                Xp[j] += h
                Xm[j] -= h
                grad[j] = (guard_at(compiled, k, t, Xp, R, P)
                           - guard_at(compiled, k, t, Xm, R, P)) / (2 * h)
            norm2 = np.sum(grad ** 2, axis=0)
            step = np.where(norm2 > 0, g / np.where(norm2 > 0, norm2, 1), 0.0)
            X = X - grad * step
        g = guard_at(compiled, k, t, X, R, P)
    scale = 1 + np.max(np.abs(X), axis=0) if n else np.zeros(0)
    ok = np.isfinite(g) & (np.abs(g) <= 1e-9 * scale) & np.all(np.isfinite(X), axis=0)
    # The state just after the crossing lies on the holding side.
    return X, ok


def structural_check(compiled: CompiledAutomaton, runs: Sequence[ZenoRun], *,
                     samples: int = SURFACE_SAMPLES, seed: int = 0
                     ) -> tuple[tuple[InstantEdge, ...], tuple[tuple[str, ...], ...],
                                tuple[str, ...]]:
    """Which transitions may hold right after each reset, and the cycles they form.

    Parameters
    ----------
    compiled : CompiledAutomaton
    runs : per-run records carrying visited points per mode (``ZenoRun.points``).
    samples : surface points per transition.
    seed : seed of the choice of points.

    Returns
    -------
    edges : InstantEdge per (k, m) that may fire at once
    cycles : cycles of transition names among the edges (possible instant loops)
    notes : transitions not examined and why
    """
    a = compiled.automaton
    names = [tr.name for tr in a.transitions]
    pool: dict[str, list] = {}
    # In seed order whatever the order of ``runs`` (the choice of points is seeded).
    for run in sorted(runs, key=lambda r: (r.source, r.seed is None, r.seed or 0,
                                           r.run)):
        for mode, X, R, P in run.points:
            pool.setdefault(mode, []).append((X, R, P))
    rng = np.random.default_rng(seed)
    edges: list[InstantEdge] = []
    notes: list[str] = []
    for k, tk in enumerate(a.transitions):
        followers = compiled.transitions_from[compiled.targets[k]]
        if not followers:
            continue
        surface = None
        if tk.source in pool:
            X = np.concatenate([x for x, _, _ in pool[tk.source]]).T
            R = np.concatenate([r for _, r, _ in pool[tk.source]]).T
            P = np.concatenate([np.repeat(p.reshape(-1, 1), len(x), axis=1)
                                for x, _, p in pool[tk.source]], axis=1)
            if X.shape[1] > samples:
                pick = np.sort(rng.choice(X.shape[1], samples, replace=False))
                X, R, P = X[:, pick], R[:, pick], P[:, pick]
            Xs, ok = _project(compiled, k, X, R, P)
            if ok.any() and not tk.guard.either:
                # Only where the source mode's flow crosses into the guard.
                with np.errstate(all="ignore"):
                    rate = compiled.guard_rates[k](np.zeros(Xs.shape[1]), Xs, R, P)
                ok &= np.asarray(rate, float) <= 0
            if compiled.provided[k] is not None and ok.any():
                ok &= np.asarray(compiled.provided[k](np.zeros(Xs.shape[1]), Xs, R, P),
                                 bool)
            if ok.any():
                surface = (Xs[:, ok], R[:, ok], P[:, ok])
        for m in followers:
            how = _symbolic_edge(a, k, m)
            note = ""
            if m == k:
                note = ("the simulator does not re-fire the transition just taken while "
                        "its guard stays within the band of the surface it came through")
            if how == "never" or (how == "boundary" and m == k):
                continue
            if how in ("always", "boundary"):
                edges.append(InstantEdge(names[k], names[m], how, 1.0, "symbolic",
                                         None, note))
                continue
            if surface is None:
                notes.append(f"{names[k]} -> {names[m]}: not examined ({tk.source} "
                             f"was not visited or no point of the guard surface of "
                             f"{names[k]} was found)")
                continue
            Xs, Rs, Ps = surface
            n = Xs.shape[1]
            t = np.zeros(n)
            with np.errstate(all="ignore"):
                Z = compiled.resets[k](t, Xs, Rs, Ps)
                Xn, Rn = Z[:compiled.dim], Z[compiled.dim:]
                g = guard_at(compiled, m, t, Xn, Rn, Ps)
                allowed = np.isfinite(g)
                if compiled.provided[m] is not None:
                    allowed &= np.asarray(compiled.provided[m](t, Xn, Rn, Ps), bool)
            # Clearly holding: fires at once.  Within BOUNDARY_TOL of zero: the next
            # guard's surface is the one just crossed (fires as soon as the flow
            # pushes back: chatter, sliding or an instant loop).
            # (The simulator does not re-fire the transition just taken on its own
            # surface, so for m == k only clear holds count.)
            with np.errstate(all="ignore"):
                rate_m = np.asarray(compiled.guard_rates[m](t, Xn, Rn, Ps), float)
            clear = allowed & (g < -BOUNDARY_TOL)
            boundary = allowed & (np.abs(g) <= BOUNDARY_TOL) & (m != k) & (rate_m < 0)
            if not (clear.any() or boundary.any()):
                continue
            pick = clear if clear.any() else boundary
            i = int(np.argmax(pick))
            example = {**{s: float(v) for s, v in zip(a.state, Xs[:, i])},
                       **{r: float(v) for r, v in zip(a.registers, Rs[:, i])}}
            how = "sometimes" if clear.any() else "boundary"
            frac = float(np.mean(pick))
            edges.append(InstantEdge(names[k], names[m], how, frac, "sampled", example,
                                     note))
    cycles = _cycles([(e.after, e.fires) for e in edges])
    return tuple(edges), tuple(cycles), tuple(notes)


def _cycles(pairs: list[tuple[str, str]]) -> list[tuple[str, ...]]:
    """Elementary cycles of the graph "after k, m fires" (each found once)."""
    succ: dict[str, list[str]] = {}
    for u, v in pairs:
        succ.setdefault(u, []).append(v)
    nodes = sorted(succ)
    found = []
    for start in nodes:
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in succ.get(node, ()):
                if nxt == start:
                    found.append(tuple(path + [start]))
                elif nxt not in path and nxt > start:
                    stack.append((nxt, path + [nxt]))
    return found
