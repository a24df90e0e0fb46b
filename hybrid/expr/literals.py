"""Number literals as exact sympy numbers: ``0.1`` is 1/10, as written.

Shared by the parser (literals in the text, numbers given as YAML numbers) and the
printer (Python numbers passed to :func:`~hybrid.expr.to_source`).
"""
from __future__ import annotations

__all__ = []

import math
import re

import sympy

from ..errors import ExpressionError


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


#: A decimal float literal as Python (or YAML) writes it: ``1.5``, ``.5``, ``5.``,
#: ``1e-9``, ``-2.5E+3``, ``1_000.5``.
_DECIMAL = re.compile(r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)"
                      r"(?:[eE][-+]?[0-9][0-9_]*)?")


def _underflows(value: float, text: str) -> bool:
    """Whether a literal ``text`` is not zero but its double ``value`` is (1e-400)."""
    if value != 0:
        return False
    mantissa = re.split(r"[eE]", text.strip(), maxsplit=1)[0]
    return bool(_DECIMAL.fullmatch(text.strip())) and bool(re.search(r"[1-9]", mantissa))


def _number(value: int | float, text: str = "") -> sympy.Expr:
    """The exact sympy number of a Python int or float.

    A float is the exact rational of the decimal as written: ``text`` (the literal's
    source) when it is a decimal literal of that float, else the float's shortest
    decimal, ``repr(value)`` (the same for any literal of up to 15 significant
    digits).  So ``0.1`` is 1/10 and ``1e-300`` is 1/10**300; simulation uses the
    nearest double of it, which is ``value`` again.

    Raises ExpressionError for a float that is not finite (``1e400``) or that is
    written non-zero but is zero as a double (``1e-400``).
    """
    if isinstance(value, int):
        return sympy.Integer(value)
    if not math.isfinite(value) or _underflows(value, text):
        raise ExpressionError(f"{text or repr(value)} is out of the range of floating "
                              "point", text)
    if value == 0:   # (and never Rational("0e999999999"), which computes 10**999999999)
        return sympy.S.Zero
    literal = text.strip().replace("_", "")
    if _DECIMAL.fullmatch(literal):
        number = sympy.Rational(literal)
        if number.p / number.q == value:   # int / int is correctly rounded
            return number
    return sympy.Rational(repr(value))
