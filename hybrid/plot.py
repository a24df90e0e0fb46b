"""Figures of a run: the x-y path, the states, every mode's Lyapunov value and the
active mode against time.  matplotlib is imported only here (and only when used).

Text from the file (the automaton's name, mode names, circle labels) is shown
literally: ``$`` is escaped (no mathtext) and TeX is off.  Values that are not finite
(a run that blew up) are left out of the figure, and circles too large or not finite
to draw are listed in the figure instead of drawn.
"""
from __future__ import annotations

__all__ = ["plot_trace", "plot_png", "mode_indicator", "literal"]

import io
import math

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


def literal(text: str) -> str:
    """``text`` for a matplotlib label, shown as written: ``$`` escaped (no mathtext)
    and a leading ``_`` protected (legends skip labels starting with one)."""
    text = str(text).replace("$", r"\$")
    return "\u200b" + text if text.startswith("_") else text


def _finite(values: np.ndarray) -> np.ndarray:
    """``values`` with infinities replaced by NaN (matplotlib leaves gaps at NaN)."""
    values = np.array(values, dtype=float)
    values[~np.isfinite(values)] = np.nan
    # Values beyond what matplotlib's transforms survive are dropped too.
    values[np.abs(values) > 1e150] = np.nan
    return values


def _circle_values(compiled: CompiledAutomaton, trace: Trace):
    a = compiled.automaton
    values = {**dict(zip(a.parameter_names, trace.parameters))}
    import sympy
    from .model import symbol
    subs = {symbol(k): v for k, v in values.items()}
    out = []
    for c in a.plot.circles:
        try:
            values = tuple(float(sympy.N(e.subs(subs))) for e in (c.x, c.y, c.r))
        except (TypeError, ValueError, OverflowError):
            values = (math.nan, math.nan, math.nan)
        out.append((*values, c.label))
    return out


def plot_png(compiled: CompiledAutomaton, trace: Trace, per_step: int = 6,
             dpi: int = 110) -> bytes:
    """The figure of :func:`plot_trace` as PNG bytes (the figure is closed).

    Raises
    ------
    hybrid.errors.HybridError
        When matplotlib cannot draw the figure (the message says why).
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .errors import HybridError

    fig = None
    try:
        with matplotlib.rc_context({"text.usetex": False}):
            fig = plot_trace(compiled, trace, per_step)
            buf = io.BytesIO()
            fig.savefig(buf, format="png", dpi=dpi)
        return buf.getvalue()
    except (ValueError, OverflowError, RuntimeError, MemoryError) as exc:
        raise HybridError(f"{compiled.automaton.source}: cannot draw the figure of this "
                          f"run ({type(exc).__name__}: {exc})") from None
    finally:
        if fig is not None:
            plt.close(fig)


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
    t, x = _finite(t), _finite(x)
    if xy is not None:
        ax = axes.pop(0)
        i, j = a.state.index(xy[0]), a.state.index(xy[1])
        extent = 1.0
        for seg in trace.segments:
            _, xs = seg.sample(per_step)
            xs = _finite(xs)
            if np.isfinite(xs[:, [i, j]]).any():
                extent = max(extent, float(np.nanmax(np.abs(xs[:, [i, j]]))))
            ax.plot(xs[:, i], xs[:, j], lw=1.2,
                    color=f"C{a.mode_names.index(seg.mode)}")
        skipped = []
        for cx, cy, r, label in _circle_values(compiled, trace):
            if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(r)) or \
                    max(abs(cx), abs(cy), abs(r)) > 1e6 * extent:
                skipped.append(f"{label or 'circle'} (x={cx:g}, y={cy:g}, r={r:g})")
                continue
            ax.add_patch(plt.Circle((cx, cy), r, fill=False, ls="--", color="k", lw=0.8))
            if label:
                ax.annotate(literal(label), (cx, cy), ha="center", va="center",
                            fontsize=8)
        if skipped:
            ax.text(0.01, 0.01, literal("not drawn (too large or not finite): "
                                        + "; ".join(skipped))[:300],
                    transform=ax.transAxes, fontsize=7, va="bottom", wrap=True)
        for q, name in enumerate(a.mode_names):
            ax.plot([], [], color=f"C{q}", label=literal(name))
        ax.legend(fontsize=8, loc="best")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(literal(xy[0]))
        ax.set_ylabel(literal(xy[1]))
        ax.set_title(literal(f"{a.name}: path ({trace.status.value})"))
    ax = axes.pop(0)
    for k, name in enumerate(a.state):
        ax.plot(t, x[:, k], label=literal(name), lw=1)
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
            ts, v = _finite(ts), _finite(v)
            active = seg.mode == m.name
            if active and np.isfinite(v).any():
                top = max(top, float(np.nanmax(v)))
            ax.plot(ts, v, color=f"C{q}", lw=1.6 if active else 0.6,
                    ls="-" if active else ":")
        ax.plot([], [], color=f"C{q}", label=literal(f"V_{m.name}"))
    if top > 0:
        # Scaled to the active values: an inactive V may be far larger and unused.
        ax.set_ylim(-0.05 * top, 1.15 * top)
    ax.set_ylabel("Lyapunov value")
    if any(fn is not None for fn in compiled.lyapunov):
        ax.legend(fontsize=8)
    ax.set_title("solid: mode active; dotted: inactive")
    ax = axes.pop(0)
    tq, q = mode_indicator(trace, a.mode_names, per_step)
    ax.step(_finite(tq), q, where="post")
    ax.set_yticks(range(len(a.modes)))
    ax.set_yticklabels([literal(name) for name in a.mode_names])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("mode")
    fig.tight_layout()
    return fig
