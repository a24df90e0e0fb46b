"""Conditions over intervals: a comparison is a pair (may be true, may be false)."""
from __future__ import annotations

__all__ = []

import sympy


def _cmp(a, b, op: str):
    """Tri-state comparison: (may be true, may be false) arrays."""
    (alo, ahi), (blo, bhi) = a, b
    if op == "<":
        sure_t, sure_f = ahi < blo, alo >= bhi
    elif op == "<=":
        sure_t, sure_f = ahi <= blo, alo > bhi
    elif op == ">":
        sure_t, sure_f = alo > bhi, ahi <= blo
    elif op == ">=":
        sure_t, sure_f = alo >= bhi, ahi < blo
    elif op == "==":
        sure_t = (alo == ahi) & (blo == bhi) & (alo == blo)
        sure_f = (ahi < blo) | (alo > bhi)
    else:  # "!="
        sure_f = (alo == ahi) & (blo == bhi) & (alo == blo)
        sure_t = (ahi < blo) | (alo > bhi)
    return ~sure_f, ~sure_t


_REL = {sympy.StrictLessThan: "<", sympy.LessThan: "<=", sympy.StrictGreaterThan: ">",
        sympy.GreaterThan: ">=", sympy.Equality: "==", sympy.Unequality: "!="}
