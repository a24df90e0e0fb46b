"""Interval arithmetic on pairs of arrays ``(lo, hi)``: sums, products, reciprocals and
powers, each bound rounded outward.
"""
from __future__ import annotations

__all__ = ["add_intervals", "mul_intervals"]

import numpy as np
import sympy

from .rounding import _INF, LIBRARY_ULPS, _clean, _down, _up


def _add(a, b):
    (alo, ahi), (blo, bhi) = a, b
    with np.errstate(invalid="ignore", over="ignore"):
        s = alo + blo
        lo = np.where((alo == 0) | (blo == 0), s, _down(s))
        s = ahi + bhi
        hi = np.where((ahi == 0) | (bhi == 0), s, _up(s))
    return _clean(lo, hi)


def _prod(x, y, up: bool):
    with np.errstate(invalid="ignore", over="ignore"):
        p = x * y
        zero = (x == 0) | (y == 0)
        p = np.where(zero, 0.0, p)
        return np.where(zero, p, _up(p) if up else _down(p))


def _mul(a, b):
    (alo, ahi), (blo, bhi) = a, b
    los = [_prod(alo, blo, False), _prod(alo, bhi, False),
           _prod(ahi, blo, False), _prod(ahi, bhi, False)]
    his = [_prod(alo, blo, True), _prod(alo, bhi, True),
           _prod(ahi, blo, True), _prod(ahi, bhi, True)]
    lo = np.minimum(np.minimum(los[0], los[1]), np.minimum(los[2], los[3]))
    hi = np.maximum(np.maximum(his[0], his[1]), np.maximum(his[2], his[3]))
    return _clean(lo, hi)


def _recip(a):
    lo, hi = a
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        rlo = _down(1.0 / hi)
        rhi = _up(1.0 / lo)
    pos = lo > 0
    neg = hi < 0
    # An interval that contains 0, also as an endpoint, contains a pole: the
    # quotient is undefined there, and undefined encloses as [-inf, inf] (a proof
    # then fails).  [0, h] -> [1/h, inf] would call 1/x positive on a box with x = 0.
    out_lo = np.where(pos | neg, rlo, -_INF)
    out_hi = np.where(pos | neg, rhi, _INF)
    return _clean(out_lo, out_hi)


def _pow_bounds(x: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of x**n for x >= 0 by repeated correctly rounded
    multiplication (numpy's vectorised ``power`` may be off by a few ulp)."""
    lo_acc = np.ones_like(x)
    hi_acc = np.ones_like(x)
    base_lo, base_hi = x.copy(), x.copy()
    first = True
    while n:
        if n & 1:
            if first:
                lo_acc, hi_acc = base_lo.copy(), base_hi.copy()
                first = False
            else:
                lo_acc = _prod(lo_acc, base_lo, False)
                hi_acc = _prod(hi_acc, base_hi, True)
        n >>= 1
        if n:
            base_lo = _prod(base_lo, base_lo, False)
            base_hi = _prod(base_hi, base_hi, True)
    return np.maximum(lo_acc, 0.0), hi_acc


def _powi(a, n: int):
    lo, hi = a
    if n == 0:
        return np.ones_like(lo), np.ones_like(hi)
    if n < 0:
        return _recip(_powi(a, -n))
    if n == 1:
        return lo, hi
    with np.errstate(over="ignore", invalid="ignore"):
        alo, ahi = np.abs(lo), np.abs(hi)
        plo_d, plo_u = _pow_bounds(alo, n)      # |lo|**n
        phi_d, phi_u = _pow_bounds(ahi, n)      # |hi|**n
    if n % 2:
        # odd: monotone; x**n = sign(x) |x|**n
        out_lo = np.where(lo >= 0, plo_d, -plo_u)
        out_hi = np.where(hi >= 0, phi_u, -phi_d)
        return _clean(out_lo, out_hi)
    out_lo = np.where(lo >= 0, plo_d, np.where(hi <= 0, phi_d, 0.0))
    out_hi = np.where(lo >= 0, phi_u, np.where(hi <= 0, plo_u, np.maximum(plo_u, phi_u)))
    return _clean(np.maximum(out_lo, 0.0), out_hi)


def _powr(a, p: float, exact_p: sympy.Rational):
    """a**p for a non-integer rational p: defined for a >= 0 (a > 0 if p < 0)."""
    lo, hi = a
    inc = p > 0
    with np.errstate(all="ignore"):
        if exact_p == sympy.Rational(1, 2):
            flo, fhi = np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0))
            ulps = 1
        else:
            flo, fhi = np.power(np.maximum(lo, 0.0), p), np.power(np.maximum(hi, 0.0), p)
            ulps = LIBRARY_ULPS
    if inc:
        out_lo = np.where(lo <= 0, 0.0, np.maximum(_down(flo, ulps), 0.0))
        out_hi = np.where(hi == 0, 0.0, _up(fhi, ulps))
        bad = lo < 0
    else:
        out_lo = np.maximum(_down(fhi, ulps), 0.0)
        out_hi = _up(flo, ulps)
        bad = lo <= 0
    out_lo = np.where(bad, -_INF, out_lo)
    out_hi = np.where(bad, _INF, out_hi)
    return _clean(out_lo, out_hi)


def add_intervals(a, b):
    """[a] + [b] with outward rounding (pairs of arrays)."""
    return _add(a, b)


def mul_intervals(a, b):
    """[a] * [b] with outward rounding (pairs of arrays)."""
    return _mul(a, b)
