"""Scalar helpers of the generated code, with numpy's semantics on one float.

The numpy backend evaluates ``max``/``min`` as ``numpy.maximum``/``numpy.minimum``
(NaN wins), ``sign`` as ``numpy.sign`` (NaN stays NaN), ``wrap`` and ``sinc`` as
:data:`hybrid.expr.NUMPY_FUNCTIONS`.  These are the same formulas on one float, so
that the numba backend computes the same numbers.  They are plain Python: the
generated module (:mod:`hybrid.native.cache`) includes their source and jits them
with the kernel.
"""
from __future__ import annotations

__all__ = ["nan_max", "nan_min", "nan_sign", "wrap_angle", "sinc_unnormalised",
           "all_finite", "SCALAR_FUNCTIONS"]

import math

#: numpy.sinc(x) replaces x = 0 by this before dividing (sin(pi x) / (pi x)).
SINC_ZERO = 1.0e-20
#: numpy's sine; the generated module binds the calibrated one.
f_sin = math.sin


def nan_max(a: float, b: float) -> float:
    """``numpy.maximum(a, b)``: NaN if either is NaN."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


def nan_min(a: float, b: float) -> float:
    """``numpy.minimum(a, b)``: NaN if either is NaN."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


def nan_sign(a: float) -> float:
    """``numpy.sign(a)``: -1, 0 or 1, NaN for NaN."""
    if a > 0:
        return 1.0
    if a < 0:
        return -1.0
    if a == 0:
        return 0.0
    return a


def _mod(a: float, b: float) -> float:
    """``numpy.mod(a, b)``: the remainder with the sign of b.  Python's float ``%``
    (numba implements its algorithm) is numpy's: fmod, then b added when the signs
    differ, and a zero takes the sign of b."""
    return a % b


def wrap_angle(a: float) -> float:
    """:func:`hybrid.expr._wrap_numpy` on one float: ``a`` in (-pi, pi]."""
    if abs(a) < math.pi:
        return a
    r = math.pi - _mod(math.pi - a, 2 * math.pi)
    return r if r > -math.pi else r + 2 * math.pi


def sinc_unnormalised(a: float) -> float:
    """:func:`hybrid.expr._sinc_numpy` on one float: ``numpy.sinc(a / pi)``, whose
    sine is numpy's (``f_sin``, :mod:`hybrid.native.parity`)."""
    x = a / math.pi
    y = math.pi * (SINC_ZERO if x == 0 else x)
    return f_sin(y) / y


def all_finite(v) -> bool:
    """Whether every entry of the 1-D array ``v`` is finite (``numpy.isfinite().all()``)."""
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    return True


#: The helpers, in dependency order, as the generated module includes them.
SCALAR_FUNCTIONS = (nan_max, nan_min, nan_sign, _mod, wrap_angle, sinc_unnormalised,
                    all_finite)
