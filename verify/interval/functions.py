"""Enclosures of the library functions: monotone ones (``exp``, ``log``, ``tanh``, ...)
by their end points, ``sin``/``cos``/``tan``/``cosh`` with their extrema and poles,
and ``atan2``.
"""
from __future__ import annotations

__all__ = []

import math

import mpmath
import numpy as np
import sympy

from .arithmetic import _mul, _recip
from .rounding import _INF, LIBRARY_ULPS, PI_HI, PI_LO, _clean, _down, _up


def _monotone(fn, a, exact_at=None, increasing=True, domain=None, rng=None, ulps=None):
    """Enclosure of a monotone library function.

    ``exact_at``: (x0, y0) where the function is exactly representable; ``domain``:
    (low, high) of valid arguments (inclusive); ``rng``: (low, high) of values.
    """
    ulps = LIBRARY_ULPS if ulps is None else ulps
    lo, hi = a
    with np.errstate(all="ignore"):
        flo = fn(lo)
        fhi = fn(hi)
    if not increasing:
        flo, fhi = fhi, flo
        lo, hi = hi, lo
    out_lo = _down(flo, ulps)
    out_hi = _up(fhi, ulps)
    if exact_at is not None:
        x0, y0 = exact_at
        out_lo = np.where(lo == x0, y0, out_lo)
        out_hi = np.where(hi == x0, y0, out_hi)
    if rng is not None:
        out_lo = np.maximum(out_lo, rng[0])
        out_hi = np.minimum(out_hi, rng[1])
    if domain is not None:
        alo, ahi = (hi, lo) if not increasing else (lo, hi)
        bad = (alo < domain[0]) | (ahi > domain[1])
        out_lo = np.where(bad, -_INF, out_lo)
        out_hi = np.where(bad, _INF, out_hi)
    return _clean(out_lo, out_hi)


def _contains_point(lo, hi, period: float, phase: float):
    """Whether [lo, hi] may contain phase + k*period for an integer k (conservative)."""
    tol = 1e-9 * (1.0 + np.abs(lo) + np.abs(hi))
    with np.errstate(invalid="ignore", over="ignore"):
        k = np.ceil((lo - tol - phase) / period)
        return (phase + k * period <= hi + tol) | ~np.isfinite(k)


def _sin_cos(a, which: str):
    lo, hi = a
    fn = np.sin if which == "sin" else np.cos
    with np.errstate(invalid="ignore"):
        flo, fhi = fn(lo), fn(hi)
    out_lo = _down(np.minimum(flo, fhi), LIBRARY_ULPS)
    out_hi = _up(np.maximum(flo, fhi), LIBRARY_ULPS)
    if which == "sin":
        exact0 = 0.0
        at_max, at_min = math.pi / 2, -math.pi / 2
    else:
        exact0 = 1.0
        at_max, at_min = 0.0, math.pi
    point = (lo == 0) & (hi == 0)
    out_lo = np.where(point, exact0, out_lo)
    out_hi = np.where(point, exact0, out_hi)
    wide = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo >= 2 * math.pi)
    has_max = wide | _contains_point(lo, hi, 2 * math.pi, at_max)
    has_min = wide | _contains_point(lo, hi, 2 * math.pi, at_min)
    out_hi = np.where(has_max & ~point, 1.0, out_hi)
    out_lo = np.where(has_min & ~point, -1.0, out_lo)
    return _clean(np.maximum(out_lo, -1.0), np.minimum(out_hi, 1.0))


def _tan(a):
    lo, hi = a
    pole = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo >= math.pi) | \
        _contains_point(lo, hi, math.pi, math.pi / 2)
    out_lo, out_hi = _monotone(np.tan, a, exact_at=(0.0, 0.0))
    return np.where(pole, -_INF, out_lo), np.where(pole, _INF, out_hi)


def _cosh(a):
    lo, hi = a
    with np.errstate(over="ignore"):
        clo, chi = np.cosh(lo), np.cosh(hi)
    top = _up(np.maximum(clo, chi), LIBRARY_ULPS)
    bottom = _down(np.minimum(clo, chi), LIBRARY_ULPS)
    straddle = (lo <= 0) & (hi >= 0)
    out_lo = np.where(straddle, 1.0, np.maximum(bottom, 1.0))
    out_hi = np.where((lo == 0) & (hi == 0), 1.0, top)
    return _clean(out_lo, out_hi)


# --------------------------------------------------------------------------- atan2

def _atan2_interval(y, x):
    ylo, yhi = y
    xlo, xhi = x
    n = np.broadcast(ylo, xlo).shape
    out_lo = np.full(n, -PI_HI)
    out_hi = np.full(n, PI_HI)
    # x > 0: atan(y / x)
    q = _mul(y, _recip(x))
    alo, ahi = _monotone(np.arctan, q, exact_at=(0.0, 0.0), rng=(-PI_HI / 2, PI_HI / 2))
    m = xlo > 0
    out_lo = np.where(m, alo, out_lo)
    out_hi = np.where(m, ahi, out_hi)
    # y > 0: pi/2 - atan(x / y); y < 0: -pi/2 - atan(x / y)
    r = _mul(x, _recip(y))
    blo, bhi = _monotone(np.arctan, r, exact_at=(0.0, 0.0), rng=(-PI_HI / 2, PI_HI / 2))
    half_lo, half_hi = PI_LO / 2, PI_HI / 2
    m = (ylo > 0) & ~(xlo > 0)
    out_lo = np.where(m, _down(half_lo - bhi), out_lo)
    out_hi = np.where(m, _up(half_hi - blo), out_hi)
    m = (yhi < 0) & ~(xlo > 0)
    out_lo = np.where(m, _down(-half_hi - bhi), out_lo)
    out_hi = np.where(m, _up(-half_lo - blo), out_hi)
    # x < 0, y >= 0: pi + atan(y / x) in [pi/2, pi]
    m = (xhi < 0) & (ylo >= 0) & ~(ylo > 0)
    out_lo = np.where(m, _down(PI_LO + alo), out_lo)
    out_hi = np.where(m, PI_HI, out_hi)
    return _clean(np.maximum(out_lo, -PI_HI), np.minimum(out_hi, PI_HI))


_MONO = {
    # name: (numpy fn, mpmath fn, exact point, increasing, domain, range)
    "exp": (np.exp, mpmath.exp, (0.0, 1.0), True, None, (0.0, _INF)),
    "log": (np.log, mpmath.log, (1.0, 0.0), True, (0.0, _INF), None),
    "tanh": (np.tanh, mpmath.tanh, (0.0, 0.0), True, None, (-1.0, 1.0)),
    "atan": (np.arctan, mpmath.atan, (0.0, 0.0), True, None, (-PI_HI / 2, PI_HI / 2)),
    "sinh": (np.sinh, mpmath.sinh, (0.0, 0.0), True, None, None),
    "asinh": (np.arcsinh, mpmath.asinh, (0.0, 0.0), True, None, None),
    "asin": (np.arcsin, mpmath.asin, (0.0, 0.0), True, (-1.0, 1.0), (-PI_HI / 2, PI_HI / 2)),
    "acos": (np.arccos, mpmath.acos, (1.0, 0.0), False, (-1.0, 1.0), (0.0, PI_HI)),
    "atanh": (np.arctanh, mpmath.atanh, (0.0, 0.0), True, (-1.0, 1.0), None),
    "erf": (None, mpmath.erf, (0.0, 0.0), True, None, (-1.0, 1.0)),
}
_MONO_CLASSES = {sympy.exp: "exp", sympy.log: "log", sympy.tanh: "tanh",
                 sympy.atan: "atan", sympy.sinh: "sinh", sympy.asinh: "asinh",
                 sympy.asin: "asin", sympy.acos: "acos", sympy.atanh: "atanh"}
