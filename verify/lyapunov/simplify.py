"""Symbolic helpers: sizes measured on the DAG, cheap bounded simplifications, zero
tests, Lie derivatives.
"""
from __future__ import annotations

__all__ = ['lie_derivative', 'tree_size', 'polynomial_degree_bound']

import math
import time
from typing import Mapping

import sympy

from .. import interval as iv
from .tuning import EXPAND_MAX_OPS, FU_MAX_ARG_OPS, FU_MAX_OPS, FU_MAX_TRIG, INVERSE_SIMPLIFY_MAX_OPS, NORMAL_FORM_MAX_OPS


def _exact(v: float) -> sympy.Expr:
    """The decimal a float was written as, exactly (0.1 -> 1/10)."""
    if float(v).is_integer():
        return sympy.Integer(int(v))
    return sympy.Rational(repr(float(v)))


def _rationalize(expr: sympy.Basic) -> sympy.Basic:
    """Floats of an expression replaced by the decimals they were written as."""
    floats = expr.atoms(sympy.Float)
    if not floats:
        return expr
    return expr.xreplace({f: _exact(float(f)) for f in floats})


def lie_derivative(v: sympy.Expr, rates: Mapping[sympy.Symbol, sympy.Expr]) -> sympy.Expr:
    """sum_x dV/dx * rate_x over the symbols of V that have a rate."""
    out = sympy.S.Zero
    for x in sorted(v.free_symbols, key=str):
        if x in rates and rates[x] != 0:
            out += sympy.diff(v, x) * rates[x]
    return out


def _ops(e: sympy.Basic) -> int:
    """Size of an expression: its number of nodes (cheaper than count_ops)."""
    return sum(1 for _ in sympy.preorder_traversal(e))


def _dag(e: sympy.Basic) -> list[tuple[sympy.Basic, tuple]]:
    """The distinct sub-expressions of ``e`` with their arguments, children first."""
    kids: dict[sympy.Basic, tuple] = {}
    order = []
    stack = [(e, False)]
    while stack:
        x, expanded = stack.pop()
        if expanded:
            order.append((x, kids[x]))
            continue
        if x in kids:
            continue
        kids[x] = tuple(x.args)
        stack.append((x, True))
        stack.extend((a, False) for a in kids[x] if a not in kids)
    return order


def tree_size(e: sympy.Basic, limit: int | None = None) -> int:
    """Number of nodes of ``e`` as a tree, counted on its DAG (linear time, so a chain of
    lets that doubles the tree at each step is measured without being walked).  Stops
    counting past ``limit``."""
    cap = limit if limit is not None else math.inf
    memo: dict[sympy.Basic, float] = {}
    for x, args in _dag(e):
        if x not in memo:
            memo[x] = min(cap + 1, 1 + sum(memo[a] for a in args))
    return int(memo[e])


def polynomial_degree_bound(e: sympy.Basic) -> float:
    """An upper bound of the total polynomial degree of ``e`` in its symbols, computed on
    the DAG: what expanding it could produce (functions and non-integer powers count
    as their arguments' degree)."""
    memo: dict[sympy.Basic, float] = {}
    for x, args in _dag(e):
        if x in memo:
            continue
        degs = [memo[a] for a in args]
        if x.is_Symbol:
            d = 1.0
        elif x.is_number or not degs:
            d = 0.0
        elif x.is_Mul:
            d = sum(degs)
        elif x.is_Pow:
            if x.exp.is_Integer:
                d = degs[0] * abs(int(x.exp)) if degs[0] > 0 else 0.0
            else:           # not expanded by sympy: counts as its base
                d = degs[0]
        else:
            d = max(degs)
        memo[x] = d
    return memo[e]


def _sinc_args(e: sympy.Basic) -> set:
    return {s.args[1] for s in e.atoms(iv.sinc_d) if s.args[0] == 0}


def _unfold_sinc(e: sympy.Basic) -> sympy.Basic:
    return e.replace(lambda x: isinstance(x, iv.sinc_d) and x.args[0] == 0,
                     lambda x: sympy.sin(x.args[1]) / x.args[1])


def _fold_sinc(e: sympy.Basic, args: set) -> sympy.Basic | None:
    """sin(a)/a back to sinc(a); None if a division by a sinc argument remains."""
    for a in args:
        e = e.subs(sympy.sin(a) / a, iv.sinc_d(0, a))
    for a in args:
        for p in e.atoms(sympy.Pow):
            if p.exp.is_negative and p.base.has(a) and (p.base - a).is_zero is not False:
                if p.base == a or sympy.simplify(p.base - a) == 0:
                    return None
    return e


def _normal_form(e: sympy.Expr) -> sympy.Expr | None:
    """Rational normal form modulo sin^2 + cos^2 = 1 (other functions kept opaque)."""
    atoms: dict[sympy.Basic, sympy.Symbol] = {}
    pairs = []

    def opaque(x):
        if x in atoms:
            return atoms[x]
        d = sympy.Dummy("a", real=True)
        atoms[x] = d
        return d

    def visit(x):
        if x.is_Atom:
            return x
        if x.is_Add or x.is_Mul:
            return x.func(*[visit(a) for a in x.args])
        if x.is_Pow and x.exp.is_Integer:
            return visit(x.base) ** x.exp
        if isinstance(x, (sympy.sin, sympy.cos)) and x.args[0].is_Add and \
                len(x.args[0].args) <= 3:
            return visit(sympy.expand_trig(x))
        if isinstance(x, (sympy.sin, sympy.cos)):
            a = x.args[0]
            s = opaque(sympy.sin(a))
            c = opaque(sympy.cos(a))
            if (s, c) not in pairs:
                pairs.append((s, c))
            return s if isinstance(x, sympy.sin) else c
        return opaque(x)

    try:
        y = visit(e)
        num, den = sympy.fraction(sympy.together(y))
        num, den = sympy.expand(num), sympy.expand(den)
        for s, c in pairs:
            rel = s**2 + c**2 - 1
            if num.has(s):
                num = sympy.rem(num, rel, s)
            if den.has(s):
                den = sympy.rem(den, rel, s)
        r = sympy.cancel(num / den)
        back = {d: x for x, d in atoms.items()}
        return r.xreplace(back)
    except (sympy.PolynomialError, RecursionError, ValueError, TypeError,
            ZeroDivisionError):
        return None


def _fu_ok(e: sympy.Expr) -> bool:
    """Whether sympy's fu (exponential in the number of trig terms) is affordable."""
    if not e.has(sympy.sin, sympy.cos, sympy.tan):
        return False
    trig = [x for x in sympy.preorder_traversal(e)
            if isinstance(x, (sympy.sin, sympy.cos, sympy.tan))]
    return len(trig) <= FU_MAX_TRIG and _ops(e) <= FU_MAX_OPS and \
        all(_ops(x.args[0]) <= FU_MAX_ARG_OPS for x in trig)


def _simplify(e: sympy.Expr, thorough: bool, deadline: float | None = None) -> sympy.Expr:
    """The smallest of a few cheap rewritings (no general ``simplify``: it can take
    minutes)."""
    cands = [e]
    args = _sinc_args(e)

    def add(x):
        if x is not None and not x.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            cands.append(x)

    try:
        if _ops(e) <= EXPAND_MAX_OPS:
            add(sympy.expand(e))
        if args:
            un = sympy.expand(_unfold_sinc(e))
            add(_fold_sinc(un, args))
        base = min(cands, key=_ops)
        if _fu_ok(base):
            f = sympy.fu(base)
            add(f)
            add(sympy.expand(f))
        if thorough and _ops(base) <= NORMAL_FORM_MAX_OPS and \
                (deadline is None or time.perf_counter() < deadline):
            nf = _normal_form(_unfold_sinc(base) if args else base)
            if nf is not None:
                if args:
                    nf = _fold_sinc(nf, args)
                if nf is not None:
                    add(nf)
                    if _ops(nf) <= EXPAND_MAX_OPS:
                        add(sympy.expand(nf))
                    if _fu_ok(nf):
                        add(sympy.fu(nf))
        add(sympy.factor_terms(min(cands, key=_ops)))
    except (RecursionError, TypeError, ValueError, sympy.PolynomialError):
        pass
    return min(cands, key=_ops)


def _unwrap_in_trig(e: sympy.Basic) -> sympy.Basic:
    """sin/cos(k wrap(a) + b) -> sin/cos(k a + b) for integer k (exact: the
    difference of the arguments is a multiple of 2 pi)."""
    def fix(node):
        arg = node.args[0]
        for w in sorted((a for a in arg.atoms(sympy.Function) if iv.is_wrap(a)),
                        key=sympy.default_sort_key):
            k = sympy.expand(arg).coeff(w)
            if k.is_integer and not sympy.expand(arg - k * w).has(w):
                arg = arg.xreplace({w: w.args[0]})
        return node.func(arg)
    return e.replace(lambda n: isinstance(n, (sympy.sin, sympy.cos)), fix)


def _unwrap_integer_wraps(d: sympy.Expr) -> sympy.Expr:
    """``d`` with every wrap(a) replaced by a, when d is linear in them with integer
    coefficients (so the two differ by a multiple of 2 pi); else ``d`` unchanged."""
    wraps = sorted((a for a in d.atoms(sympy.Function) if iv.is_wrap(a)),
                   key=sympy.default_sort_key)
    if not wraps:
        return d
    e = sympy.expand(d)
    for w in wraps:
        k = e.coeff(w)
        if not k.is_integer or sympy.expand(e - k * w).has(w):
            return d
    return e.xreplace({w: w.args[0] for w in wraps})


def _identically_zero(d: sympy.Expr) -> bool:
    """Whether ``d`` simplifies to 0 (a proof; False means not shown)."""
    d = _unwrap_in_trig(d)
    if d == 0:
        return True
    try:
        if _simplify(d, thorough=True) == 0:
            return True
        d2 = sympy.expand_trig(d)
        return _ops(d2) <= INVERSE_SIMPLIFY_MAX_OPS and sympy.simplify(d2) == 0
    except (TypeError, ValueError, RecursionError, sympy.PolynomialError):
        return False


def _is_zero(e) -> bool:
    if e == 0:
        return True
    try:
        s = _simplify(e, thorough=_ops(e) <= NORMAL_FORM_MAX_OPS // 4)
        return s == 0
    except Exception:
        return False
