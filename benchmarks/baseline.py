"""The baseline every benchmark compares against: a plain Python loop of
``scipy.integrate.solve_ivp`` runs, one mode segment at a time, terminal events from
the same compiled guards, resets from the same compiled resets.

It implements the same semantics as :mod:`hybrid.simulate` for the automata of the
benchmarks (crossings of guards, ``provided``, priority by listing order, transitions
already holding on entry), without batching.
"""
from __future__ import annotations

__all__ = ["solve_ivp_run"]

import numpy as np
from scipy.integrate import solve_ivp

from hybrid import CompiledAutomaton


def _col(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, float).reshape(-1, 1)


def solve_ivp_run(c: CompiledAutomaton, x0: np.ndarray, p: np.ndarray, horizon: float,
                  rtol: float = 1e-9, atol: float = 1e-12, max_jumps: int = 10_000
                  ) -> list[tuple[float, str]]:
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
            sol = solve_ivp(rhs, (t, horizon), x, method="RK45", rtol=rtol, atol=atol,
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
