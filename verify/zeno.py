"""Zeno behaviour, chatter and instant loops, from traces and from the model.

From each run's jump times and jump states:

* **Zeno accumulation** -- successive inter-jump intervals Delta_k shrink
  geometrically.  For a period p (1 for a bouncing ball, 2 for the two-tank system)
  the ratios R_k = Delta_{k+p} / Delta_k are fitted on the latest stretch where they
  agree (within :data:`RATIO_BAND` plus the event-location noise); the accumulation
  time is extrapolated as t_Z = t_last + S_last R / (1 - R), S_last the sum of the
  last p intervals, with an error estimate from the spread of the ratios and from
  extrapolating one period earlier.  The decision needs :data:`MIN_WINDOW` agreeing
  ratios, a per-jump ratio below :data:`ZENO_RATIO_MAX`, :data:`MIN_DECADES` decades of
  contraction, and no jump after t_Z: simulations of Zeno automata end at
  ``max_jumps``, or carry on past t_Z by numerical leakage (the ball falls through
  the floor), and the accumulation is found in the jump times before t_Z.
* **chatter** -- a burst of at least ``min_jumps`` jumps alternating between the same
  two modes, with a mean dwell time below ``window`` seconds, where both directions
  switch on one surface (the guard of A->B is within :data:`SURFACE_TOL` of zero at the
  states where B->A fired: no hysteresis).  When, right after a jump, the new mode's
  flow drives the state straight back across the surface, the burst is *sliding*.
* **instant loops** -- runs that stopped with status ``zeno_instant`` (the simulator's
  message names the cycle of transitions fired at one instant).

Structurally, for every transition k: A -> B and every transition m leaving B, is m's
condition already true right after k's reset?  Symbolically when k's guard can be
solved for a state variable and m's guard after the reset becomes a number;
otherwise on points of k's guard surface (states visited in A, projected onto the
surface by Newton steps).  Cycles of such transitions are possible instant loops.
"""
from __future__ import annotations

__all__ = ["ZenoOptions", "Accumulation", "Chatter", "InstantLoop", "ZenoRun",
           "InstantEdge", "ZenoResult", "ZenoConsumer", "fit_accumulation",
           "find_chatter", "instant_loop", "analyze_run", "structural_check",
           "summarize", "REGULARISATIONS"]

import math
import re
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import sympy

from hybrid import CompiledAutomaton, Status, Trace
from hybrid.model import TIME, symbol
from hybrid.trace import repeating_cycle

#: Agreeing ratios needed to call a contraction geometric.
MIN_WINDOW = 8
#: Periods of the interval pattern tried (jumps per cycle of modes).
MAX_PERIOD = 4
#: Largest per-jump contraction ratio counted as Zeno (closer to 1: undecided).
ZENO_RATIO_MAX = 0.99
#: Decades of contraction of the intervals needed over the fitted stretch.
MIN_DECADES = 2.0
#: Relative agreement band of log ratios (plus the event-location noise).
RATIO_BAND = 0.01
#: Time resolution assumed for jump times [s] (a few simulator event tolerances).
TIME_NOISE = 1e-9
#: Ratios whose relative noise exceeds this are not used (intervals near resolution).
RESOLVED_NOISE = 0.05
#: Default least number of alternating jumps of a chatter burst.
CHATTER_JUMPS = 10
#: Default chatter dwell scale as a fraction of the horizon.
CHATTER_WINDOW_FRACTION = 0.01
#: |guard| below this at the other direction's jump states: one switching surface.
SURFACE_TOL = 1e-6
#: Points per mode and run kept for the structural check.
POINTS_PER_RUN = 16
#: Surface points tried per transition pair in the structural check.
SURFACE_SAMPLES = 200
#: Newton iterations projecting points onto a guard surface.
NEWTON_STEPS = 8
#: Tolerance of "a guard holds" in the symbolic structural check.
HOLD_TOL = 1e-9
#: |guard| below this after a reset: on the surface just crossed (structural check).
BOUNDARY_TOL = 1e-6

REGULARISATIONS = (
    "hysteresis: switch A->B at g <= 0 but back B->A only at g >= h > 0 (two "
    "surfaces), e.g. leave obstacle avoidance at D > R_i + h",
    "dwell time: a register t_in set by the reset (t_in: t) and `provided: t - t_in "
    ">= tau` on the way back, so no mode is left sooner than tau seconds",
    "a third mode, as in the paper: a go-to-goal mode between obstacle avoidance and "
    "trajectory tracking that is left only when the MLF condition holds",
    "temporal regularisation (Johansson et al., ref. [7]): a short intermediate mode "
    "of fixed duration epsilon at each switch",
    "for a sliding surface: a mode with the sliding (Filippov) dynamics on the "
    "surface (Egerstedt et al., ref. [6]) -- the paper avoids it as it mixes two "
    "controllers in one mode",
)


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class ZenoOptions:
    """Options of the Zeno check (``checks.zeno``; see docs/checks.md).

    samples : runs (scenario draws; the nominal run when the file has no scenario);
    horizon : s; seed : first run seed; window : chatter dwell scale [s] (None:
    :data:`CHATTER_WINDOW_FRACTION` of the horizon); min_jumps : jumps of a chatter
    burst; structural : run the structural check.
    """

    samples: int = 1
    horizon: float = 10.0
    seed: int | None = 0
    window: float | None = None
    min_jumps: int = CHATTER_JUMPS
    structural: bool = True

    @property
    def dwell_window(self) -> float:
        return (self.window if self.window is not None
                else CHATTER_WINDOW_FRACTION * self.horizon)


# ------------------------------------------------------------------ findings
@dataclass(frozen=True)
class Accumulation:
    """A geometric accumulation of jump times.

    ratio : contraction R^(1/period) per jump; period_ratio : R per period;
    ratio_error : its spread; period : jumps per repeating pattern; jumps : jumps of
    the fitted stretch; t_first, t_last : its first and last jump [s];
    zeno_time, zeno_time_error : extrapolated accumulation time and error [s];
    decades : log10 of the contraction over the stretch.
    """

    ratio: float
    period_ratio: float
    ratio_error: float
    period: int
    jumps: int
    t_first: float
    t_last: float
    zeno_time: float
    zeno_time_error: float
    decades: float

    def to_dict(self) -> dict:
        return {"ratio": self.ratio, "period_ratio": self.period_ratio,
                "ratio_error": self.ratio_error, "period": self.period,
                "jumps": self.jumps, "t_first": self.t_first, "t_last": self.t_last,
                "zeno_time": self.zeno_time, "zeno_time_error": self.zeno_time_error,
                "decades": self.decades}


@dataclass(frozen=True)
class Chatter:
    """A burst of alternating jumps between two modes.

    modes : the pair; transitions : the two transition names; jumps : in the burst;
    t_start, t_end : [s]; mean_dwell, min_dwell : [s]; common_surface : both
    directions on one surface (no hysteresis); sliding_fraction : share of jumps
    after which the new mode's flow points straight back at the surface.
    """

    modes: tuple[str, str]
    transitions: tuple[str, str]
    jumps: int
    t_start: float
    t_end: float
    mean_dwell: float
    min_dwell: float
    common_surface: bool
    sliding_fraction: float

    @property
    def sliding(self) -> bool:
        return self.sliding_fraction >= 0.5

    def to_dict(self) -> dict:
        return {"modes": list(self.modes), "transitions": list(self.transitions),
                "jumps": self.jumps, "t_start": self.t_start, "t_end": self.t_end,
                "mean_dwell": self.mean_dwell, "min_dwell": self.min_dwell,
                "common_surface": self.common_surface,
                "sliding_fraction": self.sliding_fraction, "sliding": self.sliding}


@dataclass(frozen=True)
class InstantLoop:
    """Jumps that kept firing at one instant (status ``zeno_instant``)."""

    t: float
    cycle: tuple[str, ...]
    jumps: int
    message: str

    def to_dict(self) -> dict:
        return {"t": self.t, "cycle": list(self.cycle), "jumps": self.jumps,
                "message": self.message}


@dataclass(frozen=True)
class ZenoRun:
    """Per-run record: what the run shows, and a few visited points per mode.

    kind : "zeno_instant", "zeno", "chatter", "undecided" (stopped at max_jumps with
    no pattern recognised) or "none".
    """

    seed: int | None
    run: int
    status: str
    message: str
    jumps: int
    t_final: float
    kind: str
    accumulation: Accumulation | None
    chatter: Chatter | None
    instant: InstantLoop | None
    points: tuple = ()

    def to_dict(self) -> dict:
        return {"seed": self.seed, "status": self.status, "jumps": self.jumps,
                "t_final": self.t_final, "kind": self.kind,
                "accumulation": self.accumulation and self.accumulation.to_dict(),
                "chatter": self.chatter and self.chatter.to_dict(),
                "instant": self.instant and self.instant.to_dict()}


@dataclass(frozen=True)
class InstantEdge:
    """After transition ``after``'s reset, transition ``fires`` may hold at once.

    how : "always" (proven symbolically), "boundary" (its guard is exactly at zero
    after the reset: it fires as soon as the flow crosses, chatter or sliding),
    "sometimes" (on sampled surface points); fraction : share of sampled surface
    points where it holds; example : one such point (state and registers before the
    jump); method : "symbolic" or "sampled"; note : the simulator's rule when relevant.
    """

    after: str
    fires: str
    how: str
    fraction: float
    method: str
    example: dict | None = None
    note: str = ""

    def to_dict(self) -> dict:
        return {"after": self.after, "fires": self.fires, "how": self.how,
                "fraction": self.fraction, "method": self.method,
                "example": self.example, "note": self.note}


# ------------------------------------------------------------------ accumulation
def _agreeing_stretch(logr: np.ndarray, noise: np.ndarray, min_window: int
                      ) -> tuple[int, int] | None:
    """Latest [start, end) of at least ``min_window`` ratios agreeing with their median."""
    n = len(logr)
    for end in range(n, min_window - 1, -1):
        start = end - min_window
        w = logr[start:end]
        med = float(np.median(w))
        band = RATIO_BAND * max(1.0, abs(med)) + noise[start:end]
        if np.all(np.abs(w - med) <= band):
            while start > 0:
                cand = logr[start - 1]
                if abs(cand - med) > RATIO_BAND * max(1.0, abs(med)) + noise[start - 1]:
                    break
                start -= 1
            return start, end
    return None


def fit_accumulation(times: Sequence[float], *, min_window: int = MIN_WINDOW,
                     max_period: int = MAX_PERIOD, time_noise: float = TIME_NOISE,
                     time_rtol: float = 1e-8) -> Accumulation | None:
    """Fit a geometric accumulation to jump times.

    Parameters
    ----------
    times : (n,) jump times [s], non-decreasing (jumps at one instant are merged).
    min_window : agreeing ratios needed.
    max_period : longest pattern period tried.
    time_noise : resolution of the jump times [s].
    time_rtol : relative accuracy of the simulated jump times (the simulator's rtol).

    Returns
    -------
    Accumulation or None
        The best fit (largest contraction evidence) of any period, when it shows a
        per-jump ratio <= :data:`ZENO_RATIO_MAX`, :data:`MIN_DECADES` decades of
        contraction and no jump after the extrapolated time; else None.
    """
    t = np.unique(np.asarray(times, float))
    if len(t) < min_window + 3:
        return None
    delta = np.diff(t)
    fits: list[Accumulation] = []
    for p in range(1, max_period + 1):
        if len(delta) <= p + min_window:
            break
        fit = _fit_period(t, delta, p, min_window, time_noise, time_rtol)
        if fit is not None:
            fits.append(fit)
    if not fits:
        return None
    # The shortest period that explains (nearly) as much contraction as any.
    top = max(f.decades for f in fits)
    best = min((f for f in fits if f.decades >= 0.8 * top), key=lambda f: f.period)
    spread = max(abs(f.zeno_time - best.zeno_time) for f in fits)
    if spread > best.zeno_time_error:
        best = replace(best, zeno_time_error=float(spread))
    return best


def _fit_period(t, delta, p, min_window, time_noise, time_rtol) -> Accumulation | None:
    """The geometric fit of period ``p`` (see :func:`fit_accumulation`), or None."""
    r = delta[p:] / delta[:-p]
    logr = np.log(r)
    noise = 2 * time_noise * (1 / delta[p:] + 1 / delta[:-p])
    # Ratios of intervals near the time resolution are noise: cut the tail there.
    resolved = np.flatnonzero(noise > RESOLVED_NOISE)
    if resolved.size:
        logr, noise = logr[:resolved[0]], noise[:resolved[0]]
    if len(logr) < max(min_window, 2 * p):
        return None
    found = _agreeing_stretch(logr, noise, max(min_window, 2 * p))
    if found is None:
        return None
    s, e = found
    w = logr[s:e]
    period_ratio = float(np.exp(np.median(w)))
    per_jump = period_ratio ** (1.0 / p)
    if not per_jump <= ZENO_RATIO_MAX:
        return None
    # ratio k relates delta[k] and delta[k+p]; the stretch covers intervals s..e+p-1.
    last = e + p - 1
    decades = float(np.log10(delta[s] / delta[last]))
    if decades < MIN_DECADES:
        return None
    tz, s_last = _extrapolate(delta, t, last, p, period_ratio)
    # Error: the ratios' spread, extrapolating one period earlier, and the accuracy of
    # the simulated jump times themselves (relative tolerance, event location).
    spread = float(np.std(w)) / math.sqrt(len(w)) if len(w) > 1 else 0.0
    err_ratio = s_last / (1 - period_ratio) ** 2 * period_ratio * spread
    tz_early, _ = _extrapolate(delta, t, last - p, p, period_ratio)
    err_sim = time_rtol * abs(tz) + time_noise * math.sqrt(last + 2)
    err = max(err_ratio, abs(tz - tz_early), err_sim)
    if t[-1] > tz + max(10 * err, 1e-6 * (1 + abs(tz))):
        return None            # jumps went on well past the accumulation: not Zeno
    return Accumulation(ratio=per_jump, period_ratio=period_ratio,
                        ratio_error=float(period_ratio * spread), period=p,
                        jumps=int(last - s + 2), t_first=float(t[s]),
                        t_last=float(t[last + 1]), zeno_time=float(tz),
                        zeno_time_error=float(err), decades=decades)


def _extrapolate(delta, t, last, p, period_ratio):
    """t_Z from the end of interval ``last``: t + S R / (1 - R), S the last p intervals."""
    s_last = float(np.sum(delta[last - p + 1:last + 1]))
    return float(t[last + 1] + s_last * period_ratio / (1 - period_ratio)), s_last


# ------------------------------------------------------------------ chatter
def _rows(values: Sequence[np.ndarray]) -> np.ndarray:
    return np.stack([np.asarray(v, float) for v in values], axis=1)


def find_chatter(compiled: CompiledAutomaton, trace: Trace, *, window: float,
                 min_jumps: int = CHATTER_JUMPS) -> Chatter | None:
    """The largest burst of alternating jumps between two modes that is chatter.

    Parameters
    ----------
    compiled : CompiledAutomaton
    trace : Trace
    window : float
        Largest mean dwell time [s] of a chatter burst.
    min_jumps : int
        Least number of jumps of a burst.
    """
    jumps = trace.jumps
    if len(jumps) < min_jumps:
        return None
    a = compiled.automaton
    names = [tr.name for tr in a.transitions]
    bursts = []
    start = 0
    for i in range(1, len(jumps) + 1):
        ok = (i < len(jumps) and jumps[i].source == jumps[i - 1].target
              and jumps[i].target == jumps[i - 1].source
              and jumps[i].source != jumps[i].target
              and (i - start < 2 or jumps[i].transition == jumps[i - 2].transition))
        if not ok:
            if i - start >= min_jumps:
                bursts.append((start, i))
            start = i
    best = None
    for s, e in bursts:
        group = jumps[s:e]
        t = np.array([jp.t for jp in group])
        dwell = np.diff(t)
        mean_dwell = float(np.mean(dwell)) if len(dwell) else 0.0
        if mean_dwell > window:
            continue
        ab, ba = group[0], group[1]
        k_ab, k_ba = names.index(ab.transition), names.index(ba.transition)
        common = _common_surface(compiled, trace, group, k_ab, k_ba)
        if not common and mean_dwell > window * 1e-3:
            continue
        sliding = _sliding_fraction(compiled, trace, group, {ab.transition: k_ba,
                                                             ba.transition: k_ab})
        c = Chatter(modes=(ab.source, ab.target), transitions=(ab.transition,
                                                               ba.transition),
                    jumps=len(group), t_start=float(t[0]), t_end=float(t[-1]),
                    mean_dwell=mean_dwell,
                    min_dwell=float(np.min(dwell)) if len(dwell) else 0.0,
                    common_surface=common, sliding_fraction=sliding)
        if best is None or c.jumps > best.jumps:
            best = c
    return best


def _guard_at(compiled, k, t, X, R, P) -> np.ndarray:
    return np.asarray(compiled.guards[k](t, X, R, P), float)


def _common_surface(compiled, trace, group, k_ab, k_ba) -> bool:
    """Whether A->B's guard is ~0 where B->A fired, and vice versa (no hysteresis)."""
    ok = []
    for k_other, name in ((k_ab, group[1].transition), (k_ba, group[0].transition)):
        sel = [jp for jp in group if jp.transition == name]
        if not sel:
            continue
        t = np.array([jp.t for jp in sel])
        X = _rows([jp.after for jp in sel])
        R = _rows([jp.registers_after for jp in sel])
        P = np.repeat(trace.parameters.reshape(-1, 1), len(sel), axis=1)
        g = _guard_at(compiled, k_other, t, X, R, P)
        ok.append(float(np.median(np.abs(g))) <= SURFACE_TOL)
    return bool(ok) and all(ok)


def _sliding_fraction(compiled, trace, group, back: dict[str, int]) -> float:
    """Share of jumps after which the way back holds within tolerance and is driven."""
    hits = 0
    for jp in group:
        k = back[jp.transition]
        t = np.array([jp.t])
        X = jp.after.reshape(-1, 1)
        R = jp.registers_after.reshape(-1, 1)
        P = trace.parameters.reshape(-1, 1)
        g = float(compiled.guards[k](t, X, R, P)[0])
        rate = float(compiled.guard_rates[k](t, X, R, P)[0])
        if abs(g) <= SURFACE_TOL and rate < 0:
            hits += 1
    return hits / len(group) if group else 0.0


# ------------------------------------------------------------------ instant loops
_CYCLE = re.compile(r"cycle:\s*(.*)$")


def instant_loop(trace: Trace) -> InstantLoop | None:
    """The cycle of a run that stopped with status ``zeno_instant``, named."""
    if trace.status != Status.ZENO_INSTANT:
        return None
    t = trace.t_final
    at = [jp.transition for jp in trace.jumps if jp.t == t]
    if at:
        # From the recorded jumps: transition names may themselves contain "->".
        cycle = repeating_cycle(at)
    else:
        m = _CYCLE.search(trace.message or "")
        cycle = [s.strip() for s in m.group(1).split("->")] if m else []
    return InstantLoop(t=float(t), cycle=tuple(cycle), jumps=len(at),
                       message=trace.message)


# ------------------------------------------------------------------ per run
def _visited_points(compiled: CompiledAutomaton, trace: Trace, per_run: int) -> tuple:
    """Up to ``per_run`` (state, registers) points per mode along the run."""
    out = []
    by_mode: dict[str, list] = {}
    for seg in trace.segments:
        by_mode.setdefault(seg.mode, []).append(seg)
    for mode, segs in by_mode.items():
        xs = np.concatenate([s.x for s in segs])
        rs = np.concatenate([np.repeat(s.registers.reshape(1, -1), len(s.x), axis=0)
                             for s in segs])
        pick = np.unique(np.linspace(0, len(xs) - 1, min(per_run, len(xs))).astype(int))
        out.append((mode, xs[pick].copy(), rs[pick].copy(),
                    np.asarray(trace.parameters, float).copy()))
    return tuple(out)


def analyze_run(compiled: CompiledAutomaton, trace: Trace, options: ZenoOptions
                ) -> ZenoRun:
    """Classify one run: instant loop, Zeno accumulation, chatter, undecided or none."""
    instant = instant_loop(trace)
    acc = (fit_accumulation(trace.jump_times,
                            time_rtol=compiled.automaton.simulation.rtol,
                            time_noise=max(TIME_NOISE,
                                           10 * compiled.automaton.simulation.event_tol))
           if trace.n_jumps else None)
    chat = find_chatter(compiled, trace, window=options.dwell_window,
                        min_jumps=options.min_jumps)
    if instant is not None and not (acc is not None and _at_accumulation(instant, acc)):
        kind = "zeno_instant"
    elif acc is not None:
        kind = "zeno"
    elif chat is not None:
        kind = "chatter"
    elif trace.status == Status.MAX_JUMPS:
        kind = "undecided"
    else:
        kind = "none"
    points = _visited_points(compiled, trace, POINTS_PER_RUN) if options.structural else ()
    return ZenoRun(seed=trace.seed, run=trace.index, status=trace.status.value,
                   message=trace.message, jumps=trace.n_jumps,
                   t_final=float(trace.t_final), kind=kind, accumulation=acc,
                   chatter=chat, instant=instant, points=points)


def _at_accumulation(instant: InstantLoop, acc: Accumulation) -> bool:
    """Whether an instant loop is the numerical end of an accumulation (at t_Z)."""
    slack = max(1e-6 * (1 + abs(acc.zeno_time)), 100 * acc.zeno_time_error)
    return abs(instant.t - acc.zeno_time) <= slack


@dataclass(frozen=True)
class ZenoConsumer:
    """The per-run Zeno analysis as a campaign consumer."""

    options: ZenoOptions
    name: str = "zeno"
    record: str = "steps"

    @property
    def samples(self) -> int:
        return self.options.samples

    def analyze(self, compiled: CompiledAutomaton, trace: Trace) -> ZenoRun:
        return analyze_run(compiled, trace, self.options)

    def keep(self, records) -> int | None:
        return None


# ------------------------------------------------------------------ structural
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
            g = _guard_at(compiled, k, t, X, R, P)
            grad = np.empty_like(X)
            for j in range(X.shape[0]):
                h = 1e-6 * (1 + np.abs(X[j]))
                Xp, Xm = X.copy(), X.copy()
                Xp[j] += h
                Xm[j] -= h
                grad[j] = (_guard_at(compiled, k, t, Xp, R, P)
                           - _guard_at(compiled, k, t, Xm, R, P)) / (2 * h)
            norm2 = np.sum(grad ** 2, axis=0)
            step = np.where(norm2 > 0, g / np.where(norm2 > 0, norm2, 1), 0.0)
            X = X - grad * step
        g = _guard_at(compiled, k, t, X, R, P)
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
    for run in runs:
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
            if ok.any():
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
                g = _guard_at(compiled, m, t, Xn, Rn, Ps)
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


# ------------------------------------------------------------------ result
@dataclass(frozen=True)
class ZenoResult:
    """Outcome of the Zeno check."""

    verdict: str
    kind: str
    zeno_time: float | None
    zeno_time_error: float | None
    jumps: int
    samples: int
    horizon: float
    counts: dict
    worst: dict | None
    edges: tuple[InstantEdge, ...] = ()
    cycles: tuple[tuple[str, ...], ...] = ()
    notes: tuple[str, ...] = ()
    regularisations: tuple[str, ...] = ()
    method: str = ""
    explanation: str = ""
    seconds: float = 0.0
    check: str = "zeno"

    def to_dict(self) -> dict:
        return {"check": "zeno", "verdict": self.verdict, "kind": self.kind,
                "zeno_time": self.zeno_time, "zeno_time_error": self.zeno_time_error,
                "jumps": self.jumps, "samples": self.samples, "horizon": self.horizon,
                "counts": dict(self.counts), "worst": self.worst,
                "instant_edges": [e.to_dict() for e in self.edges],
                "possible_instant_loops": [list(c) for c in self.cycles],
                "notes": list(self.notes),
                "regularisations": list(self.regularisations),
                "method": self.method, "explanation": self.explanation,
                "seconds": self.seconds}

    def summary(self) -> str:
        text = f"zeno: {self.verdict} -- {self.kind}"
        if self.zeno_time is not None:
            text += f" at t_Z = {self.zeno_time:.9g} +- {self.zeno_time_error:.2g} s"
        if self.worst and self.worst.get("chatter") and self.kind == "chatter":
            ch = self.worst["chatter"]
            text += (f" ({ch['jumps']} jumps {'<->'.join(ch['modes'])} in "
                     f"[{ch['t_start']:.4g}, {ch['t_end']:.4g}] s)")
        if self.worst and self.worst.get("instant") and self.kind == "zeno_instant":
            text += f" (cycle {' -> '.join(self.worst['instant']['cycle'])})"
        return text + (f"; {self.samples} run{'s' if self.samples != 1 else ''}, max "
                       f"{self.jumps} jumps")


_SEVERITY = {"zeno_instant": 4, "zeno": 3, "chatter": 2, "undecided": 1, "none": 0}


def summarize(runs: Sequence[ZenoRun], options: ZenoOptions, *,
              structural: tuple | None = None, replay=None, seconds: float = 0.0
              ) -> ZenoResult:
    """Aggregate per-run findings (and the structural check) into the result."""
    counts = {k: 0 for k in _SEVERITY}
    for r in runs:
        counts[r.kind] += 1
    worst_run = max(runs, key=lambda r: (_SEVERITY[r.kind], r.jumps), default=None)
    kind = worst_run.kind if worst_run else "none"
    edges, cycles, notes = structural or ((), (), ())
    definite = [c for c in cycles
                if all(_edge(edges, u, v).how == "always" for u, v in zip(c, c[1:]))]
    if kind in ("none", "undecided") and definite:
        kind = "zeno_instant"
    verdict = ("fail" if kind in ("zeno_instant", "zeno", "chatter")
               else "unknown" if kind == "undecided" or not runs else "pass")
    worst = None
    if worst_run is not None:
        worst = worst_run.to_dict()
        if replay is not None and worst_run.seed is not None:
            worst["replay"] = replay(worst_run.seed)
    zt = zerr = None
    if worst_run is not None and worst_run.accumulation is not None and kind == "zeno":
        zt = worst_run.accumulation.zeno_time
        zerr = worst_run.accumulation.zeno_time_error
    text = _explain(runs, worst_run, kind, counts, options, edges, cycles, definite)
    return ZenoResult(
        verdict=verdict, kind=kind, zeno_time=zt, zeno_time_error=zerr,
        jumps=max((r.jumps for r in runs), default=0), samples=len(runs),
        horizon=options.horizon, counts=counts, worst=worst, edges=tuple(edges),
        cycles=tuple(cycles), notes=tuple(notes),
        regularisations=REGULARISATIONS if verdict != "pass" or cycles else (),
        method=("trace analysis (geometric fit of inter-jump intervals, chatter bursts, "
                "instant loops) and structural check of guards after resets"),
        explanation=text, seconds=seconds)


def _run_name(run: ZenoRun) -> str:
    return "The nominal run" if run.seed is None else f"Run seed {run.seed}"


def _edge(edges, u, v) -> InstantEdge:
    return next(e for e in edges if e.after == u and e.fires == v)


def _explain(runs, worst, kind, counts, options, edges, cycles, definite) -> str:
    parts = [f"{len(runs)} run{'s' if len(runs) != 1 else ''} over {options.horizon:g} s: "
             + ", ".join(f"{v} {k}" for k, v in counts.items() if v) + "."]
    if worst is not None and worst.kind == "zeno_instant" and worst.instant:
        parts.append(f"{_run_name(worst)}: {worst.instant.jumps} jumps at the "
                     f"instant t={worst.instant.t:.9g} s, cycle "
                     f"{' -> '.join(worst.instant.cycle)} (a reset lands where the next "
                     f"guard already holds).")
    elif worst is not None and worst.kind == "zeno" and worst.accumulation:
        acc = worst.accumulation
        parts.append(
            f"{_run_name(worst)}: {acc.jumps} jump times in [{acc.t_first:.6g}, "
            f"{acc.t_last:.9g}] s contract geometrically (ratio {acc.ratio:.6g} per jump"
            + (f", {acc.period_ratio:.6g} per {acc.period} jumps" if acc.period > 1
               else "") + f", {acc.decades:.1f} decades); extrapolated accumulation "
            f"(Zeno) time t_Z = {acc.zeno_time:.10g} +- {acc.zeno_time_error:.2g} s. "
            f"The run ended with status {worst.status} at t={worst.t_final:.6g} s.")
    elif worst is not None and worst.kind == "chatter" and worst.chatter:
        ch = worst.chatter
        parts.append(
            f"{_run_name(worst)}: {ch.jumps} jumps alternating {ch.modes[0]} <-> "
            f"{ch.modes[1]} ({ch.transitions[0]}, {ch.transitions[1]}) within "
            f"[{ch.t_start:.9g}, {ch.t_end:.9g}] s, mean dwell {ch.mean_dwell:.3g} s "
            f"(min {ch.min_dwell:.3g} s)"
            + (", both directions on one switching surface (no hysteresis)"
               if ch.common_surface else "")
            + ("; the flows on both sides point into the surface: sliding"
               if ch.sliding else "") + ".")
    elif worst is not None and worst.kind == "undecided":
        parts.append(f"{_run_name(worst)} stopped at max_jumps ({worst.jumps} jumps) "
                     f"with no geometric accumulation or chatter recognised; raise "
                     f"simulation.max_jumps or the horizon to decide.")
    else:
        parts.append("No accumulation of jump times, no chatter burst "
                     f"(>= {options.min_jumps} alternating jumps with mean dwell <= "
                     f"{options.dwell_window:g} s on one surface) and no instant loop.")
    if edges:
        parts.append("After a reset, transitions that may already hold: "
                     + "; ".join(f"{e.after} then {e.fires} ({e.how}, {e.method}"
                                 + (f", {e.fraction:.0%} of surface points"
                                    if e.method == "sampled" else "") + ")"
                                 for e in edges) + ".")
    if cycles:
        parts.append("Possible instant loops: "
                     + "; ".join(" -> ".join(c) for c in cycles)
                     + (" (proven to fire at once)" if definite else "") + ".")
    if kind != "none":
        parts.append("Regularisations: " + " | ".join(REGULARISATIONS) + ".")
    return " ".join(parts)
