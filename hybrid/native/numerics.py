"""Numerics of one run for the numba backend: the Runge-Kutta step and event location.

Plain Python written for numba's nopython mode, jitted once for all automata
(:mod:`hybrid.native.cache`).  Each function is its numpy counterpart on one run,
with the same operations in the same order:

* :func:`rk_step`, :func:`error_norm`, :func:`step_factor`, :func:`initial_step`,
  :func:`dense_at` are :mod:`hybrid.rk`;
* :func:`under_resolved`, :func:`first_crossing`, :func:`minimize_on`,
  :func:`locate_crossing`, :func:`locate_change` are :mod:`hybrid.events`.

Arrays live in the two flat work arrays ``W`` (floats) and ``I`` (integers) at the
offsets of :mod:`hybrid.native.constants` (``I[I_OX]`` is where the state starts,
...), so that every function takes few arguments (numba's compile time grows with
them).  ``W`` and ``I`` are raw pointers (:mod:`hybrid.native.ffi`); the automaton's
compiled functions (:mod:`hybrid.native.codegen`) are called at the addresses in
``I[I_FN_*]`` with the index of their mode or transition, the time, ``W`` and the
offsets of the state, registers and parameters (and of the output for ``flow`` and
``reset``).

Powers go through ``f_pow``, numpy's own ``power`` as calibrated
(:mod:`hybrid.native.parity`): the step-size factor must round as the reference's.
numpy's ``minimum``/``maximum`` propagate NaN, so every min and max here is
:func:`~hybrid.native.scalar.nan_min` / :func:`~hybrid.native.scalar.nan_max`.  A
guard crossed in either direction is located as the downward crossing of
``sign * g`` (``sign`` = +1 for every other guard), as the reference does.
"""
from __future__ import annotations

__all__ = ["NUMERIC_FUNCTIONS", "dense_at", "rk_step", "error_norm", "step_factor",
           "initial_step", "holds", "guard_on_step", "under_resolved", "minimize_on",
           "locate_crossing", "first_crossing", "locate_change"]

import math

from .constants import (DIP_ITERATIONS, DOP853_LOW_WEIGHT, F_ATOL, F_RTOL, GOLDEN,
                        GUARD_RESOLUTION, I_D, I_DENSE_ORDER, I_N_ERR, I_N_MAIN, I_NB,
                        I_FN_FLOW, I_FN_GUARD, I_FN_INVARIANT, I_NDENSEIDX,
                        I_NERRIDX, I_OAIDX, I_OALEN, I_OAVAL, I_OBIDX,
                        I_OBVAL, I_OC, I_ODENSEIDX, I_ODENSEW, I_OERR, I_OERRIDX,
                        I_OERRW, I_OF, I_OG, I_OK, I_OP, I_OQ, I_OR, I_ORATE, I_OSLOPE,
                        I_OX, I_OXS, I_OY0, I_OYNEW, I_OYSTAGE, I_STAGES, MAX_FACTOR,
                        MAX_ROOT_ITERATIONS, MIN_FACTOR, N_SAMPLES, SAFETY, SAMPLES)
from .ffi import call_flag, call_rows, call_value
from .scalar import nan_max, nan_min

#: numpy's ``power`` (numpy evaluates the reference's step-size formulas with it);
#: the generated kernel module binds the calibrated one (hybrid.native.parity).
f_pow = math.pow


# ----------------------------------------------------------------- Runge-Kutta
def dense_at(W, I, o_y, h, th, o_out):
    """``rk.dense_state`` at one fraction: from the step start ``W[o_y:]`` and Q,
    the state at fraction ``th`` into ``W[o_out:]`` (d values)."""
    d, p, o_q = I[I_D], I[I_DENSE_ORDER], I[I_OQ]
    for i in range(d):
        poly = W[o_q + (p - 1) * d + i]
        for j in range(p - 2, -1, -1):
            poly = poly * th + W[o_q + j * d + i]
        W[o_out + i] = W[o_y + i] + h * th * poly


def rk_step(W, I, q, t, h):
    """``rk.rk_step`` of the run's state and derivative with step ``h``: the stages
    K, y_new, the error estimates (e, d) times h and the dense coefficients Q."""
    d, stages, n_main = I[I_D], I[I_STAGES], I[I_N_MAIN]
    o_x, o_f, o_r, o_p, o_k = I[I_OX], I[I_OF], I[I_OR], I[I_OP], I[I_OK]
    o_new, o_stage, o_c = I[I_OYNEW], I[I_OYSTAGE], I[I_OC]
    o_aval, o_aidx, o_alen = I[I_OAVAL], I[I_OAIDX], I[I_OALEN]
    for i in range(d):
        W[o_k + i] = W[o_f + i]
    for s in range(1, stages):
        if s == n_main:
            o_bidx, o_bval, nb = I[I_OBIDX], I[I_OBVAL], I[I_NB]
            for i in range(d):
                acc = W[o_bval] * W[o_k + I[o_bidx] * d + i]
                for j in range(1, nb):
                    acc = acc + W[o_bval + j] * W[o_k + I[o_bidx + j] * d + i]
                W[o_new + i] = W[o_x + i] + h * acc
            call_rows(I[I_FN_FLOW], q, t + h, W, o_new, o_r, o_p, o_k + s * d)
        else:
            row_v, row_i, count = o_aval + s * stages, o_aidx + s * stages, I[o_alen + s]
            for i in range(d):
                acc = W[row_v] * W[o_k + I[row_i] * d + i]
                for j in range(1, count):
                    acc = acc + W[row_v + j] * W[o_k + I[row_i + j] * d + i]
                W[o_stage + i] = W[o_x + i] + h * acc
            call_rows(I[I_FN_FLOW], q, t + W[o_c + s] * h, W, o_stage, o_r, o_p,
                      o_k + s * d)
    # Error estimates: sum over the stages with a nonzero weight in any estimate.
    o_err, o_ew, o_eidx, ne = I[I_OERR], I[I_OERRW], I[I_OERRIDX], I[I_NERRIDX]
    width = n_main + 1
    for e in range(I[I_N_ERR]):
        for i in range(d):
            s = I[o_eidx]
            acc = W[o_ew + e * width + s] * W[o_k + s * d + i]
            for j in range(1, ne):
                s = I[o_eidx + j]
                acc = acc + W[o_ew + e * width + s] * W[o_k + s * d + i]
            W[o_err + e * d + i] = h * acc
    # Dense coefficients Q (p, d): sum over the stages with a nonzero dense weight.
    o_q, o_dw, o_didx, nd, p = I[I_OQ], I[I_ODENSEW], I[I_ODENSEIDX], I[I_NDENSEIDX], \
        I[I_DENSE_ORDER]
    for m in range(p):
        for i in range(d):
            s = I[o_didx]
            acc = W[o_dw + s * p + m] * W[o_k + s * d + i]
            for j in range(1, nd):
                s = I[o_didx + j]
                acc = acc + W[o_dw + s * p + m] * W[o_k + s * d + i]
            W[o_q + m * d + i] = acc


def error_norm(W, I):
    """``rk.error_norm`` of the step just taken (inf where not finite)."""
    d, o_err, o_y, o_new = I[I_D], I[I_OERR], I[I_OX], I[I_OYNEW]
    rtol, atol = W[F_RTOL], W[F_ATOL]
    two = I[I_N_ERR] > 1
    sq0 = 0.0
    sq1 = 0.0
    finite = True
    for i in range(d):
        scale = atol + nan_max(abs(W[o_y + i]), abs(W[o_new + i])) * rtol
        v = (W[o_err + i] / scale) ** 2
        sq0 = v if i == 0 else sq0 + v
        if two:
            w = (W[o_err + d + i] / scale) ** 2
            sq1 = w if i == 0 else sq1 + w
        if not math.isfinite(W[o_new + i]):
            finite = False
    if not two:
        norm = math.sqrt(sq0 / d)
    elif sq0 == 0 and sq1 == 0:
        norm = 0.0
    else:
        norm = sq0 / math.sqrt((sq0 + DOP853_LOW_WEIGHT * sq1) * d)
    if not math.isfinite(norm) or not finite:
        return math.inf
    return norm


def step_factor(norm, error_order):
    """``rk.step_factor``: the step multiplier from the error norm."""
    if norm == 0:
        factor = MAX_FACTOR
    elif not math.isfinite(norm):
        factor = MIN_FACTOR
    else:
        factor = SAFETY * f_pow(norm, -1 / (error_order + 1))
    return nan_min(nan_max(factor, MIN_FACTOR), MAX_FACTOR)


def initial_step(W, I, q, t, limit, error_order):
    """``rk.initial_step`` (Hairer's starting step) of the run, at most ``limit``."""
    d, o_y, o_f = I[I_D], I[I_OX], I[I_OF]
    o_tmp, o_f1 = I[I_OYNEW], I[I_OYSTAGE]
    rtol, atol = W[F_RTOL], W[F_ATOL]
    s0 = 0.0
    s1 = 0.0
    for i in range(d):
        scale = atol + abs(W[o_y + i]) * rtol
        a = (W[o_y + i] / scale) ** 2
        b = (W[o_f + i] / scale) ** 2
        s0 = a if i == 0 else s0 + a
        s1 = b if i == 0 else s1 + b
    d0 = math.sqrt(s0 / d)
    d1 = math.sqrt(s1 / d)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = nan_min(h0, limit)
    for i in range(d):
        W[o_tmp + i] = W[o_y + i] + h0 * W[o_f + i]
    call_rows(I[I_FN_FLOW], q, t + h0, W, o_tmp, I[I_OR], I[I_OP], o_f1)
    s2 = 0.0
    for i in range(d):
        scale = atol + abs(W[o_y + i]) * rtol
        c = ((W[o_f1 + i] - W[o_f + i]) / scale) ** 2
        s2 = c if i == 0 else s2 + c
    d2 = math.sqrt(s2 / d) / h0
    dmax = nan_max(d1, d2)
    if dmax <= 1e-15:
        h1 = nan_max(1e-6, h0 * 1e-3)
    else:
        h1 = f_pow(0.01 / dmax, 1 / (error_order + 1))
    h = nan_min(nan_min(100 * h0, h1), limit)
    if math.isfinite(h) and h > 0:
        return h
    return nan_min(limit, 1e-6)


# ----------------------------------------------------------------- events
def holds(g, strict):
    """``events.fired``: the guard's condition holds (g <= 0, g < 0 when strict)."""
    return g < 0 if strict else g <= 0


def guard_on_step(W, I, k, sign, th, t0, h):
    """sign * g_k on the dense output of the step at fraction ``th``."""
    o_xs = I[I_OXS]
    dense_at(W, I, I[I_OY0], h, th, o_xs)
    return sign * call_value(I[I_FN_GUARD], k, t0 + th * h, W, o_xs, I[I_OR], I[I_OP])


def under_resolved(W, I):
    """``events.under_resolved`` of the guard at the probes (``W[I[I_OG]:]``) with
    its slopes at the samples (``W[I[I_OSLOPE]:]``)."""
    o_g, o_s = I[I_OG], I[I_OSLOPE]
    for k in range(N_SAMPLES - 1):
        width = SAMPLES[k + 1] - SAMPLES[k]
        ga = W[o_g + k]
        gb = W[o_g + k + 1]
        gm = W[o_g + N_SAMPLES + k]
        hermite = 0.5 * (ga + gb) + width * (W[o_s + k] - W[o_s + k + 1]) / 8.0
        miss = abs(gm - hermite)
        same_side = (ga > 0) == (gb > 0)
        near = nan_min(nan_min(abs(ga), abs(gb)), abs(gm))
        if same_side and not (miss <= GUARD_RESOLUTION * near):
            return True
    return False


def minimize_on(W, I, k, sign, lo, hi, t0, h):
    """``events.minimize_on`` of sign * g_k on [lo, hi]: (theta, value) of the best
    point seen (golden section)."""
    a = lo
    b = hi
    c = b - GOLDEN * (b - a)
    d = a + GOLDEN * (b - a)
    fc = guard_on_step(W, I, k, sign, c, t0, h)
    fd = guard_on_step(W, I, k, sign, d, t0, h)
    best_t = c if fc < fd else d
    best_f = nan_min(fc, fd)
    for _ in range(DIP_ITERATIONS):
        left = fc < fd
        a_new = a if left else c
        b_new = d if left else b
        keep_t = c if left else d
        keep_f = fc if left else fd
        if left:
            probe = b_new - GOLDEN * (b_new - a_new)
        else:
            probe = a_new + GOLDEN * (b_new - a_new)
        fp = guard_on_step(W, I, k, sign, probe, t0, h)
        if left:
            c, fc, d, fd = probe, fp, keep_t, keep_f
        else:
            c, fc, d, fd = keep_t, keep_f, probe, fp
        a = a_new
        b = b_new
        if fp < best_f:
            best_t = probe
            best_f = fp
    return best_t, best_f


def locate_crossing(W, I, k, sign, lo, hi, g_lo, g_hi, tol, t0, h):
    """``events.locate_crossing`` (Illinois with bisection safeguard, strict): the
    right end of the final bracket, where sign * g_k < 0."""
    side = 0
    width0 = hi - lo
    for it in range(MAX_ROOT_ITERATIONS):
        if not (hi - lo) > tol:
            break
        x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        slow = (hi - lo) > width0 * 0.5 ** (it // 3 + 1) * 4
        if not math.isfinite(x) or slow:
            x = 0.5 * (lo + hi)
        x = nan_min(nan_max(x, lo + 0.5 * tol), hi - 0.5 * tol)
        gx = guard_on_step(W, I, k, sign, x, t0, h)
        if gx < 0:
            if side == 1:
                g_lo = 0.5 * g_lo
            hi = x
            g_hi = gx
            side = 1
        else:
            if side == -1:
                g_hi = 0.5 * g_hi
            lo = x
            g_lo = gx
            side = -1
    return hi


def first_crossing(W, I, k, sign, strict, tol, t0, h):
    """``events.first_crossing`` of one guard (its values at the probes and rates at
    the samples in W, already signed): the step fraction just after its first
    crossing, inf where none."""
    o_g, o_r = I[I_OG], I[I_ORATE]
    for s in range(N_SAMPLES - 1):
        pos_a = W[o_g + s] > 0
        pos_b = W[o_g + s + 1] > 0
        hold_b = holds(W[o_g + s + 1], strict)
        ra, rb = W[o_r + s], W[o_r + s + 1]
        cross = pos_a and hold_b
        dip = pos_a and pos_b and ra < 0 and rb > 0
        peak = (not pos_a) and hold_b and ra > 0 and rb < 0
        if not (cross or dip or peak):
            continue
        lo = SAMPLES[s]
        hi = SAMPLES[s + 1]
        g_lo = W[o_g + s]
        g_hi = W[o_g + s + 1]
        found = cross
        if dip:
            t_min, g_min = minimize_on(W, I, k, sign, lo, hi, t0, h)
            if holds(g_min, strict):
                hi = t_min
                g_hi = g_min
                found = True
        if peak:
            t_max, neg = minimize_on(W, I, k, -sign, lo, hi, t0, h)
            if -neg > 0:
                lo = t_max
                g_lo = -neg
                found = True
        if found:
            return locate_crossing(W, I, k, sign, lo, hi, g_lo, g_hi, tol, t0, h)
    return math.inf


def locate_change(W, I, q, lo, hi, tol, t0, h):
    """``events.locate_change`` of mode q's invariant: bisection for where it goes
    from holding (lo) to failing (hi); the right end of the final bracket."""
    o_xs = I[I_OXS]
    for _ in range(MAX_ROOT_ITERATIONS):
        if not (hi - lo) > tol:
            break
        mid = 0.5 * (lo + hi)
        dense_at(W, I, I[I_OY0], h, mid, o_xs)
        if call_flag(I[I_FN_INVARIANT], q, t0 + mid * h, W, o_xs, I[I_OR], I[I_OP]) != 0:
            lo = mid
        else:
            hi = mid
    return hi


#: The functions, callees first, as the generated module includes them.
NUMERIC_FUNCTIONS = (dense_at, rk_step, error_norm, step_factor, initial_step, holds,
                     guard_on_step, under_resolved, minimize_on, locate_crossing,
                     first_crossing, locate_change)
