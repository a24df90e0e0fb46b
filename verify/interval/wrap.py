"""The angle function ``wrap``: how it is recognised, and its interval, float and
mpmath values.
"""
from __future__ import annotations

__all__ = ["is_wrap"]

import mpmath
import numpy as np
import sympy

from .rounding import PI_HI, PI_LO


def is_wrap(expr: sympy.Basic) -> bool:
    """True for the toolkit's ``wrap`` function (recognised by class name)."""
    return isinstance(expr, sympy.Function) and type(expr).__name__ == "wrap"


def _wrap_interval(a):
    lo, hi = a
    inside = (lo > -PI_LO) & (hi <= PI_LO)
    out_lo = np.where(inside, lo, -PI_HI)
    out_hi = np.where(inside, hi, PI_HI)
    return out_lo, out_hi


def _wrap_numeric(x):
    r = np.pi - np.mod(np.pi - x, 2 * np.pi)
    return np.where(r > -np.pi, r, r + 2 * np.pi)


def _wrap_mp(x):
    return x - 2 * mpmath.pi * mpmath.ceil((x - mpmath.pi) / (2 * mpmath.pi))
