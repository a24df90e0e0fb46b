"""The batch hybrid simulator: one entry point, :func:`simulate`.

A batch of n runs is advanced together, each with its own time, adaptive
Dormand-Prince 5(4) step, mode and registers (component-major arrays, see
:mod:`hybrid.compile`).  Per accepted step, every guard of the run's mode is sampled
on the dense output (:mod:`hybrid.events`); the earliest crossing is located to
``event_tol`` seconds and the step is cut there.  The semantics are those of
docs/FORMAT.md ("Simulation semantics"):

* a transition fires when its guard goes from > 0 to holding along the flow, or when
  its condition already holds on entry into a mode (at the start and after each
  jump), ``provided`` permitting at that instant;
* the state at a jump is the one just after the crossing, and the transition just
  taken is not re-fired at the same instant when its reset leaves its guard within
  ``GUARD_BAND`` of zero (the crossing it came through);
* when several transitions fire at one instant, the one listed first wins;
* event iteration at one instant stops after ``max_jumps_per_instant`` jumps with
  status ``zeno_instant`` and the cycle of transitions named.

Switching transitions (``switching: {rate, dwell}``) fire at random instants: on entry
into a mode each of its switching transitions gets a ring time ``t_entry + dwell +
E / rate`` (E a standard exponential; :class:`hybrid.events.SwitchingClocks`); a step
never passes the earliest ring, so the ring is an event at a known time, met exactly.  At a ring no deterministic transition
fired (they keep priority); the transition fires if its ``provided`` holds, else it
waits for its next ring (``ring + E' / rate``).  Run i draws its E's from its own
stream, :func:`switching_generator` of its seed (of i when the batch has no seeds), so
a run replayed alone from its seed has the same switching signal.  Automata without
switching transitions take none of these paths.
"""
from __future__ import annotations

__all__ = ["simulate", "GUARD_BAND", "SWITCHING_SPAWN_KEY", "SWITCHING_BLOCK",
           "switching_generator"]

from dataclasses import replace
from typing import Mapping, Sequence

import numpy as np

from . import events, limits, rk
from .events import SWITCHING_BLOCK, SWITCHING_SPAWN_KEY, switching_generator
from .tableaus import METHODS
from .compile import CompiledAutomaton, compile_automaton
from .model import HybridAutomaton, SimulationSettings
from .trace import (STATUS_CODES, BatchResult, BatchTables, Jump, Segment, Status, Trace,
                    repeating_cycle)

#: Absolute part of the band around zero inside which a guard just crossed counts as
#: "on the surface it came through"; the relative part is 10 event tolerances times
#: the guard's rate of change.
GUARD_BAND = 1e-9
#: Relative machine-precision floor of a step (below it: ``step_underflow``).
STEP_FLOOR = 16 * np.finfo(float).eps
#: A run whose step-size controller keeps choosing steps below
#: max(SMALL_STEP * (1 + |t|), SMALL_STEP_OF_HORIZON * horizon) for more than
#: MAX_SMALL_STEPS accepted steps in a row is crawling across a discontinuity of its
#: flow (e.g. sign(x) at x = 0) or is too stiff: it stops with step_underflow.
#: Below this step (relative to 1 + |t|) a guard is taken as resolved whatever its
#: samples say (a discontinuous guard never would be).
RESOLUTION_FLOOR = 1e-7
#: The next step of a run is at most this many times |g| / |dg/dt| of each positive
#: guard of its mode at the step end: a guard that changes fast compared to its
#: distance from zero (an oscillating one, or one about to cross) is never stepped
#: over by sampling too sparsely (aliasing).
GUARD_STEP_FACTOR = 3.0
SMALL_STEP = 1e-9
SMALL_STEP_OF_HORIZON = 1e-7
MAX_SMALL_STEPS = 1000
#: Work budget of one run (steps, accepted or retried, plus jumps; see
#: :data:`hybrid.limits.MAX_RUN_STEPS`): past it the run ends with ``max_steps``.
MAX_RUN_STEPS = limits.MAX_RUN_STEPS
RUNNING = -1
RECORD_LEVELS = ("dense", "steps", "jumps")
_CODE = {s: k for k, s in enumerate(STATUS_CODES)}


def simulate(model: HybridAutomaton | CompiledAutomaton, *, n: int | None = None,
             initial_state: np.ndarray | None = None,
             parameters: Mapping[str, np.ndarray] | None = None,
             initial_registers: np.ndarray | None = None,
             initial_mode: str | None = None, horizon: float | None = None,
             settings: SimulationSettings | None = None, record: str = "dense",
             seeds: Sequence[int] | None = None,
             backend: str | None = None) -> BatchResult:
    """Simulate a batch of runs of a hybrid automaton.

    Parameters
    ----------
    model : HybridAutomaton or CompiledAutomaton
        Compile once and pass the compiled automaton when simulating repeatedly.
    n : int, optional
        Number of runs; default: the length of ``initial_state``, else 1.
    initial_state : (n, d) array, optional
        Initial states; default: the file's ``initial.state`` (per run parameters).
    parameters : mapping name -> (n,) array, optional
        Per-run parameter values (scenario draws); others take the file's values and
        derived parameters follow.
    initial_registers : (n, m) array, optional
        Default: the file's ``initial.registers``.
    initial_mode : str, optional
        Default: the file's ``initial.mode``.
    horizon : float, optional
        End time in seconds; default ``settings.horizon``.
    settings : SimulationSettings, optional
        Tolerances and limits; default: the file's ``simulation:`` section.
    record : {"dense", "steps", "jumps"}
        What the traces keep: step ends with dense output, step ends only, or only
        jumps and the final state (cheapest, for large campaigns).
    seeds : sequence of int, optional
        Seeds that produced the runs' scenario draws, kept in the result for replay;
        run i's switching signal (switching transitions) is drawn from
        :func:`switching_generator` of ``seeds[i]``, or of ``i`` without seeds.
    backend : {"auto", "numpy", "numba"}, optional
        Default: ``settings.backend`` (the file's ``simulation.backend``, "auto"):
        the compiled kernel (:mod:`hybrid.native`) when numba is installed, the
        automaton has no feature it lacks and compiling pays (a batch of
        ``hybrid.native.AUTO_MIN_RUNS`` runs or more, or a kernel already compiled
        in this process), else this module.  Both give the same results;
        ``BatchResult.backend`` says which ran (``backend_note`` why numpy ran).

    Returns
    -------
    BatchResult
    """
    compiled = model if isinstance(model, CompiledAutomaton) else compile_automaton(model)
    a = compiled.automaton
    settings = settings or a.simulation
    horizon = settings.horizon if horizon is None else float(horizon)
    if not np.isfinite(horizon) or horizon < 0:
        raise ValueError(f"horizon={horizon!r}: expected a finite time >= 0 seconds")
    if record not in RECORD_LEVELS:
        raise ValueError(f"record={record!r}: expected one of {RECORD_LEVELS}")
    if settings.method not in METHODS:
        raise ValueError(f"settings.method={settings.method!r}: expected one of "
                         f"{tuple(METHODS)}")
    if n is None:
        n = 1 if initial_state is None else int(np.shape(initial_state)[0])
    if n < 0:
        raise ValueError(f"n={n!r}: expected a number of runs >= 0")
    P = compiled.parameter_matrix(n, dict(parameters) if parameters else None)
    if initial_state is None:
        X = compiled.initial_state(P)
    else:
        X = np.array(initial_state, dtype=float).reshape(n, compiled.dim).T.copy()
    if initial_registers is None:
        R = compiled.initial_registers(X, P)
    else:
        R = np.array(initial_registers, dtype=float).reshape(n, compiled.n_registers).T.copy()
    mode0 = a.mode_index(initial_mode or a.initial.mode)
    from .native import choose_backend, simulate_native   # numba only when used
    chosen, note = choose_backend(compiled, settings, backend, n)
    if chosen == "numba":
        return simulate_native(compiled, settings, horizon, record, X, R, P,
                               np.full(n, mode0, dtype=int), seeds)
    run = _Run(compiled, settings, horizon, record, X, R, P,
               np.full(n, mode0, dtype=int), seeds)
    # NaN and overflow are statuses of the run (non_finite), not warnings.
    with np.errstate(all="ignore"):
        run.execute()
    result = run.result(seeds)
    return replace(result, backend_note=note) if note else result


class _Run:
    """Mutable working arrays of one call of :func:`simulate` (never escapes it)."""

    def __init__(self, compiled: CompiledAutomaton, settings: SimulationSettings,
                 horizon: float, record: str, X: np.ndarray, R: np.ndarray,
                 P: np.ndarray, mode: np.ndarray, seeds: Sequence[int] | None = None):
        self.c = compiled
        self.s = settings
        self.tableau = METHODS[settings.method]
        self.horizon = horizon
        self.record = record
        n = X.shape[1]
        self.n = n
        self.t = np.zeros(n)
        self.X, self.R, self.P, self.mode = X, R, P, mode
        self.F = np.zeros_like(X)
        self.h = np.zeros(n)
        self.status = np.full(n, RUNNING)
        self.message = [""] * n
        self.jumps = np.zeros(n, dtype=int)
        self.instant_t = np.full(n, np.nan)
        self.instant_log: dict[int, list[int]] = {}
        self.band_rate = np.zeros(n)   # |dg/dt| of the guard just taken, per run
        self.small_steps = np.zeros(n, dtype=int)
        self.work = np.zeros(n, dtype=np.int64)    # steps tried per run (budget)
        self.budget = int(MAX_RUN_STEPS)
        self.t_start = self.t.copy()
        self.X_start, self.R_start, self.mode_start = X.copy(), R.copy(), mode.copy()
        # Recorded steps: arrays per accepted batch step; jumps likewise.
        self.steps: list[tuple[np.ndarray, ...]] = []
        self.jump_rec: list[tuple[np.ndarray, ...]] = []
        self.random = compiled.has_switching
        if self.random:
            self.clocks = events.SwitchingClocks(compiled, X, R, P, seeds)
            for i, message in self.clocks.invalid():
                self._stop(i, Status.NON_FINITE, message)

    # ------------------------------------------------------------ functions
    def _rhs(self, idx: np.ndarray):
        """Right-hand side for runs ``idx`` (their modes fixed during a step).

        When ``idx`` is sorted by mode (as :meth:`_advance` arranges) each mode's runs
        are one slice, so the stages work on views instead of gathered copies.
        """
        modes = self.mode[idx]
        R, P = self.R[:, idx], self.P[:, idx]
        flows = self.c.flows
        if modes.size == 0 or modes[0] == modes[-1] and np.all(modes == modes[0]):
            f = flows[modes[0]] if modes.size else flows[0]
            return lambda t, Y: f(t, Y, R, P)
        if np.all(modes[1:] >= modes[:-1]):
            cuts = np.flatnonzero(np.diff(modes)) + 1
            bounds = np.concatenate([[0], cuts, [modes.size]])
            groups = [(flows[modes[a]], slice(a, b), R[:, a:b], P[:, a:b])
                      for a, b in zip(bounds[:-1], bounds[1:])]
        else:
            groups = [(flows[q], g, R[:, g], P[:, g]) for q in np.unique(modes)
                      for g in [np.flatnonzero(modes == q)]]

        def rhs(t: np.ndarray, Y: np.ndarray) -> np.ndarray:
            out = np.empty_like(Y)
            for f, g, Rg, Pg in groups:
                out[:, g] = f(t[g], Y[:, g], Rg, Pg)
            return out
        return rhs

    def _flow_at(self, idx: np.ndarray) -> np.ndarray:
        return self._rhs(idx)(self.t[idx], self.X[:, idx])

    # ------------------------------------------------------------ main loop
    def execute(self) -> None:
        everyone = np.arange(self.n)
        self._settle(everyone, np.full(self.n, -1), at_start=True)
        self._start_flow(np.nonzero(self.status == RUNNING)[0], new_step=True)
        while True:
            act = np.nonzero(self.status == RUNNING)[0]
            if act.size == 0:
                break
            self._advance(act[np.argsort(self.mode[act], kind="stable")])

    def _start_flow(self, idx: np.ndarray, new_step: bool) -> None:
        """Derivative (and, if ``new_step``, a starting step) after entry into a mode."""
        if idx.size == 0:
            return
        if self.random:
            self.clocks.schedule(idx, self.t[idx], self.mode[idx])
        F = self._flow_at(idx)
        bad = ~np.all(np.isfinite(F), axis=0)
        if bad.any():
            for i in idx[bad]:
                self._stop(i, Status.NON_FINITE,
                           f"non-finite flow in mode {self._mode_name(i)} at "
                           f"t={self.t[i]:.12g}")
        self.F[:, idx] = F
        if new_step:
            limit = np.maximum(np.minimum(self.horizon - self.t[idx], self.s.max_step),
                               0.0)
            self.h[idx] = rk.initial_step(self._rhs(idx), self.t[idx], self.X[:, idx],
                                          F, self.s.rtol, self.s.atol, limit,
                                          self.tableau.error_order)
        done = self.t[idx] >= self.horizon
        for i in idx[done & (self.status[idx] == RUNNING)]:
            self._stop(i, Status.HORIZON, "")

    def _advance(self, act: np.ndarray) -> None:
        s = self.s
        t, Y, F = self.t[act], self.X[:, act], self.F[:, act]
        h = np.minimum(np.minimum(self.h[act], self.horizon - t), s.max_step)
        # The work budget: one check per batch step.
        self.work[act] += 1
        spent = self.work[act] + self.jumps[act] > self.budget
        if spent.any():
            for k in np.nonzero(spent)[0]:
                self._stop_budget(act[k])
            keep = ~spent
            if not keep.any():
                return
            act, t, h = act[keep], t[keep], h[keep]
            Y, F = self.X[:, act], self.F[:, act]
        limited = None
        if self.random:
            # A step ends at the earliest ring at the latest: a scheduled switch is an
            # event at a known time.
            to_ring = self.clocks.next_ring[act] - t
            limited = to_ring < h
            if limited.any():
                wanted, h = h, np.where(limited, to_ring, h)
            else:
                limited = None
        step = rk.rk_step(self.tableau, self._rhs(act), t, Y, F, h)
        norm = rk.error_norm(self.tableau, step.error, Y, step.y_new, s.rtol, s.atol)
        factor = rk.step_factor(norm, self.tableau.error_order)
        ok = norm <= 1.0
        self.h[act] = h * np.where(ok, factor, np.minimum(factor, 1.0))
        if limited is not None:
            # A step cut short by a ring says little about the step size: the one
            # the controller wanted stays on offer.
            self.h[act] = np.where(limited & ok, np.maximum(self.h[act], wanted),
                                   self.h[act])
        floor = STEP_FLOOR * np.maximum(1.0, np.abs(t))
        for k in np.nonzero(~ok & (self.h[act] < floor))[0]:
            i = act[k]
            kind = Status.NON_FINITE if not np.isfinite(norm[k]) else Status.STEP_UNDERFLOW
            self._stop(i, kind, f"{kind.value} in mode {self._mode_name(i)} at "
                                f"t={t[k]:.12g} (step {h[k]:.3g} s)")
        if ok.any():
            sel = np.nonzero(ok)[0]
            self._accept(act[sel], t[sel], Y[:, sel], h[sel], step.y_new[:, sel],
                         step.f_new[:, sel], step.Q[:, :, sel])

    # ------------------------------------------------------------ events
    def _accept(self, idx, t0, y0, h, y1, f1, Q) -> None:
        na = idx.size
        theta_event = np.full(na, np.inf)
        theta_inv = np.full(na, np.inf)
        cand: list[tuple[int, np.ndarray, np.ndarray]] = []   # (transition, local, theta)
        modes = self.mode[idx]
        tol = self.s.event_tol / h
        # Steps too long for a guard are retried shorter (above a floor, where a
        # discontinuous guard could never be resolved).
        reject = np.zeros(na, dtype=bool)
        may_reject = h > RESOLUTION_FLOOR * (1 + np.abs(t0))
        h_guard = np.full(na, np.inf)
        for q in np.unique(modes):
            loc = np.nonzero(modes == q)[0]
            trs = self.c.transitions_from[q]
            inv = self.c.invariants[q]
            if not trs and inv is None:
                continue
            # Guards at the samples and the midpoints, invariants at the samples:
            # one dense evaluation and one call per guard.
            S = events.SAMPLES.size
            probes = events.PROBES if trs else events.SAMPLES
            th = np.broadcast_to(probes[:, None], (probes.size, loc.size))     # (S', nl)
            yl, Ql, hl, tl = y0[:, loc], Q[:, :, loc], h[loc], t0[loc]
            Ys = rk.dense_state(yl, Ql, hl, th)                               # (S', d, nl)
            t_all = tl[None, :] + th * hl[None, :]
            X_all = Ys.transpose(1, 0, 2)                                     # (d, S', nl)
            ts, Xs = t_all[:S], X_all[:, :S]
            Rs = self.R[:, idx[loc]][:, None, :]
            Ps = self.P[:, idx[loc]][:, None, :]
            ctx = _DenseContext(self, idx[loc], tl, yl, Ql, hl)
            for k in trs:
                g_all = self.c.guards[k](t_all, X_all, Rs, Ps)
                rate = self.c.guard_rates[k](ts, Xs, Rs, Ps)
                guard_of = (lambda sel, k=k: ctx.subset(sel).guard(k))
                if self.c.either and self.c.either[k]:
                    # Crossed in either direction: the downward crossing of sign*g,
                    # sign the side the step starts on.
                    sign = events.orientation(g_all[0], rate[0])
                    g_all, rate = g_all * sign, rate * sign
                    guard_of = (lambda sel, k=k, sign=sign:
                                _signed(ctx.subset(sel).guard(k), sign[sel]))
                g, g_mid = g_all[:S], g_all[S:]
                reject[loc] |= may_reject[loc] & events.under_resolved(
                    g, rate * h[loc][None, :], g_mid)
                with np.errstate(divide="ignore", invalid="ignore"):
                    scale = np.where(g[-1] > 0, g[-1] / np.abs(rate[-1]), np.inf)
                h_guard[loc] = np.minimum(h_guard[loc], GUARD_STEP_FACTOR * scale)
                strict = np.full(loc.size, self.c.strict[k])
                theta = events.first_crossing(g, rate, strict, guard_of, tol[loc])
                hit = np.isfinite(theta)
                if not hit.any():
                    continue
                local = loc[hit]
                cand.append((k, local, theta[hit]))
                theta_event[local] = np.minimum(theta_event[local], theta[hit])
            if inv is not None:
                ok = inv(ts, Xs, Rs, Ps)
                bad = ~ok[1:]
                has = bad.any(axis=0)
                if has.any():
                    f_loc = np.nonzero(has)[0]
                    first = np.argmax(bad[:, f_loc], axis=0)
                    sub = ctx.subset(f_loc)
                    theta_inv[loc[f_loc]] = events.locate_change(
                        sub.invariant(q), events.SAMPLES[first], events.SAMPLES[first + 1],
                        tol[loc][f_loc])
        if reject.any():
            self.h[idx[reject]] = 0.5 * h[reject]
            keep = ~reject
            new = np.cumsum(keep) - 1
            cand = [(k, new[local[keep[local]]], theta[keep[local]])
                    for k, local, theta in cand if keep[local].any()]
            idx, t0, y0, h, y1, f1, Q = (idx[keep], t0[keep], y0[:, keep], h[keep],
                                         y1[:, keep], f1[:, keep], Q[:, :, keep])
            theta_event, theta_inv, tol = theta_event[keep], theta_inv[keep], tol[keep]
            h_guard = h_guard[keep]
            if idx.size == 0:
                return
        # Floor the guard's bound so that a guard sitting at zero cannot stall a run.
        floor = RESOLUTION_FLOOR * (1 + np.abs(t0 + h))
        self.h[idx] = np.minimum(self.h[idx], np.maximum(h_guard, floor))
        self._finish_steps(idx, t0, y0, h, y1, f1, Q, theta_event, theta_inv, cand, tol)

    def _finish_steps(self, idx, t0, y0, h, y1, f1, Q, theta_event, theta_inv, cand,
                      tol) -> None:
        na = idx.size
        # The invariant left clearly before any guard: the run stops there.  Left at
        # the instant a guard fires (the guard and the invariant share a surface, as
        # h <= 0 and h >= 0): the transition wins, and only a run in which none fires
        # stops.
        leaves = np.isfinite(theta_inv)
        early = leaves & (theta_inv < theta_event - tol)
        tie = leaves & ~early
        cut = np.minimum(np.where(early, theta_inv, theta_event), 1.0)
        full = cut >= 1.0
        y_end = np.where(full, y1, rk.dense_state(y0, Q, h, cut))
        t_end = np.where(full, t0 + h, t0 + cut * h)
        # A step sized to end at the horizon ends exactly there (no sliver step left).
        at_horizon = full & (h >= (self.horizon - t0) * (1 - 1e-14))
        t_end = np.where(at_horizon, self.horizon, t_end)
        at_ring = None
        if self.random:
            # Likewise a step sized to end at a ring ends exactly at the ring time.
            ring = self.clocks.next_ring[idx]
            at_ring = full & ~at_horizon & (h >= (ring - t0) * (1 - 1e-14))
            t_end = np.where(at_ring, ring, t_end)
        self._record_steps(idx, t0, h, cut, y0, Q, y_end)
        small = full & (h < np.maximum(SMALL_STEP * (1 + np.abs(t0)),
                                       SMALL_STEP_OF_HORIZON * self.horizon))
        self.small_steps[idx] = np.where(small, self.small_steps[idx] + 1, 0)
        for k in np.nonzero(self.small_steps[idx] > MAX_SMALL_STEPS)[0]:
            i = idx[k]
            if h[k] >= self.s.max_step * (1 - 1e-9):
                self._stop(i, Status.STEP_UNDERFLOW,
                           f"{MAX_SMALL_STEPS} steps in a row shorter than "
                           f"{SMALL_STEP_OF_HORIZON:g} x horizon in mode "
                           f"{self._mode_name(i)} at t={t_end[k]:.12g}: "
                           f"simulation.max_step = {self.s.max_step:g} s is too small "
                           f"for the horizon {self.horizon:g} s (expected max_step >= "
                           f"horizon / {limits.MAX_RUN_STEPS:g})")
                continue
            self._stop(i, Status.STEP_UNDERFLOW,
                       f"{MAX_SMALL_STEPS} steps in a row shorter than "
                       f"{SMALL_STEP_OF_HORIZON:g} x horizon in mode {self._mode_name(i)} "
                       f"at t={t_end[k]:.12g}: the flow is discontinuous there (sign, "
                       f"abs, where?) or too stiff")
        self.t[idx] = t_end
        self.X[:, idx] = y_end
        self.F[:, idx] = f1
        # Winners: among transitions located within one event tolerance of the
        # earliest, the first listed whose `provided` holds at the event state.
        winner = np.full(na, -1)
        cand.sort(key=lambda c: c[0])
        for k, local, theta in cand:
            near = (theta <= theta_event[local] + tol[local]) & ~early[local] \
                   & (winner[local] < 0)
            if not near.any():
                continue
            loc = local[near]
            prov = self.c.provided[k]
            if prov is not None:
                i = idx[loc]
                okp = prov(self.t[i], self.X[:, i], self.R[:, i], self.P[:, i])
                loc = loc[okp]
            winner[loc] = k
        violated = early | (tie & (winner < 0))
        for k in np.nonzero(violated)[0]:
            i = idx[k]
            self._stop(i, Status.INVARIANT_VIOLATED,
                       f"left the invariant of mode {self._mode_name(i)} at "
                       f"t={t_end[k]:.12g}")
        if at_ring is not None:
            # A switching transition fires at its ring unless a deterministic one
            # fired (priority) or the run stopped.
            rung = at_ring & (winner < 0) & ~violated & (self.status[idx] == RUNNING)
            if rung.any():
                i = idx[rung]
                winner[rung] = self.clocks.ring(i, self.t[i], self.X[:, i], self.R[:, i],
                                                self.P[:, i])
        stopped_early = ~full & ~violated
        # A cut step changes the derivative only where a jump happens; elsewhere the
        # flow continues and the FSAL derivative must be recomputed at the cut.
        recompute = idx[stopped_early & (winner < 0)]
        if recompute.size:
            self.F[:, recompute] = self._flow_at(recompute)
        jumping = winner >= 0
        if jumping.any():
            self._jump(idx[jumping], winner[jumping])
        running = idx[self.status[idx] == RUNNING]
        for i in running[self.t[running] >= self.horizon]:
            self._stop(i, Status.HORIZON, "")

    # ------------------------------------------------------------ jumps
    def _jump(self, idx: np.ndarray, trans: np.ndarray) -> None:
        """Fire transitions ``trans`` for runs ``idx``, then iterate at the instant."""
        for k in np.unique(trans):
            sel = idx[trans == k]
            self._fire(sel, k)
        live = idx[self.status[idx] == RUNNING]
        self._settle(live, trans[self.status[idx] == RUNNING])
        live = live[self.status[live] == RUNNING]
        self._start_flow(live, new_step=False)

    def _fire(self, sel: np.ndarray, k: int) -> None:
        c = self.c
        t, X, R, P = self.t[sel], self.X[:, sel], self.R[:, sel], self.P[:, sel]
        Z = c.resets[k](t, X, R, P)
        d = c.dim
        Xn, Rn = Z[:d], Z[d:]
        self.jump_rec.append((sel.copy(), t.copy(), self.jumps[sel] + 1,
                              np.full(sel.size, k), X.copy(), R.copy(), Xn.copy(),
                              Rn.copy()))
        # The band of the just-taken guard uses its rate before the jump.
        self.band_rate[sel] = np.abs(c.guard_rates[k](t, X, R, P))
        self.X[:, sel] = Xn
        self.R[:, sel] = Rn
        self.mode[sel] = c.targets[k]
        self.jumps[sel] += 1
        for i in sel:
            if self.instant_t[i] == self.t[i]:
                self.instant_log[int(i)].append(k)
            else:
                self.instant_t[i] = self.t[i]
                self.instant_log[int(i)] = [k]
        names = [tr.name for tr in c.automaton.transitions]
        for i in sel:
            log = self.instant_log[int(i)]
            if len(log) > self.s.max_jumps_per_instant:
                cycle = repeating_cycle([names[j] for j in log])
                self._stop(i, Status.ZENO_INSTANT,
                           f"{len(log)} jumps at t={self.t[i]:.12g}; cycle: "
                           + " -> ".join(cycle))
            elif self.jumps[i] >= self.s.max_jumps:
                self._stop(i, Status.MAX_JUMPS,
                           f"{self.jumps[i]} jumps by t={self.t[i]:.12g}")
        bad = ~np.all(np.isfinite(Xn), axis=0) | ~np.all(np.isfinite(Rn), axis=0)
        for i in sel[bad]:
            self._stop(i, Status.NON_FINITE, f"reset {names[k]} gave a non-finite "
                                             f"value at t={self.t[i]:.12g}")

    def _settle(self, idx: np.ndarray, taken: np.ndarray, at_start: bool = False) -> None:
        """Event iteration at one instant: fire what already holds on entry."""
        c = self.c
        while idx.size:
            winner = np.full(idx.size, -1)
            for q in np.unique(self.mode[idx]):
                loc = np.nonzero(self.mode[idx] == q)[0]
                i = idx[loc]
                t, X, R, P = self.t[i], self.X[:, i], self.R[:, i], self.P[:, i]
                for k in c.transitions_from[q]:
                    free = winner[loc] < 0
                    if not free.any():
                        break
                    if c.either and c.either[k]:
                        continue   # a surface crossed either way never holds on entry
                    g = c.guards[k](t, X, R, P)
                    hold = events.fired(g, c.strict[k]) & free
                    again = taken[loc] == k
                    if again.any():
                        band = GUARD_BAND + 10 * self.s.event_tol * self.band_rate[i]
                        hold &= ~(again & (np.abs(g) <= band))
                    if hold.any() and c.provided[k] is not None:
                        hold &= c.provided[k](t, X, R, P)
                    winner[loc[hold]] = k
            if at_start:
                # After a jump the state lies just past the guard's surface, which
                # may be the invariant's boundary too (bounce at h <= 0, invariant
                # h >= 0): it is checked along the flow that follows instead.
                self._check_entry_invariant(idx[winner < 0])
            firing = winner >= 0
            if not firing.any():
                return
            idx, taken = idx[firing], winner[firing]
            for k in np.unique(taken):
                self._fire(idx[taken == k], k)
            alive = self.status[idx] == RUNNING
            idx, taken = idx[alive], taken[alive]

    def _check_entry_invariant(self, idx: np.ndarray) -> None:
        for q in np.unique(self.mode[idx]):
            inv = self.c.invariants[q]
            if inv is None:
                continue
            i = idx[self.mode[idx] == q]
            ok = inv(self.t[i], self.X[:, i], self.R[:, i], self.P[:, i])
            for j in i[~ok]:
                self._stop(j, Status.INVARIANT_VIOLATED,
                           f"entered mode {self._mode_name(j)} outside its invariant "
                           f"at t={self.t[j]:.12g}")

    # ------------------------------------------------------------ bookkeeping
    def _stop(self, i: int, status: Status, message: str) -> None:
        if self.status[i] == RUNNING:
            self.status[i] = _CODE[status]
            self.message[i] = message

    def _stop_budget(self, i: int) -> None:
        """End run ``i`` whose steps plus jumps exceed the work budget."""
        done = f"{int(self.work[i]) - 1} steps and {int(self.jumps[i])} jumps"
        why = ""
        if self.s.max_step * self.budget < self.horizon:
            why = (f"; simulation.max_step = {self.s.max_step:g} s cannot reach the "
                   f"horizon {self.horizon:g} s in {self.budget} steps (expected "
                   f"max_step >= horizon / {self.budget})")
        self._stop(i, Status.MAX_STEPS,
                   f"{done} by t={self.t[i]:.12g} in mode {self._mode_name(i)}: more "
                   f"than the {self.budget} steps plus jumps a run may take "
                   f"(hybrid.limits.MAX_RUN_STEPS){why}")

    def _mode_name(self, i: int) -> str:
        return self.c.automaton.modes[self.mode[i]].name

    def _record_steps(self, idx, t0, h, theta, y0, Q, y_end) -> None:
        if self.record == "jumps":
            return
        dense = Q.transpose(2, 1, 0).copy() if self.record == "dense" else None
        self.steps.append((idx.copy(), self.jumps[idx].copy(), t0.copy(), h.copy(),
                           theta.copy(), y0.T.copy(), dense, y_end.T.copy()))

    def result(self, seeds) -> BatchResult:
        a = self.c.automaton
        names = a.mode_names
        status = tuple(STATUS_CODES[k] if k >= 0 else Status.HORIZON for k in self.status)
        builder = _TraceBuilder(self, status, seeds)
        return BatchResult(status=status, t=self.t.copy(), x=self.X.T.copy(),
                           registers=self.R.T.copy(),
                           mode=tuple(names[q] for q in self.mode),
                           n_jumps=self.jumps.copy(), messages=tuple(self.message),
                           build=builder, seeds=None if seeds is None else tuple(seeds),
                           build_tables=builder.tables)


def _signed(fun, sign: np.ndarray):
    """``theta -> sign * fun(theta)`` (a guard crossed in either direction, oriented)."""
    return lambda theta: sign * fun(theta)


class _DenseContext:
    """Guards and invariants of some runs as functions of the step fraction theta."""

    def __init__(self, run: _Run, idx, t0, y0, Q, h):
        self.run, self.idx, self.t0, self.y0, self.Q, self.h = run, idx, t0, y0, Q, h

    def subset(self, sel: np.ndarray) -> "_DenseContext":
        return _DenseContext(self.run, self.idx[sel], self.t0[sel], self.y0[:, sel],
                             self.Q[:, :, sel], self.h[sel])

    def _args(self, theta):
        X = rk.dense_state(self.y0, self.Q, self.h, theta)
        return (self.t0 + theta * self.h, X, self.run.R[:, self.idx],
                self.run.P[:, self.idx])

    def guard(self, k: int):
        g = self.run.c.guards[k]
        return lambda theta: g(*self._args(theta))

    def invariant(self, q: int):
        inv = self.run.c.invariants[q]
        return lambda theta: inv(*self._args(theta))


class _TraceBuilder:
    """Builds :class:`Trace` objects from a finished run's records, lazily."""

    def __init__(self, run: _Run, status, seeds):
        a = run.c.automaton
        self.a = a
        self.status = status
        self.seeds = seeds
        self.messages = tuple(run.message)
        self.t, self.X, self.R, self.mode = run.t.copy(), run.X.copy(), run.R.copy(), \
            run.mode.copy()
        self.t0, self.X0, self.R0, self.mode0 = run.t_start, run.X_start, run.R_start, \
            run.mode_start
        self.P = run.P
        self.horizon = run.horizon
        self.steps = run.steps
        self.jump_rec = run.jump_rec
        self._index = None

    def _prepare(self):
        def cat(records, k, width=None):
            if not records:
                return np.zeros((0,) if width is None else (0, width))
            return np.concatenate([r[k] for r in records])
        d, m = len(self.a.state), len(self.a.registers)
        s = self.steps
        st = {"run": cat(s, 0).astype(int), "j": cat(s, 1).astype(int), "t0": cat(s, 2),
              "h": cat(s, 3), "theta": cat(s, 4), "y0": cat(s, 5, d),
              "y1": cat(s, 7, d)}
        st["Q"] = (np.concatenate([r[6] for r in s]) if s and s[0][6] is not None
                   else None)
        order = np.argsort(st["run"], kind="stable")
        # Small per-step arrays are sorted; the big ones (states, dense coefficients)
        # stay in record order and are read through ``rows``, gathered once by need.
        big = {k: st.pop(k) for k in ("y0", "y1", "Q")}
        st = {k: v[order] for k, v in st.items()}
        st.update(big)
        st["rows"] = order
        bounds = np.searchsorted(st["run"], np.arange(len(self.t) + 1))
        jr = self.jump_rec
        jp = {"run": cat(jr, 0).astype(int), "t": cat(jr, 1), "j": cat(jr, 2).astype(int),
              "k": cat(jr, 3).astype(int)}
        for key, pos, width in (("xb", 4, d), ("rb", 5, m), ("xa", 6, d), ("ra", 7, m)):
            jp[key] = (np.concatenate([r[pos].T for r in jr]) if jr
                       else np.zeros((0, width)))
        jorder = np.lexsort((jp["j"], jp["run"]))
        jp = {k: v[jorder] for k, v in jp.items()}
        jbounds = np.searchsorted(jp["run"], np.arange(len(self.t) + 1))
        self._index = (st, bounds, jp, jbounds)

    def tables(self) -> BatchTables:
        """The flat arrays of every run (:class:`hybrid.trace.BatchTables`)."""
        if self._index is None:
            self._prepare()
        st, bounds, jp, jbounds = self._index
        n_seg = np.diff(jbounds) + 1
        offset = np.concatenate([[0], np.cumsum(n_seg)])
        g = int(offset[-1])
        d, m = self.X0.shape[0], self.R0.shape[0]
        seg_mode = np.empty(g, dtype=int)
        seg_t, seg_x, seg_r = np.empty(g), np.empty((g, d)), np.empty((g, m))
        first = offset[:-1]
        seg_mode[first], seg_t[first] = self.mode0, self.t0
        seg_x[first], seg_r[first] = self.X0.T, self.R0.T
        rows = offset[jp["run"]] + jp["j"]
        targets = np.array([self.a.mode_index(tr.target) for tr in self.a.transitions],
                           dtype=int)
        seg_mode[rows] = targets[jp["k"]] if len(rows) else seg_mode[rows]
        seg_t[rows], seg_x[rows], seg_r[rows] = jp["t"], jp["xa"], jp["ra"]
        return BatchTables(step_run=st["run"], step_segment=offset[st["run"]] + st["j"],
                           t0=st["t0"], h=st["h"], theta=st["theta"], rows=st["rows"],
                           y0=st["y0"], y1=st["y1"], Q=st["Q"], segment_offset=offset,
                           segment_mode=seg_mode, segment_t=seg_t, segment_x=seg_x,
                           segment_registers=seg_r, parameters=self.P.T.copy())

    def __call__(self, i: int) -> Trace:
        if not 0 <= i < len(self.t):
            raise IndexError(f"run index i={i}: expected 0 <= i < {len(self.t)}")
        if self._index is None:
            self._prepare()
        st, bounds, jp, jbounds = self._index
        a = self.a
        names = [tr.name for tr in a.transitions]
        modes = a.mode_names
        jumps = []
        lo, hi = jbounds[i], jbounds[i + 1]
        for r in range(lo, hi):
            k = jp["k"][r]
            jumps.append(Jump(t=float(jp["t"][r]), j=int(jp["j"][r]), transition=names[k],
                              source=a.transitions[k].source, target=a.transitions[k].target,
                              before=jp["xb"][r], after=jp["xa"][r],
                              registers_before=jp["rb"][r], registers_after=jp["ra"][r]))
        s0, s1 = bounds[i], bounds[i + 1]
        seg_j = st["j"][s0:s1]
        segments = []
        start_t, start_x, start_r = float(self.t0[i]), self.X0[:, i], self.R0[:, i]
        start_mode = modes[self.mode0[i]]
        for j in range(len(jumps) + 1):
            sel = np.nonzero(seg_j == j)[0] + s0
            rows = st["rows"][sel]
            ts = np.concatenate([[start_t], st["t0"][sel] + st["theta"][sel] * st["h"][sel]])
            xs = np.concatenate([start_x[None, :], st["y1"][rows]])
            dense = None
            if st["Q"] is not None:
                dense = (st["t0"][sel], st["h"][sel], st["theta"][sel], st["y0"][rows],
                         st["Q"][rows])
            segments.append(Segment(mode=start_mode, j=j, t=ts, x=xs,
                                    registers=start_r.copy(), dense=dense))
            if j < len(jumps):
                jpj = jumps[j]
                start_t, start_x, start_r = jpj.t, jpj.after, jpj.registers_after
                start_mode = jpj.target
        seed = None if self.seeds is None else self.seeds[i]
        return Trace(state_names=a.state, register_names=a.registers,
                     segments=tuple(segments), jumps=tuple(jumps), status=self.status[i],
                     t_final=float(self.t[i]), mode_final=modes[self.mode[i]],
                     x_final=self.X[:, i].copy(), registers_final=self.R[:, i].copy(),
                     parameters=self.P[:, i].copy(), parameter_names=a.parameter_names,
                     message=self.messages[i], index=i, seed=seed, horizon=self.horizon)
