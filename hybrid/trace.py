"""The result of a simulation: a hybrid time domain per run.

A run is a sequence of flow *segments* (mode, times, states, dense output) separated
by *jumps* (t, j, transition, from, to, state before, state after).  Segment ``j``
lives on the interval [t_j, t_{j+1}] x {j} of hybrid time; an instantaneous visit of a
mode is a segment of one point.
"""
from __future__ import annotations

__all__ = ["Status", "Jump", "Segment", "Trace", "BatchResult", "BatchTables", "RowsAt",
           "repeating_cycle"]

import enum
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from . import rk


class Status(str, enum.Enum):
    """How a run ended. ``advice`` says what to change when the end is unwanted."""

    HORIZON = "horizon"
    MAX_JUMPS = "max_jumps"
    ZENO_INSTANT = "zeno_instant"
    INVARIANT_VIOLATED = "invariant_violated"
    NON_FINITE = "non_finite"
    STEP_UNDERFLOW = "step_underflow"
    MAX_STEPS = "max_steps"

    @property
    def advice(self) -> str:
        return _ADVICE[self]


_ADVICE = {
    Status.HORIZON: "the run reached the horizon",
    Status.MAX_JUMPS: "more jumps than simulation.max_jumps: the automaton may be "
                      "Zeno or chatter; run `verify check --only zeno`, or raise "
                      "simulation.max_jumps",
    Status.ZENO_INSTANT: "transitions kept firing at one instant (past "
                         "simulation.max_jumps_per_instant): a reset lands where another "
                         "guard already holds; add a `provided` or change the reset",
    Status.INVARIANT_VIOLATED: "the state left the mode's invariant without any "
                               "transition firing: add a transition out of the mode "
                               "before the invariant's boundary",
    Status.NON_FINITE: "a flow or the state became NaN or infinite: look for a "
                       "division by zero, log or sqrt of a negative number, or blow-up",
    Status.STEP_UNDERFLOW: "the step size fell below machine precision: the flow is "
                           "too stiff or discontinuous inside a mode (a sign() or abs() "
                           "in a flow with sliding?)",
    Status.MAX_STEPS: "the run spent its work budget (hybrid.limits.MAX_RUN_STEPS "
                      "steps plus jumps): shorten the horizon, loosen rtol/atol or "
                      "raise simulation.max_step",
}

STATUS_CODES: tuple[Status, ...] = tuple(Status)


def repeating_cycle(names: list[str]) -> list[str]:
    """The shortest repeating tail of a sequence of transition names, closed
    (``[a, b, a, b]`` -> ``[a, b, a]``); the last five names when none repeats."""
    for length in range(1, len(names) // 2 + 1):
        tail = names[-length:]
        if names[-2 * length:-length] == tail:
            return tail + [tail[0]]
    return names[-5:]


@dataclass(frozen=True)
class Jump:
    """A discrete transition at hybrid time (t, j-1) -> (t, j)."""

    t: float
    j: int
    transition: str
    source: str
    target: str
    before: np.ndarray
    after: np.ndarray
    registers_before: np.ndarray
    registers_after: np.ndarray


@dataclass(frozen=True)
class Segment:
    """A flow in one mode at jump count ``j``.

    t : (k,) times of the step ends (first entry the start of the segment);
    x : (k, d) states there; registers : (m,) constant along the flow.
    dense : None or (t0 (s,), h (s,), theta_end (s,), y0 (s, d), Q (s, d, p)) for the
    s steps, so that states between the points can be evaluated exactly as the
    integrator produced them: ``y0 + h * sum_j Q[..., j] * theta**(j+1)`` with p = 4
    (dopri5) or 7 (dop853) coefficients (:func:`hybrid.rk.dense_state`).
    """

    mode: str
    j: int
    t: np.ndarray
    x: np.ndarray
    registers: np.ndarray
    dense: tuple[np.ndarray, ...] | None = None

    def sample(self, per_step: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """Times (k,) and states (k, d) refined to ``per_step`` points per step on the
        dense output (just the step ends when the run was recorded without it)."""
        if self.dense is None or len(self.t) < 2 or per_step <= 1:
            return self.t, self.x
        t0, h, th_end, y0, Q = self.dense
        theta = np.linspace(0.0, 1.0, per_step + 1)[1:]
        th = theta[:, None] * th_end[None, :]                       # (p, s)
        ys = rk.dense_state(y0.T, Q.transpose(2, 1, 0), h, th)     # (p, d, s)
        ts = t0[None, :] + th * h[None, :]
        order_t = np.concatenate([[self.t[0]], ts.T.ravel()])
        order_x = np.concatenate([self.x[:1], ys.transpose(2, 0, 1).reshape(-1, ys.shape[1])])
        return order_t, order_x

    def evaluate(self, fn: Callable, parameters: np.ndarray, per_step: int = 8
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Times and values of a compiled batch function ``fn(t, X, R, P)`` along the
        segment (see :mod:`hybrid.compile` for the layout)."""
        t, x = self.sample(per_step)
        n = len(t)
        R = np.repeat(self.registers.reshape(-1, 1), n, axis=1)
        P = np.repeat(np.asarray(parameters, float).reshape(-1, 1), n, axis=1)
        return t, np.asarray(fn(t, x.T, R, P))


@dataclass(frozen=True)
class Trace:
    """One run: segments, jumps, and how it ended."""

    state_names: tuple[str, ...]
    register_names: tuple[str, ...]
    segments: tuple[Segment, ...]
    jumps: tuple[Jump, ...]
    status: Status
    t_final: float
    mode_final: str
    x_final: np.ndarray
    registers_final: np.ndarray
    parameters: np.ndarray
    parameter_names: tuple[str, ...] = ()
    message: str = ""
    index: int = 0
    seed: int | None = None
    horizon: float | None = None

    @property
    def n_jumps(self) -> int:
        return len(self.jumps)

    @property
    def jump_times(self) -> np.ndarray:
        return np.array([jp.t for jp in self.jumps])

    def states(self, per_step: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All segments concatenated: times (k,), states (k, d), segment index (k,)."""
        ts, xs, ks = [], [], []
        for k, seg in enumerate(self.segments):
            t, x = seg.sample(per_step)
            ts.append(t)
            xs.append(x)
            ks.append(np.full(len(t), k))
        return np.concatenate(ts), np.concatenate(xs), np.concatenate(ks)

    def _named(self, values: np.ndarray, names: Sequence[str]) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, values)}

    def to_dict(self) -> dict:
        """The JSON of ``verify simulate --format json`` (docs/FORMAT.md)."""
        names = (*self.state_names, *self.register_names)
        jumps = [{"t": jp.t, "j": jp.j, "transition": jp.transition, "from": jp.source,
                  "to": jp.target,
                  "before": self._named(np.concatenate([jp.before, jp.registers_before]),
                                        names),
                  "after": self._named(np.concatenate([jp.after, jp.registers_after]),
                                       names)}
                 for jp in self.jumps]
        first = self.segments[0] if self.segments else None
        initial = None if first is None else {
            "t": float(first.t[0]), "mode": first.mode,
            "state": self._named(first.x[0], self.state_names),
            "registers": self._named(first.registers, self.register_names)}
        return {"status": self.status.value, "message": self.message,
                "initial": initial, "jumps": jumps,
                "final": {"t": self.t_final, "mode": self.mode_final,
                          "state": self._named(self.x_final, self.state_names),
                          "registers": self._named(self.registers_final,
                                                   self.register_names)},
                "parameters": self._named(self.parameters, self.parameter_names),
                **({"seed": self.seed} if self.seed is not None else {}),
                **({"horizon": self.horizon} if self.horizon is not None else {})}


@dataclass(frozen=True)
class BatchTables:
    """A whole batch as flat arrays, for analyzers that work on all runs at once.

    Steps (s of them, sorted by run, then in time): ``step_run`` (s,), ``step_segment``
    (s,) global segment index, ``t0``, ``h``, ``theta`` (s,) (the step covers
    [t0, t0 + theta*h]); the step's start and end states and dense coefficients are
    row ``rows[i]`` of ``y0``, ``y1`` (s, d) and ``Q`` (s, d, p) (None when recorded
    without dense output), which are kept in the order the simulator produced them.

    Segments (g of them; run i owns ``segment_offset[i]`` to ``segment_offset[i+1]``,
    in hybrid-time order): ``segment_mode`` (g,) mode index, ``segment_t``
    (g,) start time, ``segment_x`` (g, d) start state, ``segment_registers`` (g, m).

    ``parameters`` (n, k) per run.  The same numbers as :meth:`BatchResult.trace`.
    """

    step_run: np.ndarray
    step_segment: np.ndarray
    t0: np.ndarray
    h: np.ndarray
    theta: np.ndarray
    rows: np.ndarray
    y0: np.ndarray
    y1: np.ndarray
    Q: np.ndarray | None
    segment_offset: np.ndarray
    segment_mode: np.ndarray
    segment_t: np.ndarray
    segment_x: np.ndarray
    segment_registers: np.ndarray
    parameters: np.ndarray

    def sample(self, per_step: int = 8, segments: np.ndarray | None = None
               ) -> tuple[np.ndarray, ...]:
        """Points of segments as :meth:`Segment.sample` gives them, all runs at once.

        Parameters
        ----------
        per_step : int
            Points per step on the dense output.
        segments : (g,) bool, optional
            Which segments to sample (default all).

        Returns
        -------
        t : (k,) times; x : (k, d) states; segment : (k,) global segment index; the
        points ordered by segment, then time (segment start first).
        """
        g = len(self.segment_t)
        keep = np.ones(g, bool) if segments is None else np.asarray(segments, bool)
        steps = np.flatnonzero(keep[self.step_segment])
        dense = self.Q is not None and per_step > 1
        p = per_step if dense else 1
        if dense and steps.size:
            theta = np.linspace(0.0, 1.0, per_step + 1)[1:]
            th = theta[:, None] * self.theta[None, steps]                 # (p, s)
            rows = self.rows[steps]
            Qt = self.Q[rows].transpose(2, 1, 0)
            y0t, h = self.y0[rows].T, self.h[steps]
            ys = rk.dense_state(y0t, Qt, h, th)                           # (p, d, s)
            t_pts = (self.t0[None, steps] + th * h[None, :]).T.ravel()
            x_pts = ys.transpose(2, 0, 1).reshape(-1, ys.shape[1])
        else:
            t_pts = self.t0[steps] + self.theta[steps] * self.h[steps]
            x_pts = self.y1[self.rows[steps]]
        # Steps are sorted by segment, so each kept segment's points are its start
        # followed by its steps' points: place the starts, the rest fills in order.
        chosen = np.flatnonzero(keep)
        count = np.bincount(self.step_segment[steps], minlength=g)[chosen] * p
        start_pos = np.arange(chosen.size) + np.concatenate([[0], np.cumsum(count)[:-1]])
        total = chosen.size + t_pts.size
        is_start = np.zeros(total, bool)
        is_start[start_pos] = True
        t = np.empty(total)
        x = np.empty((total, self.segment_x.shape[1]))
        seg = np.empty(total, dtype=int)
        t[start_pos], x[start_pos], seg[start_pos] = (self.segment_t[chosen],
                                                     self.segment_x[chosen], chosen)
        t[~is_start], x[~is_start] = t_pts, x_pts
        seg[~is_start] = np.repeat(self.step_segment[steps], p)
        return t, x, seg


class RowsAt:
    """Rows of a table (g, m) at indices (k,), gathered only when read.

    Compiled functions read ``R[i]`` / ``P[i]`` for the rows they use only, so passing
    ``RowsAt(table, index)`` instead of ``table[index].T`` skips the unused rows.
    """

    def __init__(self, table: np.ndarray, index: np.ndarray):
        self.table, self.index = table, index

    def __getitem__(self, i: int) -> np.ndarray:
        return self.table[self.index, i]


@dataclass(frozen=True)
class BatchResult:
    """Every run of a batch: final values as arrays, traces on demand.

    status : (n,) Status; t, x, registers, mode : final values ((n,), (n, d),
    (n, m), (n,) mode names); jumps : (n,) jump counts.  ``trace(i)`` builds run i's
    hybrid time domain from the recorded steps.
    """

    status: tuple[Status, ...]
    t: np.ndarray
    x: np.ndarray
    registers: np.ndarray
    mode: tuple[str, ...]
    n_jumps: np.ndarray
    messages: tuple[str, ...]
    build: Callable[[int], Trace] = field(repr=False, compare=False)
    seeds: tuple[int | None, ...] | None = None
    build_tables: Callable[[], BatchTables] | None = field(default=None, repr=False,
                                                           compare=False)
    #: Which simulation backend produced the batch ("numpy" or "numba"), and why the
    #: faster one did not run when it was not chosen (empty otherwise).
    backend: str = "numpy"
    backend_note: str = ""

    def __len__(self) -> int:
        return len(self.status)

    def tables(self) -> BatchTables:
        """All runs as flat arrays (see :class:`BatchTables`)."""
        if self.build_tables is None:
            raise ValueError("this BatchResult was built without its tables")
        return self.build_tables()

    def trace(self, i: int) -> Trace:
        return self.build(i)

    def traces(self) -> list[Trace]:
        return [self.build(i) for i in range(len(self))]
