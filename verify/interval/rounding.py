"""Outward rounding: bounds moved whole floats towards -inf or +inf, the floats around
pi, and how many floats a library function's bounds are widened.
"""
from __future__ import annotations

__all__ = ["LIBRARY_ULPS", "PI_LO", "PI_HI", "round_down", "round_up"]

import math

import numpy as np

#: Floats by which the bounds of a library function (exp, sin, tanh, ...) are widened.
LIBRARY_ULPS = 8
#: Floats just below and just above pi.
PI_LO = math.pi
PI_HI = float(np.nextafter(math.pi, np.inf))

_INF = np.inf


def _down(x: np.ndarray, steps: int = 1) -> np.ndarray:
    for _ in range(steps):
        x = np.nextafter(x, -_INF)
    return x


def _up(x: np.ndarray, steps: int = 1) -> np.ndarray:
    for _ in range(steps):
        x = np.nextafter(x, _INF)
    return x


def _clean(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """NaN bounds become infinite (undefined means unknown)."""
    lo = np.where(np.isnan(lo), -_INF, lo)
    hi = np.where(np.isnan(hi), _INF, hi)
    return lo, hi


def round_down(x, steps: int = 1):
    """``x`` moved ``steps`` floats towards -inf."""
    return _down(np.asarray(x, dtype=float), steps)


def round_up(x, steps: int = 1):
    """``x`` moved ``steps`` floats towards +inf."""
    return _up(np.asarray(x, dtype=float), steps)
