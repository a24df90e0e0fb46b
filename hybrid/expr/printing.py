"""The printer: sympy expressions and conditions back in the file syntax
(:func:`to_source`).
"""
from __future__ import annotations

__all__ = ["to_source"]

import math

import sympy
from sympy.printing.precedence import precedence
from sympy.printing.str import StrPrinter

from .literals import _is_number, _number

#: Most significant digits of an exact number printed as a decimal rather than p/q
#: (2**-100 is a finite decimal of 70 digits).
_DECIMAL_DIGITS = 30


def _decimal_text(number: sympy.Rational) -> str | None:
    """The exact decimal of a rational, as Python writes floats (``0.3``, ``1e-300``,
    ``-2.5e+20``), or None if it is not a finite decimal of a few digits (1/3)."""
    p, q = int(number.p), int(number.q)
    twos = (q & -q).bit_length() - 1
    fives, rest = 0, q >> twos
    while rest % 5 == 0:
        rest //= 5
        fives += 1
    if rest != 1:
        return None
    places = max(twos, fives)                  # number = m / 10**places
    m = abs(p) * (10**places // q)
    digits = str(m)
    stripped = digits.rstrip("0")
    exponent = len(digits) - len(stripped) - places   # number = stripped * 10**exponent
    digits = stripped
    if len(digits) > _DECIMAL_DIGITS:
        return None
    sign = "-" if p < 0 else ""
    point = len(digits) + exponent             # digits before the decimal point
    if -4 <= point - 1 < 16:                   # the range where repr is positional
        if exponent >= 0:
            return f"{sign}{digits}{'0' * exponent}"
        if point > 0:
            return f"{sign}{digits[:point]}.{digits[point:]}"
        return f"{sign}0.{'0' * -point}{digits}"
    mantissa = digits[0] + (f".{digits[1:]}" if len(digits) > 1 else "")
    return f"{sign}{mantissa}e{point - 1:+03d}"


class _SourcePrinter(StrPrinter):
    """Prints sympy expressions and conditions in the file syntax.

    Exact numbers that are finite decimals print as decimals (3/10 as ``0.3``, which
    reads back as exactly 3/10), other rationals as fractions (``1/3``).
    """

    def _print_Float(self, expr: sympy.Float) -> str:
        if expr._prec <= 53 and math.isfinite(float(expr)):
            return repr(float(expr))     # shortest text that reads back exactly
        return super()._print_Float(expr)

    def _print_Rational(self, expr: sympy.Rational) -> str:
        return _decimal_text(expr) or super()._print_Rational(expr)

    def _print_Integer(self, expr: sympy.Integer) -> str:
        text = super()._print_Integer(expr)
        if len(text.lstrip("-")) > 16 and text.endswith("000"):   # 10**20 as 1e+20
            short = _decimal_text(expr)
            if short is not None and len(short) < len(text):
                return short
        return text

    def _print_Mul(self, expr: sympy.Mul) -> str:
        # Read back, "2*(y + 4)*z" is (2*(y + 4))*z and sympy distributes 2*(y + 4):
        # keep the coefficient apart as 2*((y + 4)*z) (or -((y + 4)*z)).
        coeff, rest = expr.as_coeff_Mul()
        if (coeff != 1 and isinstance(rest, sympy.Mul)
                and any(isinstance(factor, sympy.Add) for factor in rest.args)):
            inner = super()._print_Mul(rest)
            return f"-({inner})" if coeff == -1 else f"{self._print(coeff)}*({inner})"
        if coeff.is_Rational and not coeff.is_Integer:
            # a decimal coefficient as 0.3*x, not sympy's 3*x/10
            decimal = _decimal_text(abs(coeff))
            if decimal is not None:
                sign = "-" if coeff.is_negative else ""
                inner = self.parenthesize(rest, precedence(expr), strict=True)
                if inner.startswith("1/"):
                    return f"{sign}{decimal}{inner[1:]}"
                return f"{sign}{decimal}*{inner}"
        return super()._print_Mul(expr)

    def _print_Pow(self, expr: sympy.Pow, rational: bool = False) -> str:
        e = expr.exp
        if e.is_Rational and not e.is_Integer and e.is_positive and e != sympy.S.Half:
            decimal = _decimal_text(e)
            if decimal is not None:   # x**2.5, not x**(5/2)
                return f"{self.parenthesize(expr.base, precedence(expr))}**{decimal}"
        return super()._print_Pow(expr, rational)

    def _print_Exp1(self, expr) -> str:
        return "exp(1)"

    def _print_Abs(self, expr: sympy.Abs) -> str:
        return f"abs({self._print(expr.args[0])})"

    def _print_Min(self, expr: sympy.Min) -> str:
        return f"min({self.stringify(expr.args, ', ')})"

    def _print_Max(self, expr: sympy.Max) -> str:
        return f"max({self.stringify(expr.args, ', ')})"

    def _print_Piecewise(self, expr: sympy.Piecewise) -> str:
        *pieces, (last, default) = expr.args
        if default is not sympy.true:
            return super()._print_Piecewise(expr)
        out = self._print(last)
        for value, condition in reversed(pieces):
            out = f"where({self._print(condition)}, {self._print(value)}, {out})"
        return out

    def _print_Heaviside(self, expr) -> str:
        a = self._print(expr.args[0])
        middle = self._print(expr.args[1]) if len(expr.args) > 1 else "1/2"
        return f"where({a} > 0, 1, where({a} < 0, 0, {middle}))"

    def _print_Relational(self, expr) -> str:
        lhs, rhs = self._print(expr.lhs), self._print(expr.rhs)
        if expr.rel_op == "==":
            return f"({lhs} <= {rhs} and {lhs} >= {rhs})"
        if expr.rel_op == "!=":
            return f"({lhs} < {rhs} or {lhs} > {rhs})"
        return f"{lhs} {expr.rel_op} {rhs}"

    def _operand(self, expr: sympy.Basic) -> str:
        text = self._print(expr)
        return f"({text})" if isinstance(expr, (sympy.And, sympy.Or)) else text

    def _print_And(self, expr: sympy.And) -> str:
        return " and ".join(self._operand(a) for a in expr.args)

    def _print_Or(self, expr: sympy.Or) -> str:
        return " or ".join(self._operand(a) for a in expr.args)

    def _print_ITE(self, expr) -> str:
        # sympy folds where(...) inside a condition of where(...) into ITE(c, a, b)
        c, a, b = (self._print(arg) for arg in expr.args)
        return f"(({c}) and ({a}) or not ({c}) and ({b}))"

    def _print_Not(self, expr: sympy.Not) -> str:
        return f"not ({self._print(expr.args[0])})"

    def _print_BooleanTrue(self, expr) -> str:
        return "True"

    def _print_BooleanFalse(self, expr) -> str:
        return "False"


def to_source(expr: sympy.Basic | bool | int | float) -> str:
    """Print an expression or condition back in the file syntax.

    For every expression the parser produces, ``parse_expression(to_source(e), names)``
    equals ``e`` (likewise for conditions).  sympy objects outside the grammar that
    sympy may produce (``Eq``, ``Ne``, ``ITE``, ``Heaviside``) are printed as equivalent
    expressions of the grammar (reading those back gives an equal value, not always
    the same sympy tree); anything else falls back to sympy's own spelling.

    Parameters
    ----------
    expr : sympy.Basic, bool, int or float

    Returns
    -------
    str
    """
    if isinstance(expr, bool):
        return "True" if expr else "False"
    if _is_number(expr):
        expr = _number(expr)
    if not isinstance(expr, sympy.Basic):
        raise TypeError(f"to_source expects a sympy expression, got {type(expr).__name__}")
    return _SourcePrinter().doprint(expr)
