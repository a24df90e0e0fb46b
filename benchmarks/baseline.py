"""The baseline every benchmark compares against: a plain Python loop of
``scipy.integrate.solve_ivp`` runs, one mode segment at a time, terminal events from
the same compiled guards, resets from the same compiled resets.

It implements the same semantics as :mod:`hybrid.simulate` for the automata of the
benchmarks (crossings of guards, ``provided``, priority by listing order, transitions
already holding on entry), without batching.
"""
from __future__ import annotations

__all__ = ["solve_ivp_run", "Baselines", "measure_baselines", "jump_error", "describe",
           "REFERENCE_RTOL", "REFERENCE_ATOL"]

import time
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from hybrid import CompiledAutomaton
from hybrid.scenario import sample_scenario

#: Tolerances of the reference solution the jump times of both sides are compared to.
REFERENCE_RTOL = 1e-12
REFERENCE_ATOL = 1e-14


def _col(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, float).reshape(-1, 1)


def solve_ivp_run(c: CompiledAutomaton, x0: np.ndarray, p: np.ndarray, horizon: float,
                  rtol: float = 1e-9, atol: float = 1e-12, max_jumps: int = 10_000,
                  method: str = "RK45") -> list[tuple[float, str]]:
    """One run; returns the jumps as (t, transition name)."""
    a = c.automaton
    names = [tr.name for tr in a.transitions]
    P = _col(p)
    x = np.asarray(x0, float)
    R = c.initial_registers(_col(x), P)
    q = a.mode_index(a.initial.mode)
    t = 0.0
    jumps: list[tuple[float, str]] = []
    last = -1

    def holding(k, t, x, R):
        X = _col(x)
        T = np.array([t])
        g = c.guards[k](T, X, R, P)[0]
        ok = g < 0 if c.strict[k] else g <= 0
        if ok and c.provided[k] is not None:
            ok = bool(c.provided[k](T, X, R, P)[0])
        return ok

    while t < horizon and len(jumps) < max_jumps:
        fired = next((k for k in c.transitions_from[q] if k != last and
                      holding(k, t, x, R)), None)
        if fired is None:
            trs = c.transitions_from[q]
            flow = c.flows[q]

            def rhs(tt, y, flow=flow, R=R):
                return flow(np.array([tt]), y.reshape(-1, 1), R, P)[:, 0]
            evs = []
            for k in trs:
                def ev(tt, y, k=k, R=R):
                    return c.guards[k](np.array([tt]), y.reshape(-1, 1), R, P)[0]
                ev.terminal, ev.direction = True, -1
                evs.append(ev)
            sol = solve_ivp(rhs, (t, horizon), x, method=method, rtol=rtol, atol=atol,
                            events=evs or None)
            if sol.status != 1:
                return jumps
            k_hit = min((i for i, te in enumerate(sol.t_events) if len(te)),
                        key=lambda i: sol.t_events[i][0])
            t = float(sol.t_events[k_hit][0])
            x = sol.y_events[k_hit][0]
            fired = trs[k_hit]
            if c.provided[fired] is not None and not c.provided[fired](
                    np.array([t]), _col(x), R, P)[0]:
                # Step past the event and go on flowing in the same mode.
                last = -1
                x = x + 1e-12 * rhs(t, x)
                t = t + 1e-12
                continue
        Z = c.resets[fired](np.array([t]), _col(x), R, P)
        x, R = Z[:c.dim, 0], Z[c.dim:]
        jumps.append((t, names[fired]))
        q = c.targets[fired]
        last = fired
    return jumps


def jump_error(ours: list[list[tuple[float, str]]], ref: list[list[tuple[float, str]]]
               ) -> tuple[float, int]:
    """Largest |t - t_ref| [s] over runs with the reference's jump sequence, and the
    number of runs whose sequence differs."""
    worst, differ = 0.0, 0
    for mine, theirs in zip(ours, ref):
        if [k for _, k in mine] != [k for _, k in theirs]:
            differ += 1
            continue
        worst = max([worst] + [abs(x - y) for (x, _), (y, _) in zip(mine, theirs)])
    return worst, differ


@dataclass(frozen=True)
class Baselines:
    """solve_ivp loops on the same runs: runs/s and jumps per method, and a reference.

    rate, jumps : per solve_ivp method ("RK45", "DOP853") at the file's tolerances;
    reference : jumps of a DOP853 loop at REFERENCE_RTOL / REFERENCE_ATOL.
    """

    runs: int
    rtol: float
    atol: float
    rate: dict[str, float]
    jumps: dict[str, list]
    reference: list


def measure_baselines(c: CompiledAutomaton, n: int, horizon: float,
                      methods=("RK45", "DOP853")) -> Baselines:
    """Time plain solve_ivp loops over the first ``n`` scenario runs of ``c``, at the
    tolerances of the file's ``simulation`` section (the batch simulator's work)."""
    s = c.automaton.simulation
    draw = sample_scenario(c, range(n))
    P = c.parameter_matrix(n, draw.parameters or None)
    rate, jumps = {}, {}
    for m in methods:
        t0 = time.perf_counter()
        jumps[m] = [solve_ivp_run(c, draw.state[i], P[:, i], horizon, rtol=s.rtol,
                                  atol=s.atol, method=m) for i in range(n)]
        rate[m] = n / (time.perf_counter() - t0)
    reference = [solve_ivp_run(c, draw.state[i], P[:, i], horizon, rtol=REFERENCE_RTOL,
                               atol=REFERENCE_ATOL, method="DOP853") for i in range(n)]
    return Baselines(n, s.rtol, s.atol, rate, jumps, reference)


def describe(b: Baselines, ours: list) -> str:
    """Lines stating the loops' speeds and everyone's jump-time error."""
    lines = [f"solve_ivp loops at the file's rtol {b.rtol:g}, atol {b.atol:g}, over "
             f"{b.runs} runs:"]
    for m in b.rate:
        err, differ = jump_error(b.jumps[m], b.reference)
        lines.append(f"  {m:>6}: {b.rate[m]:6.2f} runs/s; jump times vs reference "
                     f"max {err:.1e} s ({differ} runs with another jump sequence)")
    err, differ = jump_error(ours, b.reference)
    lines.append(f"  batch simulator: jump times vs reference max {err:.1e} s "
                 f"({differ} runs with another jump sequence)")
    lines.append(f"  (reference: DOP853 at rtol {REFERENCE_RTOL:g}, atol {REFERENCE_ATOL:g})")
    return "\n".join(lines)
