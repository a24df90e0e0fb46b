"""The ``sign`` method: signs of terms and their common zero set."""
from __future__ import annotations

__all__ = []

import itertools
from fractions import Fraction
from typing import Mapping, Sequence, TYPE_CHECKING

import sympy

from .. import interval as iv
from .evaluation import _away, _exact_value
from .problem import _box_interval
from .simplify import _ops
from .tuning import MAX_PIECES

if TYPE_CHECKING:
    from .evaluation import Outcome
    from .problem import ModeProblem


_ODD_MONOTONE = (sympy.tanh, sympy.atan, sympy.sinh, sympy.asinh, sympy.erf, sympy.sign)


class _Unknown(Exception):
    pass


class _SignCtx:
    def __init__(self, problem: ModeProblem):
        self.problem = problem
        self.box = problem.box
        self.cache: dict = {}

    def interval(self, e) -> tuple[float, float]:
        if e not in self.cache:
            self.cache[e] = _box_interval(e, self.box)
        return self.cache[e]


def _combine(dnfs: Sequence[list]) -> list:
    """Intersection of zero sets given in DNF (a superset past MAX_PIECES)."""
    if any(not d for d in dnfs):
        return []
    total = 1
    for d in dnfs:
        total *= len(d)
    if total > MAX_PIECES:
        return min(dnfs, key=len)
    out = []
    for combo in itertools.product(*dnfs):
        conj = tuple(dict.fromkeys(a for c in combo for a in c))
        if conj not in out:
            out.append(conj)
    return out


def _zeros_of(u: sympy.Expr, ctx: _SignCtx) -> list:
    """{u = 0} on the box in DNF."""
    if u.is_number:
        return [] if u != 0 else [()]
    lo, hi = ctx.interval(u)
    if lo > 0 or hi < 0:
        return []
    if u.is_Mul:
        out = []
        for f in u.args:
            z = _zeros_of(f, ctx)
            if () in z:
                return [()]
            out += [c for c in z if c not in out]
        return out
    if u.is_Pow:
        sign = _exponent_sign(u.exp, ctx)
        if sign > 0:
            return _zeros_of(u.base, ctx)
        if sign < 0:
            return []      # b**(-p) is never 0 (where it is defined)
        return [(u,)]      # b**p with p of unknown sign: 0 where b = 0 and p > 0
    if isinstance(u, (sympy.Abs,) + _ODD_MONOTONE):
        return _zeros_of(u.args[0], ctx)
    if isinstance(u, sympy.sin):
        alo, ahi = ctx.interval(u.args[0])
        if alo > -iv.PI_LO and ahi < iv.PI_LO:
            return _zeros_of(u.args[0], ctx)
    if isinstance(u, sympy.tan):
        alo, ahi = ctx.interval(u.args[0])
        if alo > -iv.PI_LO / 2 and ahi < iv.PI_LO / 2:
            return _zeros_of(u.args[0], ctx)
    if isinstance(u, (sympy.exp, sympy.cosh)):
        return []
    if u.is_Add:
        try:
            return _sum_sign(u, ctx)[1]
        except _Unknown:
            pass
    return [(u,)]


def _exponent_sign(p: sympy.Expr, ctx: _SignCtx) -> int:
    """+1 / -1 when the exponent ``p`` is positive / negative on the whole box (by its
    assumptions or its enclosure), else 0."""
    if p.is_positive:
        return 1
    if p.is_negative:
        return -1
    lo, hi = ctx.interval(p)
    return 1 if lo > 0 else (-1 if hi < 0 else 0)


def _pair_factors(factors: list, ctx: _SignCtx):
    """Pairs u**odd * g(c*u) (g odd, increasing, zero only at 0; c > 0) are >= 0 and
    vanish where u does.  Returns the other factors and the pairs' zero sets."""
    rest = list(factors)
    pairs = []
    changed = True
    while changed:
        changed = False
        for i, f in enumerate(rest):
            g_arg = None
            if isinstance(f, _ODD_MONOTONE):
                g_arg = f.args[0]
            elif isinstance(f, sympy.sin):
                alo, ahi = ctx.interval(f.args[0])
                if alo > -iv.PI_LO and ahi < iv.PI_LO:
                    g_arg = f.args[0]
            if g_arg is None:
                continue
            for j, h in enumerate(rest):
                if j == i:
                    continue
                base, k = (h.base, h.exp) if h.is_Pow else (h, sympy.S.One)
                if not (k.is_Integer and k % 2 == 1 and k > 0) or base.is_number:
                    continue
                ratio = sympy.cancel(g_arg / base)
                if ratio.is_number and ratio.is_positive:
                    pairs.append((1, _zeros_of(base, ctx)))
                    rest = [x for t, x in enumerate(rest) if t not in (i, j)]
                    changed = True
                    break
            if changed:
                break
    return rest, pairs


def _factor_sign(f: sympy.Expr, ctx: _SignCtx):
    """(sign +1/-1, zero set in DNF) of a factor on the box."""
    if f.is_number:
        val = float(f)
        if val == 0:
            raise _Unknown()
        return (1 if val > 0 else -1), []
    if f.is_Pow and f.exp.is_Integer:
        n = int(f.exp)
        if n > 0 and n % 2 == 0:
            return 1, _zeros_of(f.base, ctx)
        if n > 0:
            return _factor_sign(f.base, ctx)
        lo, hi = ctx.interval(f.base)
        if lo > 0:
            return 1, []
        if hi < 0:
            return (-1 if n % 2 else 1), []
        raise _Unknown()
    if f.is_Pow and f.exp.is_Rational:
        lo, hi = ctx.interval(f.base)
        if lo > 0:
            return 1, []
        if lo >= 0 and f.exp > 0:
            return 1, _zeros_of(f.base, ctx)
        raise _Unknown()
    if isinstance(f, sympy.Abs):
        return 1, _zeros_of(f.args[0], ctx)
    if isinstance(f, (sympy.exp, sympy.cosh)):
        return 1, []
    if f.is_Add:
        try:
            return _sum_sign(f, ctx)
        except _Unknown:
            pass
    lo, hi = ctx.interval(f)
    if lo > 0:
        return 1, []
    if hi < 0:
        return -1, []
    if lo >= 0:
        return 1, _zeros_of(f, ctx)
    if hi <= 0:
        return -1, _zeros_of(f, ctx)
    raise _Unknown()


def _term_sign(term: sympy.Expr, ctx: _SignCtx):
    """(sign, zero set) of a product."""
    rest, pairs = _pair_factors(list(sympy.Mul.make_args(term)), ctx)
    sign = 1
    zeros: list = []
    for s, z in pairs + [_factor_sign(f, ctx) for f in rest]:
        sign *= s
        zeros = zeros + [c for c in z if c not in zeros]
    return sign, zeros


def _sum_sign(e: sympy.Expr, ctx: _SignCtx):
    """(sign, zero set) of a sum whose terms all have one sign."""
    signs = [_term_sign(t, ctx) for t in sympy.Add.make_args(e)]
    s0 = signs[0][0]
    if any(s != s0 for s, _ in signs):
        raise _Unknown()
    return s0, _combine([z for _, z in signs])


def _expr_sign(e: sympy.Expr, ctx: _SignCtx):
    return _sum_sign(e, ctx) if e.is_Add else _term_sign(e, ctx)


def _sign_analysis(g: sympy.Expr, problem: ModeProblem):
    """``g <= 0`` on the box by signs of terms: (form, zero set of g in DNF, ctx) or
    None."""
    ctx = _SignCtx(problem)
    forms = [g]
    try:
        for f in (sympy.expand(g), sympy.factor_terms(g)):
            if f not in forms and _ops(f) <= 4 * _ops(g) + 20:
                forms.append(f)
    except (TypeError, ValueError, sympy.PolynomialError):
        pass
    for form in forms:
        try:
            s, zeros = _expr_sign(form, ctx)
        except (_Unknown, TypeError, ValueError):
            continue
        if s < 0:
            return form, zeros, ctx
    return None


def _affine(u: sympy.Expr, variables) -> bool:
    try:
        p = sympy.Poly(u, *variables)
    except (sympy.PolynomialError, sympy.GeneratorsNeeded):
        return False
    return p.total_degree() <= 1 and all(c.is_number for c in p.coeffs())


def _solve_piece(atoms: Sequence[sympy.Expr], problem: ModeProblem, ctx: _SignCtx):
    """The set {every atom = 0} within the box: ('empty',), ('point', values of the
    equilibrium variables and others pinned), ('set', substitution) or ('unknown',
    substitution) when non-affine atoms remain."""
    variables = list(problem.variables)
    lin = [a for a in atoms if _affine(a, variables)]
    non = [a for a in atoms if a not in lin]
    sub: dict = {}
    if lin:
        sol = sympy.linsolve(lin, variables)
        if sol == sympy.S.EmptySet or not sol:
            return ("empty",)
        sol = next(iter(sol))
        for v, s in zip(variables, sol):
            if s != v:
                sub[v] = s
        for v, s in sub.items():
            if s.is_number:
                lo, hi = problem.box[v]
                if not (lo <= float(s) <= hi):
                    return ("empty",)
    pinned = {v: s for v, s in sub.items() if s.is_number}
    for a in non:
        a2 = a.xreplace(sub) if sub else a
        if a2.is_number:
            if a2 != 0:
                return ("empty",)
            continue
        sub_box = dict(problem.box)
        for v, s in pinned.items():
            sub_box[v] = (float(s), float(s))
        lo, hi = _box_interval(a2, sub_box)
        if lo > 0 or hi < 0:
            return ("empty",)
    if set(problem.eq_vars) <= set(pinned):
        return ("point", pinned)
    return ("unknown", sub) if non else ("set", sub)


def _is_equilibrium(problem: ModeProblem, values: Mapping) -> bool:
    return all(sympy.nsimplify(values[v] - problem.x_star[v]) == 0 for v in problem.eq_vars)


def _sample_in_set(problem: ModeProblem, sub: Mapping):
    """A point of the box satisfying ``sub`` (free variables half way to their bound)."""
    point = {}
    for v in problem.variables:
        if v not in sub:
            lo, hi = problem.box[v]
            c = float(problem.x_star.get(v, (lo + hi) / 2))
            cand = c + 0.5 * (hi - c) if hi > c else c - 0.5 * (c - lo)
            point[v] = sympy.Rational(Fraction(cand).limit_denominator(10**6).numerator,
                                      Fraction(cand).limit_denominator(10**6).denominator)
    vals = []
    for v in problem.variables:
        s = sub.get(v, point.get(v))
        s = s.xreplace(point) if hasattr(s, "xreplace") else s
        if not s.is_number:
            return None
        vals.append(s)
    return vals


def _describe(conj) -> str:
    return "{" + ", ".join(f"{a} = 0" for a in conj) + "}"


def _try_sign(g: sympy.Expr, problem: ModeProblem, out: Outcome, role: str) -> None:
    res = _sign_analysis(g, problem)
    if res is None:
        out.tried.append("sign analysis: some term has no known sign on the domain")
        return
    form, zeros, ctx = res
    cert = {"form": str(form)}
    out.prove_semi("sign analysis", dict(cert, note="every term <= 0 on the domain"))
    kept = []
    for conj in zeros:
        r = _solve_piece(conj, problem, ctx)
        if r[0] == "empty":
            continue
        if r[0] == "point" and _is_equilibrium(problem, r[1]):
            continue
        kept.append((conj, r))
    out.zero_pieces = [c for c, _ in kept]
    if not kept:
        desc = ("vanishes only at the equilibrium: " + " or ".join(map(_describe, zeros))
                if zeros else "strictly negative on the domain")
        out.prove_definite("sign analysis", dict(cert, zero_set=desc))
        return
    name = "V" if role == "V" else "V-dot"
    for conj, r in kept:
        if r[0] not in ("set", "point"):
            continue
        vals = _sample_in_set(problem, r[1])
        if vals is None:
            continue
        exact = _exact_value(g, problem, vals)
        if exact is not None and exact == 0 and _away(problem, [float(x) for x in vals]):
            out.falsify_definite({str(v): float(x) for v, x in zip(problem.variables, vals)},
                                 0.0)
            out.tried.append(f"sign analysis: {name} = 0 exactly on {_describe(conj)}, not "
                             "only at the equilibrium")
            return
    out.tried.append("sign analysis: every term <= 0; zero set not shown to be the "
                     "equilibrium")
