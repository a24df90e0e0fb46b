"""The sinc function: :class:`sinc_d` (sinc and its derivatives, defined at 0), how a
sinc is recognised and rewritten, and its interval, float and mpmath values.
"""
from __future__ import annotations

__all__ = ["sinc_d", "is_sinc", "normalize_functions"]

import mpmath
import numpy as np
import sympy
from sympy.core.function import ArgumentIndexError

from .rounding import LIBRARY_ULPS, _clean, _down, _up

#: First positive minimum of sinc (at 4.4934...) and a lower bound of its value.
_SINC_MIN_AT = 4.493409457909064
_SINC_MIN = -0.21723362821122166 - 1e-12
#: Below this |a| sinc derivatives are evaluated by their Taylor series (numerically).
_SINC_SERIES = 1e-3


class sinc_d(sympy.Function):
    r"""``sinc_d(k, a)``: the ``k``-th derivative of :math:`\sin(a)/a` (1 at 0 for k=0).

    Uses :math:`\mathrm{sinc}^{(k)}(a) = \int_0^1 t^k \cos^{(k)}(a t)\,dt`, so
    :math:`|\mathrm{sinc}^{(k)}| \le 1/(k+1)` everywhere; its derivative is
    ``sinc_d(k + 1, a)``, defined at 0 (unlike ``(a cos a - sin a)/a**2``).
    Printed as ``sinc(a)`` for k = 0.
    """

    nargs = 2

    @classmethod
    def eval(cls, k, a):
        if not (k.is_Integer and k >= 0):
            raise ValueError("sinc_d(k, a) needs an integer k >= 0")
        if a.is_zero:
            return sinc_d.at_zero(int(k))
        return None

    @staticmethod
    def at_zero(k: int) -> sympy.Expr:
        """The exact value of the k-th derivative of sinc at 0."""
        if k % 2:
            return sympy.S.Zero
        return sympy.Integer(-1) ** (k // 2) / (k + 1)

    def fdiff(self, argindex: int = 2):
        if argindex != 2:
            raise ArgumentIndexError(self, argindex)
        k, a = self.args
        return sinc_d(k + 1, a)

    def _eval_is_extended_real(self):
        return True if self.args[1].is_extended_real else None

    def _eval_is_finite(self):
        return True if self.args[1].is_extended_real else None

    def _sympystr(self, printer) -> str:
        k, a = self.args
        if k == 0:
            return f"sinc({printer._print(a)})"
        return f"sinc_d({k}, {printer._print(a)})"

    def _eval_rewrite_as_sin(self, k, a, **kwargs):
        return sympy.diff(sympy.sin(a) / a, a, int(k)) if a.is_Symbol else None


def is_sinc(expr: sympy.Basic) -> bool:
    """True for sympy's sinc or the toolkit's (a subclass)."""
    return isinstance(expr, sympy.sinc)


def normalize_functions(expr: sympy.Basic) -> sympy.Basic:
    """``expr`` with every sinc written ``sinc_d(0, a)`` (derivatives defined at 0).

    Parameters
    ----------
    expr : sympy.Basic

    Returns
    -------
    sympy.Basic
    """
    if not expr.has(sympy.sinc):
        return expr
    return expr.replace(lambda e: is_sinc(e), lambda e: sinc_d(0, e.args[0]))


def _sinc_value(x):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(x == 0, 1.0, np.sin(x) / np.where(x == 0, 1.0, x))


def _sinc_interval(a, k: int):
    lo, hi = a
    bound = 1.0 / (k + 1)
    if k == 0:
        alo, ahi = np.abs(lo), np.abs(hi)
        near = np.minimum(alo, ahi)
        far = np.maximum(alo, ahi)
        straddle = (lo <= 0) & (hi >= 0)
        near = np.where(straddle, 0.0, near)
        ok = far <= _SINC_MIN_AT        # sinc decreases in |a| on [0, 4.49]
        top = np.where(near == 0, 1.0, _up(_sinc_value(near), LIBRARY_ULPS + 2))
        bottom = _down(_sinc_value(far), LIBRARY_ULPS + 2)
        out_lo = np.where(ok, bottom, _SINC_MIN)
        out_hi = np.where(ok, np.minimum(top, 1.0), 1.0)
        return _clean(np.maximum(out_lo, _SINC_MIN), np.minimum(out_hi, 1.0))
    # k >= 1: value at 0 plus |a| times the bound of the next derivative.
    c = float(sinc_d.at_zero(k))
    r = _up(np.maximum(np.abs(lo), np.abs(hi)) / (k + 2), 2)
    out_lo = np.maximum(_down(c - r, 2), float(_down(np.float64(-bound))))
    out_hi = np.minimum(_up(c + r, 2), float(_up(np.float64(bound))))
    return _clean(out_lo, out_hi)


def _sinc_numeric(x, k: int):
    if k == 0:
        return _sinc_value(x)
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < _SINC_SERIES
    xs = np.where(small, 1.0, x)
    s, c = np.sin(xs), np.cos(xs)
    if k == 1:
        exact = (xs * c - s) / xs**2
        series = -x / 3 + x**3 / 30
    elif k == 2:
        exact = ((2 - xs**2) * s - 2 * xs * c) / xs**3
        series = -1 / 3 + x**2 / 10
    else:
        return np.array([float(_sinc_mp(mpmath.mpf(float(v)), k)) for v in x.ravel()]
                        ).reshape(x.shape)
    return np.where(small, series, exact)


def _sinc_mp(x, k: int):
    if k == 0:
        return mpmath.mpf(1) if x == 0 else mpmath.sin(x) / x
    # sinc^(k)(x) = int_0^1 t^k cos^(k)(x t) dt, cos^(k)(u) = cos(u + k pi/2)
    return mpmath.quad(lambda t: t**k * mpmath.cos(x * t + k * mpmath.pi / 2), [0, 1])
