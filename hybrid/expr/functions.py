"""The functions an expression may call: the whitelist, and the custom ``wrap``, ``sinc``.

``wrap`` and ``sinc`` are sympy functions with derivatives; :data:`NUMPY_FUNCTIONS`
holds their numeric versions for :func:`sympy.lambdify`.  :data:`_FUNCTIONS` and
:data:`_DISTRIBUTIONS` give each callable name its arity, usage and sympy builder.
"""
from __future__ import annotations

__all__ = ["wrap", "sinc", "NUMPY_FUNCTIONS", "FUNCTIONS"]

from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Mapping

import mpmath
import numpy as np
import sympy
from sympy.core.function import ArgumentIndexError

#: Decimal digits of a sympy Float made from a Python float (53 bits).
_FLOAT_DIGITS = 15
#: Above this size wrap(a) of an exact number stays unevaluated (evalf still works).
_EXACT_WRAP_LIMIT = 2**40


def _wrap_mpf(value: mpmath.mpf, prec: int) -> mpmath.mpf:
    """``pi - mod(pi - value, 2*pi)`` of a real mpmath number, correct to ``prec`` bits.

    Works at a precision that covers the size of ``value`` (the multiple of 2*pi
    taken away) and the smallness of the result (cancellation near 2*k*pi).
    """
    if not value:
        return value
    size = max(0, int(mpmath.mag(value)))
    bits = prec + 20 + size
    for _ in range(8):
        with mpmath.workprec(bits):
            result = mpmath.pi - (mpmath.pi - value) % (2 * mpmath.pi)
        small = max(0, -int(mpmath.mag(result))) if result else prec
        need = prec + 20 + size + small
        if bits >= need:
            break
        bits = need
    return result


class wrap(sympy.Function):
    r"""The angle ``a`` mapped into :math:`(-\pi, \pi]`: ``pi - Mod(pi - a, 2*pi)``.

    Evaluates exactly at exact real numbers of moderate size (``wrap(4)`` is
    ``4 - 2*pi``), to a float at floats (``wrap(4.0)``, like ``sin(4.0)``), is
    idempotent (``wrap(wrap(a))`` is ``wrap(a)``) and has derivative 1 (everywhere
    but at the jumps).
    """

    nargs = 1

    @classmethod
    def eval(cls, a: sympy.Expr) -> sympy.Expr | None:
        if isinstance(a, wrap):
            return a
        if not (a.is_number and a.is_extended_real and a.is_finite):
            return None
        if a.has(sympy.Float):
            value = a if a.is_Float else a.evalf(_FLOAT_DIGITS)
            if not value.is_Float:
                return None
            if value.is_zero:
                return value
            return sympy.Float(_wrap_mpf(mpmath.mpf(value._mpf_), value._prec),
                               precision=value._prec)
        if abs(a).evalf(5) > _EXACT_WRAP_LIMIT:
            return None   # sympy's exact Mod is unreliable here; evalf still works
        return cls._eval_rewrite_as_Mod(a)

    def fdiff(self, argindex: int = 1) -> sympy.Expr:
        if argindex != 1:
            raise ArgumentIndexError(self, argindex)
        return sympy.S.One

    @staticmethod
    def _eval_rewrite_as_Mod(a: sympy.Expr, **kwargs) -> sympy.Expr:
        return sympy.pi - sympy.Mod(sympy.pi - a, 2 * sympy.pi)

    def _eval_evalf(self, prec: int) -> sympy.Float | None:
        a = self.args[0]
        if not a.is_number:
            return None
        size = abs(a).evalf(5)
        extra = 0
        if size.is_Float and size:
            extra = max(0, int(mpmath.mag(mpmath.mpf(size._mpf_))))
        value = a.evalf(mpmath.libmp.prec_to_dps(prec + extra + 20))
        if not value.is_Float:
            return None
        return sympy.Float(_wrap_mpf(mpmath.mpf(value._mpf_), prec), precision=prec)

    def _eval_is_extended_real(self) -> bool | None:
        return True if self.args[0].is_extended_real else None

    def _eval_is_finite(self) -> bool | None:
        return True if self.args[0].is_extended_real else None


class sinc(sympy.sinc):
    r"""The unnormalised sinc, :math:`\sin(a)/a` with value 1 at 0.

    sympy's own :class:`sympy.sinc` (evaluation at 0 and multiples of pi, series,
    ``rewrite(sin)``, numeric evaluation through mpmath) with a derivative that is
    defined at 0: ``Piecewise(((a*cos(a) - sin(a))/a**2, Ne(a, 0)), (0, True))``.

    Notes
    -----
    Differentiating the piecewise derivative again gives 0 at exactly ``a = 0``, not
    the true value -1/3 of the second derivative there (sympy issue 11402).
    """

    def _numpycode(self, printer) -> str:
        # sympy's NumPy printer would write numpy.sinc(a/pi); lambdify's namespace
        # resolves `sinc` to NUMPY_FUNCTIONS["sinc"], which divides by pi itself.
        return f"sinc({printer._print(self.args[0])})"

    def fdiff(self, argindex: int = 1) -> sympy.Expr:
        if argindex != 1:
            raise ArgumentIndexError(self, argindex)
        a = self.args[0]
        return sympy.Piecewise(((a * sympy.cos(a) - sympy.sin(a)) / a**2, sympy.Ne(a, 0)),
                               (sympy.S.Zero, True))


def _wrap_numpy(a):
    """Numeric :class:`wrap`: ``a`` itself inside (-pi, pi), else
    ``pi - mod(pi - a, 2*pi)``, never returning -pi.

    Angles already inside are returned exactly (the formula would round a small angle
    to a multiple of ulp(pi)), which is also the cheap common case.  (``np.mod``
    rounds to ``2*pi`` for tiny negative arguments, which would give -pi.)
    """
    a = np.asarray(a, dtype=float)
    inside = np.abs(a) < np.pi
    if inside.all():
        return a
    r = np.pi - np.mod(np.pi - a, 2 * np.pi)
    return np.where(inside, a, np.where(r > -np.pi, r, r + 2 * np.pi))


def _sinc_numpy(a):
    """Numeric :class:`sinc`: ``np.sinc`` is the normalised sin(pi x)/(pi x)."""
    return np.sinc(np.asarray(a) / np.pi)


#: Numeric implementations of the custom functions, keyed by sympy class name, for
#: ``sympy.lambdify(args, expr, modules=[NUMPY_FUNCTIONS, "numpy"])``.
NUMPY_FUNCTIONS: dict[str, Callable] = {"wrap": _wrap_numpy, "sinc": _sinc_numpy}


@dataclass(frozen=True)
class _Function:
    """A whitelisted function: arity bounds, how to write it, the sympy builder."""

    low: int
    high: int | None          # None: no upper bound
    usage: str
    build: Callable[..., sympy.Expr] | None   # None: built specially (where)


def _hypot(a: sympy.Expr, b: sympy.Expr) -> sympy.Expr:
    return sympy.sqrt(a**2 + b**2)


_FUNCTIONS: Mapping[str, _Function] = MappingProxyType({
    "sin": _Function(1, 1, "sin(a)", sympy.sin),
    "cos": _Function(1, 1, "cos(a)", sympy.cos),
    "tan": _Function(1, 1, "tan(a)", sympy.tan),
    "asin": _Function(1, 1, "asin(a)", sympy.asin),
    "acos": _Function(1, 1, "acos(a)", sympy.acos),
    "atan": _Function(1, 1, "atan(a)", sympy.atan),
    "atan2": _Function(2, 2, "atan2(y, x)", sympy.atan2),
    "sinh": _Function(1, 1, "sinh(a)", sympy.sinh),
    "cosh": _Function(1, 1, "cosh(a)", sympy.cosh),
    "tanh": _Function(1, 1, "tanh(a)", sympy.tanh),
    "exp": _Function(1, 1, "exp(a)", sympy.exp),
    "log": _Function(1, 1, "log(a)", sympy.log),
    "sqrt": _Function(1, 1, "sqrt(a)", sympy.sqrt),
    "abs": _Function(1, 1, "abs(a)", sympy.Abs),
    "sign": _Function(1, 1, "sign(a)", sympy.sign),
    "min": _Function(2, None, "min(a, b, ...)", sympy.Min),
    "max": _Function(2, None, "max(a, b, ...)", sympy.Max),
    "hypot": _Function(2, 2, "hypot(a, b)", _hypot),
    "sinc": _Function(1, 1, "sinc(a)", sinc),
    "wrap": _Function(1, 1, "wrap(a)", wrap),
    "where": _Function(3, 3, "where(condition, a, b)", None),
})

_DISTRIBUTIONS: Mapping[str, _Function] = MappingProxyType({
    "uniform": _Function(2, 2, "uniform(low, high)", None),
    "normal": _Function(2, 2, "normal(mean, std)", None),
    "choice": _Function(1, None, "choice(a, b, ...)", None),
})

#: The functions an expression may call.
FUNCTIONS: tuple[str, ...] = tuple(_FUNCTIONS)
