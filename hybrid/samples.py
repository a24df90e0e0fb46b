"""A run as a table of points: uniform samples of the dense output and the jumps.

``verify simulate --dt STEP`` writes these tables.  Each segment of a run (a flow at
jump count j) gives, in time order:

* its first point: ``initial`` for the first segment, ``after_jump`` for the others
  (the state just after the jump, in the new mode, at jump count j);
* ``sample`` points at the multiples k·dt of the step strictly inside the segment,
  evaluated on the integrator's dense output (exactly as the simulator saw the
  flow, not interpolated between step ends);
* its last point: ``before_jump`` (the state the transition fired from, in the old
  mode) or ``final`` for the last segment.

So a jump at t appears as two rows at the same t, before and after, and a uniform
grid point that falls exactly on a jump is the jump's pair of rows.  Without ``dt``
the points in between are the integrator's step ends (``step``).
"""
from __future__ import annotations

__all__ = ["POINT_KINDS", "Samples", "sample_trace"]

import math
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

from . import rk
from .limits import MAX_OUTPUT_POINTS
from .trace import Segment, Trace

#: Decimal steps with at most this many digits after the point give grid times that
#: are the decimals as written (10**22 is the largest power of ten a double holds
#: exactly); beyond, k·dt is kept as computed.
MAX_GRID_DECIMALS = 22
#: The values of the ``point`` column, in the order a segment gives them.
POINT_KINDS = ("initial", "after_jump", "sample", "step", "before_jump", "final")


@dataclass(frozen=True)
class Samples:
    """Points of one run.

    t : (k,) times [s]; j : (k,) jump counts; mode : (k,) mode names; point : (k,)
    kinds (:data:`POINT_KINDS`); x : (k, d) states; registers : (k, m).
    """

    t: np.ndarray
    j: np.ndarray
    mode: tuple[str, ...]
    point: tuple[str, ...]
    x: np.ndarray
    registers: np.ndarray
    state_names: tuple[str, ...]
    register_names: tuple[str, ...]

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names of a row: t, j, mode, point, the states, the registers."""
        return ("t", "j", "mode", "point", *self.state_names, *self.register_names)

    def __len__(self) -> int:
        return len(self.t)

    def rows(self):
        """Rows in column order (floats, ints and strings)."""
        for k in range(len(self.t)):
            yield (float(self.t[k]), int(self.j[k]), self.mode[k], self.point[k],
                   *map(float, self.x[k]), *map(float, self.registers[k]))

    def to_dict(self) -> dict:
        """Column-wise: {"columns": [...], "t": [...], ..., "<name>": [...]}."""
        out: dict = {"columns": list(self.columns), "t": self.t.tolist(),
                     "j": self.j.tolist(), "mode": list(self.mode),
                     "point": list(self.point)}
        for i, name in enumerate(self.state_names):
            out[name] = self.x[:, i].tolist()
        for i, name in enumerate(self.register_names):
            out[name] = self.registers[:, i].tolist()
        return out


def dense_at(segment: Segment, times: np.ndarray) -> np.ndarray:
    """States (k, d) of ``segment`` at ``times`` (k,) inside it, on its dense output.

    A segment recorded without dense output is interpolated linearly between its
    step ends.
    """
    times = np.asarray(times, float)
    if times.size == 0:
        return np.zeros((0, segment.x.shape[1]))
    if segment.dense is None or len(segment.t) < 2:
        return np.stack([np.interp(times, segment.t, segment.x[:, i])
                         for i in range(segment.x.shape[1])], axis=1)
    t0, h, th_end, y0, Q = segment.dense
    ends = t0 + th_end * h
    k = np.clip(np.searchsorted(ends, times, side="left"), 0, len(t0) - 1)
    theta = np.clip((times - t0[k]) / h[k], 0.0, th_end[k])
    ys = rk.dense_state(y0[k].T, Q[k].transpose(2, 1, 0), h[k], theta)   # (d, k)
    return ys.T


def _decimal_step(dt: float) -> tuple[int, int] | None:
    """(m, d) with dt = m / 10**d as ``dt`` is written shortest (0.1 -> (1, 1),
    2.5e-05 -> (25, 6)), or None when that is not exact in doubles."""
    sign, digits, exponent = Decimal(repr(float(dt))).as_tuple()
    if sign or not isinstance(exponent, int):
        return None
    m = int("".join(map(str, digits)))
    if exponent >= 0:
        return (m * 10**exponent, 0) if m * 10**exponent < 2**53 else None
    return (m, -exponent) if -exponent <= MAX_GRID_DECIMALS else None


def _grid(t_start: float, t_end: float, dt: float) -> np.ndarray:
    """Multiples of ``dt`` strictly inside (t_start, t_end).

    For a decimal step m / 10**d the k-th point is (k m) / 10**d, one correctly
    rounded division of exact integers: the double nearest to k·dt as written (0.3,
    not 3 * 0.1 = 0.30000000000000004).
    """
    first = math.floor(t_start / dt) + 1
    last = math.ceil(t_end / dt) - 1
    if last < first:
        return np.zeros(0)
    k = np.arange(first, last + 1, dtype=float)
    step = _decimal_step(dt)
    if step is not None and (last + 1) * step[0] < 2**53:
        grid = (k * step[0]) / float(10 ** step[1])
    else:
        grid = dt * k
    return grid[(grid > t_start) & (grid < t_end)]


def count_points(trace: Trace, dt: float | None) -> float:
    """About how many rows :func:`sample_trace` gives (before making them; a float,
    inf when ``dt`` is so small that t / dt overflows)."""
    total = 0.0
    for seg in trace.segments:
        t_start, t_end = float(seg.t[0]), float(seg.t[-1])
        inner = len(seg.t) - 2 if dt is None else (t_end - t_start) / dt + 1
        total += 2 + max(inner, 0.0)
    return total


def _smallest_step(trace: Trace) -> float:
    """The smallest ``dt`` whose points fit in :data:`MAX_OUTPUT_POINTS`."""
    fixed = 2 * len(trace.segments)          # each segment's first and last point
    span = sum(float(seg.t[-1] - seg.t[0]) for seg in trace.segments)
    room = MAX_OUTPUT_POINTS - fixed
    return span / room if room > 0 and span > 0 else math.inf


def _round_up(value: float, digits: int = 3) -> str:
    """``value`` rounded up to ``digits`` significant digits, as text."""
    if not math.isfinite(value) or value <= 0:
        return repr(value)
    scale = 10 ** (math.floor(math.log10(value)) - digits + 1)
    return f"{math.ceil(value / scale) * scale:.{digits}g}"


def sample_trace(trace: Trace, dt: float | None = None) -> Samples:
    """The points of ``trace`` (see the module docstring).

    Parameters
    ----------
    trace : Trace
    dt : float, optional
        Grid step [s] (> 0); None: the integrator's step ends.

    Returns
    -------
    Samples

    Raises
    ------
    ValueError
        ``dt`` not a positive finite number, or more than
        :data:`hybrid.limits.MAX_OUTPUT_POINTS` points.
    """
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt)
                               and dt > 0):
        raise ValueError(f"dt={dt!r}: expected a positive number of seconds")
    wanted = count_points(trace, dt)
    if not wanted <= MAX_OUTPUT_POINTS:
        shown = (f"about {wanted:,.0f}" if wanted < 1e15 else
                 f"about {wanted:.3g}" if math.isfinite(wanted) else "too many")
        raise ValueError(f"dt={dt!r}: the run would give {shown} points, more than "
                         f"the {MAX_OUTPUT_POINTS:,} an output may have (expected dt "
                         f">= {_round_up(_smallest_step(trace))} s for this run)")
    ts, js, modes, points, xs, rs = [], [], [], [], [], []
    last = len(trace.segments) - 1
    for k, seg in enumerate(trace.segments):
        t_start, t_end = float(seg.t[0]), float(seg.t[-1])
        if dt is None:
            inner_t, inner_x, kind = seg.t[1:-1], seg.x[1:-1], "step"
        else:
            inner_t = _grid(t_start, t_end, dt)
            inner_x, kind = dense_at(seg, inner_t), "sample"
        seg_t = np.concatenate([[t_start], inner_t, [t_end]])
        seg_x = np.concatenate([seg.x[:1], inner_x, seg.x[-1:]])
        ts.append(seg_t)
        xs.append(seg_x)
        n = len(seg_t)
        js.append(np.full(n, seg.j))
        modes += [seg.mode] * n
        points += ["initial" if k == 0 else "after_jump", *[kind] * (n - 2),
                   "final" if k == last else "before_jump"]
        rs.append(np.repeat(np.asarray(seg.registers, float).reshape(1, -1), n, axis=0))
    d, m = len(trace.state_names), len(trace.register_names)
    return Samples(t=np.concatenate(ts) if ts else np.zeros(0),
                   j=np.concatenate(js).astype(int) if js else np.zeros(0, int),
                   mode=tuple(modes), point=tuple(points),
                   x=np.concatenate(xs) if xs else np.zeros((0, d)),
                   registers=np.concatenate(rs) if rs else np.zeros((0, m)),
                   state_names=trace.state_names, register_names=trace.register_names)
