"""Figures of a run: the x-y path, the states, every mode's Lyapunov value and the
active mode against time.  matplotlib is imported only here (and only when used).
"""
from __future__ import annotations

__all__ = ["plot_trace", "mode_indicator"]

import numpy as np

from .compile import CompiledAutomaton
from .trace import Trace


def mode_indicator(trace: Trace, mode_names: tuple[str, ...], per_step: int = 4
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Times (k,) and active-mode indices (k,) as a step function along the run."""
    ts, qs = [], []
    for seg in trace.segments:
        t, _ = seg.sample(per_step)
        ts.append(t)
        qs.append(np.full(len(t), mode_names.index(seg.mode)))
    return np.concatenate(ts), np.concatenate(qs)


def _circle_values(compiled: CompiledAutomaton, trace: Trace):
    a = compiled.automaton
    values = {**dict(zip(a.parameter_names, trace.parameters))}
    import sympy
    from .model import symbol
    subs = {symbol(k): v for k, v in values.items()}
    out = []
    for c in a.plot.circles:
        out.append((float(sympy.N(c.x.subs(subs))), float(sympy.N(c.y.subs(subs))),
                    float(sympy.N(c.r.subs(subs))), c.label))
    return out


def plot_trace(compiled: CompiledAutomaton, trace: Trace, per_step: int = 6):
    """A figure with the path (when the file declares ``plot.xy`` or the state has x
    and y), the states, the Lyapunov values and the active mode.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = compiled.automaton
    xy = a.plot.xy or (("x", "y") if {"x", "y"} <= set(a.state) else None)
    rows = 3 + (xy is not None)
    fig, axes = plt.subplots(rows, 1, figsize=(8, 3.0 * rows + 1), squeeze=False)
    axes = list(axes[:, 0])
    t, x, _ = trace.states(per_step)
    if xy is not None:
        ax = axes.pop(0)
        i, j = a.state.index(xy[0]), a.state.index(xy[1])
        for seg in trace.segments:
            _, xs = seg.sample(per_step)
            ax.plot(xs[:, i], xs[:, j], lw=1.2,
                    color=f"C{a.mode_names.index(seg.mode)}")
        for cx, cy, r, label in _circle_values(compiled, trace):
            ax.add_patch(plt.Circle((cx, cy), r, fill=False, ls="--", color="k", lw=0.8))
            if label:
                ax.annotate(label, (cx, cy), ha="center", va="center", fontsize=8)
        for q, name in enumerate(a.mode_names):
            ax.plot([], [], color=f"C{q}", label=name)
        ax.legend(fontsize=8, loc="best")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(xy[0])
        ax.set_ylabel(xy[1])
        ax.set_title(f"{a.name}: path ({trace.status.value})")
    ax = axes.pop(0)
    for k, name in enumerate(a.state):
        ax.plot(t, x[:, k], label=name, lw=1)
    ax.set_ylabel("state")
    ax.legend(fontsize=8, ncol=min(len(a.state), 6))
    ax = axes.pop(0)
    top = 0.0
    for q, m in enumerate(a.modes):
        fn = compiled.lyapunov[q]
        if fn is None:
            continue
        for seg in trace.segments:
            ts, v = seg.evaluate(fn, trace.parameters, per_step)
            active = seg.mode == m.name
            if active and np.isfinite(v).any():
                top = max(top, float(np.nanmax(v)))
            ax.plot(ts, v, color=f"C{q}", lw=1.6 if active else 0.6,
                    ls="-" if active else ":")
        ax.plot([], [], color=f"C{q}", label=f"V_{m.name}")
    if top > 0:
        # Scaled to the active values: an inactive V may be far larger and unused.
        ax.set_ylim(-0.05 * top, 1.15 * top)
    ax.set_ylabel("Lyapunov value")
    ax.legend(fontsize=8)
    ax.set_title("solid: mode active; dotted: inactive")
    ax = axes.pop(0)
    tq, q = mode_indicator(trace, a.mode_names, per_step)
    ax.step(tq, q, where="post")
    ax.set_yticks(range(len(a.modes)))
    ax.set_yticklabels(a.mode_names)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("mode")
    fig.tight_layout()
    return fig
