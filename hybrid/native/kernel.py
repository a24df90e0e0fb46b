"""The per-run loop of the numba backend: ``hybrid.simulate._Run`` for one run.

Plain Python written for numba's nopython mode, jitted once for all automata
together with :mod:`~hybrid.native.numerics` (:mod:`hybrid.native.cache`); the
automaton comes in as the addresses of its compiled functions
(:mod:`~hybrid.native.codegen`, called through :mod:`~hybrid.native.ffi`) and as
tables in the work arrays.  The numpy reference advances a batch of independent
runs; this kernel runs them one after the other, each to its end, with the same
decisions in the same order:

* :func:`run_batch` is ``_Run.execute`` for runs ``start, start + 1, ...``: event
  iteration at t = 0 with the entry invariant, the starting step, then steps until
  the run stops; it writes the final values, the stop messages as numbers
  (:mod:`hybrid.native.results` formats the text) and the records: jumps always,
  step ends at record level >= 1, dense coefficients at 2;
* :func:`advance`, :func:`accept`, :func:`finish_step`, :func:`fire`,
  :func:`settle`, :func:`start_flow` are the ``_Run`` methods of the same names
  (``_finish_steps`` for :func:`finish_step`, whose jump :func:`run_batch` makes),
  statuses and their first-wins rule included (:func:`stop`).  They are called from
  :func:`run_batch` rather than from each other: numba optimises every function
  again with all it calls, so a flat call tree compiles faster than a deep one.

State: the flat work arrays ``W`` and ``I`` (slots and regions in
:mod:`hybrid.native.constants`) and the record arrays ``steps_i``, ``steps_f``,
``jumps_i``, ``jumps_f``, all as raw pointers below :func:`run_batch`.  When a
record array is full the run is abandoned (status ``OVERFLOWED``), its partial
records dropped, and :func:`run_batch` returns its index: the caller grows the
arrays and calls again from there (runs are deterministic, so the repeated run is
the same run).
"""
from __future__ import annotations

__all__ = ["KERNEL_FUNCTIONS", "SIGNATURES", "INLINE", "run_batch"]

import math

from .constants import (I_BUDGET, F_BAND_RATE, F_EVENT_TOL, F_H, F_HORIZON, F_INSTANT_T,
                        F_MAX_STEP, F_MSG_H, F_MSG_T, F_T, GUARD_BAND, GUARD_STEP_FACTOR,
                        I_D, I_DENSE_ORDER, I_ERROR_ORDER, I_FN_FLOW, I_FN_GUARD,
                        I_FN_INVARIANT, I_FN_PROVIDED, I_FN_RATE, I_FN_RESET,
                        I_INSTANT, I_JUMP_CAP, I_JUMP_WIDTH, I_JUMPS, I_M,
                        I_STEP_CAP, I_STEP_WIDTH,
                        I_MAX_JUMPS, I_MODE, I_MSG_COUNT, I_MSG_COUNT2, I_MSG_K,
                        I_MSG_KIND, I_MSG_MODE, I_N_JUMPS, I_N_MAIN, I_N_STEPS, I_OCAND,
                        I_OEITHER, I_OF, I_OG, I_OHASINV, I_OIDX, I_OK, I_OP, I_OPROV,
                        I_OPTR, I_OQ, I_OR, I_ORATE, I_OSLOPE, I_OSTRICT, I_OTARGET,
                        I_OTP, I_OX, I_OXP, I_OY0, I_OYEND, I_OYNEW, I_OZ, I_PER_INSTANT,
                        I_RECORD, I_SMALL, I_STATUS, I_WORK, JF_T, JF_XB, JI_J, JI_K,
                        JI_RUN, JI_SIZE, MAX_SMALL_STEPS, MSG_BUDGET,
                        MSG_ENTRY_INVARIANT, MSG_FLOW, MSG_LEFT_INVARIANT, MSG_MAX_JUMPS,
                        MSG_NONE, MSG_RESET, MSG_SMALL_FLOW, MSG_SMALL_MAX_STEP, MSG_STEP,
                        MSG_ZENO, N_PROBES, N_SAMPLES, OF_MSG_H, OF_MSG_T, OF_T, OF_X,
                        OI_JUMPS, OI_MODE, OI_MSG_COUNT, OI_MSG_COUNT2, OI_MSG_K,
                        OI_MSG_KIND, OI_MSG_MODE, OI_STATUS, OVERFLOWED, PROBES,
                        RESOLUTION_FLOOR, RUNNING, SAMPLES, SF_H, SF_T0, SF_THETA, SF_Y0,
                        SI_RUN, SI_SEGMENT, SI_SIZE, SMALL_STEP, SMALL_STEP_OF_HORIZON,
                        STATUS_HORIZON, STATUS_INVARIANT_VIOLATED, STATUS_MAX_JUMPS,
                        STATUS_MAX_STEPS, STATUS_NON_FINITE, STATUS_STEP_UNDERFLOW,
                        STATUS_ZENO_INSTANT, STEP_FLOOR)
from .ffi import call_flag, call_rows, call_value, data_pointer
from .numerics import (dense_at, error_norm, first_crossing, holds, initial_step,
                       locate_change, rk_step, step_factor, under_resolved)
from .scalar import nan_max, nan_min


# ----------------------------------------------------------------- bookkeeping
def finite_at(W, o, count):
    """Whether ``W[o:o + count]`` is all finite."""
    for i in range(count):
        if not math.isfinite(W[o + i]):
            return False
    return True


def stop(W, I, status, kind, mode, k, count, count2, t, h):
    """``_Run._stop``: the first status of a run wins, its message fields with it."""
    if I[I_STATUS] != RUNNING:
        return
    I[I_STATUS] = status
    I[I_MSG_KIND] = kind
    I[I_MSG_MODE] = mode
    I[I_MSG_K] = k
    I[I_MSG_COUNT] = count
    I[I_MSG_COUNT2] = count2
    W[F_MSG_T] = t
    W[F_MSG_H] = h


# ----------------------------------------------------------------- jumps
def fire(W, I, i, k, jumps_i, jumps_f):
    """``_Run._fire``: reset, record, band rate, new mode, jump limits, finiteness."""
    d, m = I[I_D], I[I_M]
    o_x, o_r, o_p, o_z = I[I_OX], I[I_OR], I[I_OP], I[I_OZ]
    t = W[F_T]
    call_rows(I[I_FN_RESET], k, t, W, o_x, o_r, o_p, o_z)
    # The record: run, j, transition, t, state and registers before, then after.
    n = I[I_N_JUMPS]
    if n >= I[I_JUMP_CAP]:
        I[I_STATUS] = OVERFLOWED
        return
    row_i, row_f = n * JI_SIZE, n * I[I_JUMP_WIDTH]
    jumps_i[row_i + JI_RUN] = i
    jumps_i[row_i + JI_J] = I[I_JUMPS] + 1
    jumps_i[row_i + JI_K] = k
    jumps_f[row_f + JF_T] = t
    for a in range(d):
        jumps_f[row_f + JF_XB + a] = W[o_x + a]
        jumps_f[row_f + JF_XB + d + m + a] = W[o_z + a]
    for a in range(m):
        jumps_f[row_f + JF_XB + d + a] = W[o_r + a]
        jumps_f[row_f + JF_XB + 2 * d + m + a] = W[o_z + d + a]
    I[I_N_JUMPS] = n + 1
    # The band of the just-taken guard uses its rate before the jump.
    W[F_BAND_RATE] = abs(call_value(I[I_FN_RATE], k, t, W, o_x, o_r, o_p))
    for a in range(d):
        W[o_x + a] = W[o_z + a]
    for a in range(m):
        W[o_r + a] = W[o_z + d + a]
    I[I_MODE] = I[I[I_OTARGET] + k]
    I[I_JUMPS] += 1
    if W[F_INSTANT_T] == t:
        I[I_INSTANT] += 1
    else:
        W[F_INSTANT_T] = t
        I[I_INSTANT] = 1
    if I[I_INSTANT] > I[I_PER_INSTANT]:
        stop(W, I, STATUS_ZENO_INSTANT, MSG_ZENO, I[I_MODE], k, I[I_INSTANT], 0, t, 0.0)
    elif I[I_JUMPS] >= I[I_MAX_JUMPS]:
        stop(W, I, STATUS_MAX_JUMPS, MSG_MAX_JUMPS, I[I_MODE], k, I[I_JUMPS], 0, t, 0.0)
    if not finite_at(W, o_z, d + m):
        stop(W, I, STATUS_NON_FINITE, MSG_RESET, I[I_MODE], k, 0, 0, t, 0.0)


def settle(W, I, i, taken, at_start, jumps_i, jumps_f):
    """``_Run._settle``: event iteration at one instant, firing what holds on entry.

    ``taken`` is the transition just taken (-1 at the start), not re-fired within
    its band; ``at_start`` checks the entry invariant where nothing fires.
    """
    o_x, o_r, o_p = I[I_OX], I[I_OR], I[I_OP]
    while True:
        q = I[I_MODE]
        t = W[F_T]
        winner = -1
        for jj in range(I[I[I_OPTR] + q], I[I[I_OPTR] + q + 1]):
            k = I[I[I_OIDX] + jj]
            if I[I[I_OEITHER] + k]:
                continue   # a surface crossed either way never holds on entry
            g = call_value(I[I_FN_GUARD], k, t, W, o_x, o_r, o_p)
            hold = holds(g, I[I[I_OSTRICT] + k] != 0)
            if hold and taken == k:
                band = GUARD_BAND + 10 * W[F_EVENT_TOL] * W[F_BAND_RATE]
                if abs(g) <= band:
                    hold = False
            if hold and I[I[I_OPROV] + k]:
                hold = call_flag(I[I_FN_PROVIDED], k, t, W, o_x, o_r, o_p) != 0
            if hold:
                winner = k
                break
        if winner < 0:
            if at_start and I[I[I_OHASINV] + q] and call_flag(
                    I[I_FN_INVARIANT], q, t, W, o_x, o_r, o_p) == 0:
                stop(W, I, STATUS_INVARIANT_VIOLATED, MSG_ENTRY_INVARIANT, q, -1, 0, 0,
                     t, 0.0)
            return
        fire(W, I, i, winner, jumps_i, jumps_f)
        if I[I_STATUS] != RUNNING:
            return
        taken = winner


def start_flow(W, I, new_step):
    """``_Run._start_flow``: the derivative on entry, and a starting step."""
    q = I[I_MODE]
    t = W[F_T]
    horizon = W[F_HORIZON]
    call_rows(I[I_FN_FLOW], q, t, W, I[I_OX], I[I_OR], I[I_OP], I[I_OF])
    if not finite_at(W, I[I_OF], I[I_D]):
        stop(W, I, STATUS_NON_FINITE, MSG_FLOW, q, -1, 0, 0, t, 0.0)
    if new_step:
        limit = nan_max(nan_min(horizon - t, W[F_MAX_STEP]), 0.0)
        W[F_H] = initial_step(W, I, q, t, limit, I[I_ERROR_ORDER])
    if I[I_STATUS] == RUNNING and t >= horizon:
        stop(W, I, STATUS_HORIZON, MSG_NONE, q, -1, 0, 0, t, 0.0)


# ----------------------------------------------------------------- steps
def advance(W, I):
    """``_Run._advance``: one attempted step (budget, error control); returns
    (accepted, step size tried)."""
    q = I[I_MODE]
    t = W[F_T]
    h = nan_min(nan_min(W[F_H], W[F_HORIZON] - t), W[F_MAX_STEP])
    I[I_WORK] += 1
    if I[I_WORK] + I[I_JUMPS] > I[I_BUDGET]:
        stop(W, I, STATUS_MAX_STEPS, MSG_BUDGET, q, -1, I[I_WORK], I[I_JUMPS], t, 0.0)
        return False, h
    rk_step(W, I, q, t, h)
    norm = error_norm(W, I)
    factor = step_factor(norm, I[I_ERROR_ORDER])
    ok = norm <= 1.0
    W[F_H] = h * (factor if ok else nan_min(factor, 1.0))
    floor = STEP_FLOOR * nan_max(1.0, abs(t))
    if not ok and W[F_H] < floor:
        status = STATUS_STEP_UNDERFLOW if math.isfinite(norm) else STATUS_NON_FINITE
        stop(W, I, status, MSG_STEP, q, -1, 0, 0, t, h)
    return ok, h


def accept(W, I, t0, h):
    """``_Run._accept``: sample the guards and the invariant on an accepted step
    from ``t0`` of size ``h``, retry it at half the size when a guard is
    under-resolved, bound the next step.

    Returns (kept, theta_event, theta_inv, tol, n_tr): whether the step stands, the
    earliest crossing and the invariant's exit in step fractions (inf: none), the
    event tolerance in step fractions and the transitions of the mode; each
    transition's crossing is in W's candidate region (for :func:`finish_step`).
    """
    d, o_x, o_y0, o_r, o_p = I[I_D], I[I_OX], I[I_OY0], I[I_OR], I[I_OP]
    o_tp, o_xp, o_g, o_rate, o_cand = I[I_OTP], I[I_OXP], I[I_OG], I[I_ORATE], \
        I[I_OCAND]
    for a in range(d):
        W[o_y0 + a] = W[o_x + a]
    q = I[I_MODE]
    tol = W[F_EVENT_TOL] / h
    theta_event = math.inf
    theta_inv = math.inf
    reject = False
    may_reject = h > RESOLUTION_FLOOR * (1 + abs(t0))
    h_guard = math.inf
    first_t = I[I[I_OPTR] + q]
    n_tr = I[I[I_OPTR] + q + 1] - first_t
    has_inv = I[I[I_OHASINV] + q] != 0
    if n_tr > 0 or has_inv:
        n_probe = N_PROBES if n_tr > 0 else N_SAMPLES
        for s in range(n_probe):
            th = PROBES[s]
            W[o_tp + s] = t0 + th * h
            dense_at(W, I, o_y0, h, th, o_xp + s * d)
        o_slope = I[I_OSLOPE]
        for jj in range(n_tr):
            k = I[I[I_OIDX] + first_t + jj]
            # The guard at the probes, its rate and slope at the samples, oriented
            # when it is crossed in either direction (events.orientation).
            for s in range(N_PROBES):
                W[o_g + s] = call_value(I[I_FN_GUARD], k, W[o_tp + s], W, o_xp + s * d,
                                        o_r, o_p)
            for s in range(N_SAMPLES):
                W[o_rate + s] = call_value(I[I_FN_RATE], k, W[o_tp + s], W, o_xp + s * d,
                                           o_r, o_p)
            sign = 1.0
            if I[I[I_OEITHER] + k]:
                side = W[o_g] if W[o_g] != 0 else W[o_rate]
                sign = -1.0 if side < 0 else 1.0
                for s in range(N_PROBES):
                    W[o_g + s] = W[o_g + s] * sign
                for s in range(N_SAMPLES):
                    W[o_rate + s] = W[o_rate + s] * sign
            for s in range(N_SAMPLES):
                W[o_slope + s] = W[o_rate + s] * h
            if may_reject and under_resolved(W, I):
                reject = True
            g_end = W[o_g + N_SAMPLES - 1]
            scale = g_end / abs(W[o_rate + N_SAMPLES - 1]) if g_end > 0 else math.inf
            h_guard = nan_min(h_guard, GUARD_STEP_FACTOR * scale)
            theta = first_crossing(W, I, k, sign, I[I[I_OSTRICT] + k] != 0, tol, t0, h)
            W[o_cand + jj] = theta
            if math.isfinite(theta):
                theta_event = nan_min(theta_event, theta)
        if has_inv:
            first = -1
            for s in range(1, N_SAMPLES):
                if call_flag(I[I_FN_INVARIANT], q, W[o_tp + s], W, o_xp + s * d, o_r,
                             o_p) == 0:
                    first = s - 1
                    break
            if first >= 0:
                theta_inv = locate_change(W, I, q, SAMPLES[first], SAMPLES[first + 1],
                                          tol, t0, h)
    if reject:
        W[F_H] = 0.5 * h
        return False, theta_event, theta_inv, tol, n_tr
    # Floor the guard's bound so that a guard sitting at zero cannot stall a run.
    floor = RESOLUTION_FLOOR * (1 + abs(t0 + h))
    W[F_H] = nan_min(W[F_H], nan_max(h_guard, floor))
    return True, theta_event, theta_inv, tol, n_tr


def finish_step(W, I, i, t0, h, tol, theta_event, theta_inv, n_tr, steps_i, steps_f):
    """``_Run._finish_steps`` up to the jump: cut the step at the first event, record
    it, apply the small-step rule, pick the winner (priority, ``provided``) or stop
    at the invariant; returns the transition to fire (-1: none)."""
    d, o_x, o_r, o_p, o_f = I[I_D], I[I_OX], I[I_OR], I[I_OP], I[I_OF]
    o_y0, o_new, o_end, o_cand = I[I_OY0], I[I_OYNEW], I[I_OYEND], I[I_OCAND]
    o_kmain = I[I_OK] + I[I_N_MAIN] * d
    horizon = W[F_HORIZON]
    q = I[I_MODE]
    # The invariant left clearly before any guard stops the run; at the instant a
    # guard fires (a shared surface) the transition wins.
    leaves = math.isfinite(theta_inv)
    early = leaves and theta_inv < theta_event - tol
    tie = leaves and not early
    cut = nan_min(theta_inv if early else theta_event, 1.0)
    full = cut >= 1.0
    if full:
        for a in range(d):
            W[o_end + a] = W[o_new + a]
        t_end = t0 + h
    else:
        dense_at(W, I, o_y0, h, cut, o_end)
        t_end = t0 + cut * h
    # A step sized to end at the horizon ends exactly there (no sliver step left).
    if full and h >= (horizon - t0) * (1 - 1e-14):
        t_end = horizon
    if I[I_RECORD] >= 1:
        # The record (_Run._record_steps): run, segment, t0, h, theta, start and end
        # states, and at level 2 the dense coefficients in BatchTables' Q (d, p).
        n = I[I_N_STEPS]
        if n >= I[I_STEP_CAP]:
            I[I_STATUS] = OVERFLOWED
            return -1
        p, o_q = I[I_DENSE_ORDER], I[I_OQ]
        row_i, row_f = n * SI_SIZE, n * I[I_STEP_WIDTH]
        steps_i[row_i + SI_RUN] = i
        steps_i[row_i + SI_SEGMENT] = I[I_JUMPS]
        steps_f[row_f + SF_T0] = t0
        steps_f[row_f + SF_H] = h
        steps_f[row_f + SF_THETA] = cut
        for a in range(d):
            steps_f[row_f + SF_Y0 + a] = W[o_y0 + a]
            steps_f[row_f + SF_Y0 + d + a] = W[o_end + a]
        if I[I_RECORD] >= 2:
            base = row_f + SF_Y0 + 2 * d
            for a in range(d):
                for b in range(p):
                    steps_f[base + a * p + b] = W[o_q + b * d + a]
        I[I_N_STEPS] = n + 1
    small = full and h < nan_max(SMALL_STEP * (1 + abs(t0)),
                                 SMALL_STEP_OF_HORIZON * horizon)
    I[I_SMALL] = I[I_SMALL] + 1 if small else 0
    if I[I_SMALL] > MAX_SMALL_STEPS:
        kind = MSG_SMALL_MAX_STEP if h >= W[F_MAX_STEP] * (1 - 1e-9) else MSG_SMALL_FLOW
        stop(W, I, STATUS_STEP_UNDERFLOW, kind, q, -1, 0, 0, t_end, h)
    W[F_T] = t_end
    for a in range(d):
        W[o_x + a] = W[o_end + a]
        W[o_f + a] = W[o_kmain + a]
    # Winner: among transitions located within one event tolerance of the earliest,
    # the first listed whose `provided` holds at the event state.
    winner = -1
    if not early:
        for jj in range(n_tr):
            theta = W[o_cand + jj]
            if not (math.isfinite(theta) and theta <= theta_event + tol):
                continue
            k = I[I[I_OIDX] + I[I[I_OPTR] + q] + jj]
            if I[I[I_OPROV] + k] and call_flag(I[I_FN_PROVIDED], k, t_end, W, o_x, o_r,
                                               o_p) == 0:
                continue
            winner = k
            break
    violated = early or (tie and winner < 0)
    if violated:
        stop(W, I, STATUS_INVARIANT_VIOLATED, MSG_LEFT_INVARIANT, q, -1, 0, 0, t_end,
             0.0)
    # A cut step changes the derivative only where a jump happens; elsewhere the
    # flow continues and the FSAL derivative must be recomputed at the cut.
    if not full and not violated and winner < 0:
        call_rows(I[I_FN_FLOW], q, t_end, W, o_x, o_r, o_p, o_f)
    return winner


# ----------------------------------------------------------------- runs
def run_batch(inputs, modes, start, w_array, i_array, steps_i_array, steps_f_array,
              jumps_i_array, jumps_f_array, out_i, out_f):
    """Simulate runs ``start, start + 1, ..., n - 1``.

    Parameters
    ----------
    inputs : (n, d + m + k) float
        Initial state, registers and parameters of each run.
    modes : (n,) int
        Initial modes.
    start : int
        First run to simulate.
    w_array, i_array : the work arrays W and I, settings, tables and function
        addresses filled in (:mod:`hybrid.native.backend`).
    steps_i_array, steps_f_array, jumps_i_array, jumps_f_array : record arrays
        (rows of the widths and capacities in I, columns in constants).
    out_i (n, OI_SIZE), out_f (n, OF_X + d + m) : final values and messages.

    Returns
    -------
    int
        n when every run is done; else the run whose records did not fit (its
        records are not kept: grow the arrays and call again from it).
    """
    # Everything below works on raw pointers (hybrid.native.ffi): the arrays stay
    # alive and unmoved for the call.
    W, I = data_pointer(w_array), data_pointer(i_array)
    steps_i, steps_f = data_pointer(steps_i_array), data_pointer(steps_f_array)
    jumps_i, jumps_f = data_pointer(jumps_i_array), data_pointer(jumps_f_array)
    n = inputs.shape[0]
    d, m = I[I_D], I[I_M]
    o_x, o_r, o_p = I[I_OX], I[I_OR], I[I_OP]
    for i in range(start, n):
        for a in range(d):
            W[o_x + a] = inputs[i, a]
        for a in range(m):
            W[o_r + a] = inputs[i, d + a]
        for a in range(inputs.shape[1] - d - m):
            W[o_p + a] = inputs[i, d + m + a]
        W[F_T] = 0.0
        W[F_H] = 0.0
        W[F_INSTANT_T] = math.nan
        W[F_BAND_RATE] = 0.0
        W[F_MSG_T] = 0.0
        W[F_MSG_H] = 0.0
        I[I_MODE] = modes[i]
        I[I_STATUS] = RUNNING
        for slot in (I_JUMPS, I_WORK, I_SMALL, I_INSTANT, I_MSG_KIND, I_MSG_MODE,
                     I_MSG_K, I_MSG_COUNT, I_MSG_COUNT2):
            I[slot] = 0
        saved_steps, saved_jumps = I[I_N_STEPS], I[I_N_JUMPS]
        # _Run.execute for run i: settle at t = 0, start, then steps until stopped.
        # The phases of a step are called from here, not from each other: numba
        # optimises a function again with everything it calls, so a flat call tree
        # compiles faster than a deep one.
        settle(W, I, i, -1, True, jumps_i, jumps_f)
        if I[I_STATUS] == RUNNING:
            start_flow(W, I, True)
        while I[I_STATUS] == RUNNING:
            t0 = W[F_T]
            ok, h = advance(W, I)
            if not ok:
                continue
            kept, theta_event, theta_inv, tol, n_tr = accept(W, I, t0, h)
            if not kept:
                continue
            winner = finish_step(W, I, i, t0, h, tol, theta_event, theta_inv, n_tr,
                                 steps_i, steps_f)
            if I[I_STATUS] == OVERFLOWED:
                break
            if winner >= 0:
                # _Run._jump: fire (also in a run the small-step rule just stopped,
                # as the reference), iterate at the instant, start the new flow.
                fire(W, I, i, winner, jumps_i, jumps_f)
                if I[I_STATUS] == RUNNING:
                    settle(W, I, i, winner, False, jumps_i, jumps_f)
                    if I[I_STATUS] == RUNNING:
                        start_flow(W, I, False)
            if I[I_STATUS] == RUNNING and W[F_T] >= W[F_HORIZON]:
                stop(W, I, STATUS_HORIZON, MSG_NONE, I[I_MODE], -1, 0, 0, W[F_T], 0.0)
        if I[I_STATUS] == OVERFLOWED:
            I[I_N_STEPS] = saved_steps
            I[I_N_JUMPS] = saved_jumps
            return i
        out_i[i, OI_STATUS] = I[I_STATUS]
        out_i[i, OI_MODE] = I[I_MODE]
        out_i[i, OI_JUMPS] = I[I_JUMPS]
        out_i[i, OI_MSG_KIND] = I[I_MSG_KIND]
        out_i[i, OI_MSG_MODE] = I[I_MSG_MODE]
        out_i[i, OI_MSG_K] = I[I_MSG_K]
        out_i[i, OI_MSG_COUNT] = I[I_MSG_COUNT]
        out_i[i, OI_MSG_COUNT2] = I[I_MSG_COUNT2]
        out_f[i, OF_T] = W[F_T]
        out_f[i, OF_MSG_T] = W[F_MSG_T]
        out_f[i, OF_MSG_H] = W[F_MSG_H]
        for a in range(d):
            out_f[i, OF_X + a] = W[o_x + a]
        for a in range(m):
            out_f[i, OF_X + d + a] = W[o_r + a]
    return n


#: Argument kinds of the functions that callers pass constants to: numba would
#: compile one version per combination of literal constants, so these get one
#: explicit signature each (hybrid.native.cache turns the kinds into numba types).
SIGNATURES = {
    "stop": ("W", "I", "int", "int", "int", "int", "int", "int", "float", "float"),
    "settle": ("W", "I", "int", "int", "bool", "Ip", "W"),
    "start_flow": ("W", "I", "bool"),
}

#: Functions numba inlines into their callers at its level (none: numba's inlining
#: deep-copies IR, which costs more compile time than the calls it saves).
INLINE = ()

#: The functions, callees first, as the generated module includes them.
KERNEL_FUNCTIONS = (finite_at, stop, fire, settle, start_flow, advance, accept,
                    finish_step, run_batch)
