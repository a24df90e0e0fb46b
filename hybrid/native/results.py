"""The numba kernel's flat output as the reference's :class:`~hybrid.trace.BatchResult`.

The kernel writes, per run, its final values and its stop message as numbers, and
for the whole batch flat record arrays (steps in run and time order, jumps
likewise; columns in :mod:`hybrid.native.constants`).  :func:`batch_result` turns
them into the :class:`BatchResult` :func:`hybrid.simulate.simulate` returns: the
message texts of ``hybrid.simulate._Run``, :class:`BatchTables` as views of the
record arrays (no per-step Python objects), and :class:`Trace` objects on demand.
"""
from __future__ import annotations

__all__ = ["batch_result", "message_text", "NativeRecords"]

from typing import Sequence

import numpy as np

from .. import limits
from ..compile import CompiledAutomaton
from ..model import SimulationSettings
from ..trace import (STATUS_CODES, BatchResult, BatchTables, Jump, Segment, Status, Trace,
                     repeating_cycle)
from . import constants as C


def message_text(compiled: CompiledAutomaton, settings: SimulationSettings,
                 horizon: float, status: Status, out_i: np.ndarray, out_f: np.ndarray,
                 zeno_names: Sequence[str], budget: int) -> str:
    """The text ``hybrid.simulate._Run`` gives the same stop.

    ``out_i``, ``out_f`` are the run's rows of the kernel's outputs; ``zeno_names``
    the transitions of the run's last instant (for ``zeno_instant``); ``budget`` the
    work budget of the batch.
    """
    a = compiled.automaton
    kind = C.MESSAGE_KINDS[int(out_i[C.OI_MSG_KIND])]
    mode = a.modes[int(out_i[C.OI_MSG_MODE])].name
    t, h = float(out_f[C.OF_MSG_T]), float(out_f[C.OF_MSG_H])
    count, count2 = int(out_i[C.OI_MSG_COUNT]), int(out_i[C.OI_MSG_COUNT2])
    if kind == "none":
        return ""
    if kind == "flow":
        return f"non-finite flow in mode {mode} at t={t:.12g}"
    if kind == "step":
        return f"{status.value} in mode {mode} at t={t:.12g} (step {h:.3g} s)"
    if kind in ("small_max_step", "small_flow"):
        head = (f"{C.MAX_SMALL_STEPS} steps in a row shorter than "
                f"{C.SMALL_STEP_OF_HORIZON:g} x horizon in mode {mode} at t={t:.12g}: ")
        if kind == "small_max_step":
            return head + (f"simulation.max_step = {settings.max_step:g} s is too small "
                           f"for the horizon {horizon:g} s (expected max_step >= "
                           f"horizon / {limits.MAX_RUN_STEPS:g})")
        return head + ("the flow is discontinuous there (sign, abs, where?) or too "
                       "stiff")
    if kind == "left_invariant":
        return f"left the invariant of mode {mode} at t={t:.12g}"
    if kind == "zeno":
        cycle = repeating_cycle(list(zeno_names))
        return f"{count} jumps at t={t:.12g}; cycle: " + " -> ".join(cycle)
    if kind == "max_jumps":
        return f"{count} jumps by t={t:.12g}"
    if kind == "reset":
        return (f"reset {a.transitions[int(out_i[C.OI_MSG_K])].name} gave a non-finite "
                f"value at t={t:.12g}")
    if kind == "entry_invariant":
        return f"entered mode {mode} outside its invariant at t={t:.12g}"
    why = ""
    if settings.max_step * budget < horizon:
        why = (f"; simulation.max_step = {settings.max_step:g} s cannot reach the "
               f"horizon {horizon:g} s in {budget} steps (expected "
               f"max_step >= horizon / {budget})")
    return (f"{count - 1} steps and {count2} jumps by t={t:.12g} in mode {mode}: more "
            f"than the {budget} steps plus jumps a run may take "
            f"(hybrid.limits.MAX_RUN_STEPS){why}")


class NativeRecords:
    """A finished batch's flat records: :meth:`tables` and :meth:`trace` on demand.

    Steps ``s`` and jumps ``J`` are views of the kernel's record arrays, sorted by
    run and then time (so a run's steps and jumps are contiguous slices).
    """

    def __init__(self, compiled: CompiledAutomaton, horizon: float, record: str,
                 inputs: np.ndarray, modes: np.ndarray, out_i: np.ndarray,
                 out_f: np.ndarray, recs, n_steps: int, n_jumps: int, seeds):
        a = compiled.automaton
        d, m = len(a.state), len(a.registers)
        self.a, self.horizon, self.seeds = a, horizon, seeds
        self.X0, self.R0, self.P0 = inputs[:, :d], inputs[:, d:d + m], inputs[:, d + m:]
        self.mode0 = modes
        self.status = tuple(STATUS_CODES[int(k)] for k in out_i[:, C.OI_STATUS])
        self.t = out_f[:, C.OF_T]
        self.x, self.r = out_f[:, C.OF_X:C.OF_X + d], out_f[:, C.OF_X + d:]
        self.mode, self.jumps = out_i[:, C.OI_MODE], out_i[:, C.OI_JUMPS]
        self.messages: tuple[str, ...] = ()
        si, sf = recs.steps
        self.step_run, self.step_j = si[:n_steps, C.SI_RUN], si[:n_steps, C.SI_SEGMENT]
        self.t0, self.h = sf[:n_steps, C.SF_T0], sf[:n_steps, C.SF_H]
        self.theta = sf[:n_steps, C.SF_THETA]
        self.y0 = sf[:n_steps, C.SF_Y0:C.SF_Y0 + d]
        self.y1 = sf[:n_steps, C.SF_Y0 + d:C.SF_Y0 + 2 * d]
        # As the reference: no dense coefficients without a recorded step.
        self.Q = (sf[:n_steps, C.SF_Y0 + 2 * d:].reshape(n_steps, d, recs.p)
                  if record == "dense" and n_steps else None)
        ji, jf = recs.jumps
        self.jump_run, self.jump_j = ji[:n_jumps, C.JI_RUN], ji[:n_jumps, C.JI_J]
        self.jump_k, self.jump_t = ji[:n_jumps, C.JI_K], jf[:n_jumps, C.JF_T]
        base = C.JF_XB
        self.xb, self.rb = jf[:n_jumps, base:base + d], jf[:n_jumps, base + d:base + d + m]
        self.xa = jf[:n_jumps, base + d + m:base + 2 * d + m]
        self.ra = jf[:n_jumps, base + 2 * d + m:]
        n = len(self.t)
        self.step_bounds = np.searchsorted(self.step_run, np.arange(n + 1))
        self.jump_bounds = np.searchsorted(self.jump_run, np.arange(n + 1))

    def jump_range(self, i: int) -> tuple[int, int]:
        """Rows [lo, hi) of run ``i``'s jumps."""
        return int(self.jump_bounds[i]), int(self.jump_bounds[i + 1])

    def tables(self) -> BatchTables:
        """:class:`BatchTables` of the batch; ``rows`` is the identity (the records
        are already in run and time order)."""
        d, m = self.X0.shape[1], self.R0.shape[1]
        offset = np.concatenate([[0], np.cumsum(np.diff(self.jump_bounds) + 1)])
        g = int(offset[-1])
        seg_mode = np.empty(g, dtype=np.int64)
        seg_t, seg_x, seg_r = np.empty(g), np.empty((g, d)), np.empty((g, m))
        first = offset[:-1]
        seg_mode[first], seg_t[first] = self.mode0, 0.0
        seg_x[first], seg_r[first] = self.X0, self.R0
        rows = offset[self.jump_run] + self.jump_j
        targets = np.array([self.a.mode_index(tr.target) for tr in self.a.transitions],
                           dtype=np.int64)
        if len(rows):
            seg_mode[rows] = targets[self.jump_k]
        seg_t[rows], seg_x[rows], seg_r[rows] = self.jump_t, self.xa, self.ra
        return BatchTables(step_run=self.step_run,
                           step_segment=offset[self.step_run] + self.step_j, t0=self.t0,
                           h=self.h, theta=self.theta, rows=np.arange(len(self.step_run)),
                           y0=self.y0, y1=self.y1, Q=self.Q, segment_offset=offset,
                           segment_mode=seg_mode, segment_t=seg_t, segment_x=seg_x,
                           segment_registers=seg_r, parameters=self.P0)

    def _jumps_of(self, i: int) -> list[Jump]:
        a = self.a
        out = []
        lo, hi = self.jump_range(i)
        for row in range(lo, hi):
            tr = a.transitions[int(self.jump_k[row])]
            out.append(Jump(t=float(self.jump_t[row]), j=int(self.jump_j[row]),
                            transition=tr.name, source=tr.source, target=tr.target,
                            before=self.xb[row].copy(), after=self.xa[row].copy(),
                            registers_before=self.rb[row].copy(),
                            registers_after=self.ra[row].copy()))
        return out

    def trace(self, i: int) -> Trace:
        """Run ``i`` as a :class:`Trace`, the same as the reference's builder."""
        if not 0 <= i < len(self.t):
            raise IndexError(f"run index i={i}: expected 0 <= i < {len(self.t)}")
        a = self.a
        jumps = self._jumps_of(i)
        s0, s1 = int(self.step_bounds[i]), int(self.step_bounds[i + 1])
        # A run's steps are in time order, so each segment's steps are one slice.
        cuts = s0 + np.searchsorted(self.step_j[s0:s1], np.arange(len(jumps) + 2))
        segments = []
        start_t, start_x, start_r = 0.0, self.X0[i], self.R0[i]
        start_mode = a.modes[int(self.mode0[i])].name
        for j in range(len(jumps) + 1):
            sl = slice(int(cuts[j]), int(cuts[j + 1]))
            ts = np.concatenate([[start_t], self.t0[sl] + self.theta[sl] * self.h[sl]])
            xs = np.concatenate([np.asarray(start_x)[None, :], self.y1[sl]])
            dense = None
            if self.Q is not None:
                dense = (self.t0[sl].copy(), self.h[sl].copy(), self.theta[sl].copy(),
                         self.y0[sl].copy(), self.Q[sl].copy())
            segments.append(Segment(mode=start_mode, j=j, t=ts, x=xs,
                                    registers=np.array(start_r, dtype=float),
                                    dense=dense))
            if j < len(jumps):
                jp = jumps[j]
                start_t, start_x, start_r = jp.t, jp.after, jp.registers_after
                start_mode = jp.target
        seed = None if self.seeds is None else self.seeds[i]
        return Trace(state_names=a.state, register_names=a.registers,
                     segments=tuple(segments), jumps=tuple(jumps), status=self.status[i],
                     t_final=float(self.t[i]), mode_final=a.modes[int(self.mode[i])].name,
                     x_final=self.x[i].copy(), registers_final=self.r[i].copy(),
                     parameters=self.P0[i].copy(), parameter_names=a.parameter_names,
                     message=self.messages[i], index=i, seed=seed, horizon=self.horizon)


def batch_result(compiled: CompiledAutomaton, settings: SimulationSettings,
                 horizon: float, record: str, inputs: np.ndarray, modes: np.ndarray,
                 out_i: np.ndarray, out_f: np.ndarray, recs, n_steps: int, n_jumps: int,
                 seeds: Sequence[int] | None, budget: int) -> BatchResult:
    """The :class:`BatchResult` of a finished native batch (``backend="numba"``)."""
    flat = NativeRecords(compiled, horizon, record, inputs, modes, out_i, out_f, recs,
                         n_steps, n_jumps, seeds)
    a = compiled.automaton
    names = [tr.name for tr in a.transitions]
    messages = []
    for i, status in enumerate(flat.status):
        zeno: list[str] = []
        if C.MESSAGE_KINDS[int(out_i[i, C.OI_MSG_KIND])] == "zeno":
            _, hi = flat.jump_range(i)
            count = int(out_i[i, C.OI_MSG_COUNT])
            zeno = [names[k] for k in flat.jump_k[hi - count:hi]]
        messages.append(message_text(compiled, settings, horizon, status, out_i[i],
                                     out_f[i], zeno, budget))
    flat.messages = tuple(messages)
    mode_names = a.mode_names
    return BatchResult(status=flat.status, t=flat.t.copy(), x=flat.x.copy(),
                       registers=flat.r.copy(),
                       mode=tuple(mode_names[int(q)] for q in flat.mode),
                       n_jumps=flat.jumps.copy(), messages=flat.messages,
                       build=flat.trace, seeds=None if seeds is None else tuple(seeds),
                       build_tables=flat.tables, backend="numba")
