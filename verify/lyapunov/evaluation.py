"""Values whose sign is certain, counterexamples re-evaluated, and what the provers found
(:class:`Outcome`).
"""
from __future__ import annotations

__all__ = ['Outcome', 'evaluate_exact', 'certain_value']

import itertools
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence, TYPE_CHECKING

import mpmath
import numpy as np
import sympy

from .. import interval as iv
from .simplify import _identically_zero, _rationalize
from .tuning import CERTAIN_DPS, CERTAIN_RTOL, CONFIRM_DPS, INVERSE_SAMPLES, REALIZE_TOL

if TYPE_CHECKING:
    from .problem import ModeProblem


@dataclass
class Outcome:
    """What the provers found for ``g <= 0`` / ``g < 0`` away from the equilibrium."""

    semi: str = "unknown"       # proved | falsified | unknown
    definite: str = "unknown"
    method_semi: str = ""
    method_definite: str = ""
    cert_semi: dict = field(default_factory=dict)
    cert_definite: dict = field(default_factory=dict)
    ce_semi: dict | None = None      # g > 0 there
    ce_definite: dict | None = None  # g >= 0 there, away from the equilibrium
    value_semi: float | None = None
    value_definite: float | None = None
    tried: list[str] = field(default_factory=list)
    zero_pieces: list | None = None

    def prove_semi(self, method, cert):
        if self.semi != "proved":
            self.semi, self.method_semi, self.cert_semi = "proved", method, cert

    def prove_definite(self, method, cert):
        self.definite, self.method_definite, self.cert_definite = "proved", method, cert
        self.prove_semi(method, cert)

    def falsify_semi(self, point, value):
        self.semi, self.ce_semi, self.value_semi = "falsified", point, value
        self.falsify_definite(point, value)

    def falsify_definite(self, point, value):
        if self.definite != "falsified":
            self.definite, self.ce_definite, self.value_definite = "falsified", point, value

    @property
    def done(self) -> bool:
        return self.definite != "unknown" and self.semi != "unknown"


def evaluate_exact(expr: sympy.Expr, variables: Sequence[sympy.Symbol], point: Sequence,
                   dps: int = CONFIRM_DPS):
    """The value of ``expr`` at ``point`` (floats taken exactly) with mpmath."""
    prog = iv.compile_program(expr, variables)
    return prog.mp(point, dps)


def certain_value(prog: iv.Program, point: Sequence[float]):
    """The value of ``prog`` at ``point`` (floats taken exactly) when its sign is
    certain, else None.

    Certain means: the outward-rounded float enclosure at the point excludes 0, or
    mpmath at a precision ladder (:data:`CERTAIN_DPS`) gives two consecutive values of
    one sign agreeing to :data:`CERTAIN_RTOL` (so that catastrophic cancellation, as in
    wrap(10**300 x) at 50 digits, is never taken for a value).  Exact zeros come back as
    0 only when two precisions both give exactly 0.

    Returns
    -------
    mpmath.mpf or None
    """
    x = [float(t) for t in point]
    pt = np.array([x])
    with np.errstate(all="ignore"):
        try:
            lo, hi = prog.interval(pt, pt)
            lo, hi = float(lo[0]), float(hi[0])
        except (iv.UnsupportedExpression, TypeError, ValueError):
            lo, hi = -math.inf, math.inf
    prev = None
    for dps in CERTAIN_DPS:
        val = prog.mp(x, dps)
        if val is None or not mpmath.isfinite(val):
            prev = None
            continue
        if (lo > 0 or hi < 0) and lo <= val <= hi:
            return val
        if prev is not None:
            if val == 0 and prev == 0:
                return val
            if val != 0 and prev != 0 and (val > 0) == (prev > 0) and \
                    abs(val - prev) <= CERTAIN_RTOL * abs(val):
                return val
        prev = val
    return None


def _point_dict(problem: ModeProblem, x) -> dict[str, float]:
    return {str(v): float(val) for v, val in zip(problem.variables, x)}


def _confirm(problem: ModeProblem, g: sympy.Expr, x, definite: bool):
    """Re-evaluate a candidate exactly: (kind, value) with kind 'semi' (g > 0),
    'definite' (g >= 0 away from the equilibrium) or None."""
    x = [float(t) for t in x]
    lo, hi = problem.lo, problem.hi
    if any(not (l <= t <= h) for t, l, h in zip(x, lo, hi)):
        return None, None
    try:
        val = certain_value(iv.compile_program(g, problem.variables), x)
    except iv.UnsupportedExpression:
        return None, None
    if val is None:
        return None, None
    if val > 0:
        return "semi", float(val)
    if definite and val >= 0 and _away(problem, x):
        exact = _exact_value(g, problem, x)
        if exact is not None and exact >= 0:
            return "definite", float(val)
    return None, float(val)


def _exact_value(g, problem, x):
    """The exact value at a point (floats taken exactly) if it is a rational number or
    sympy proves it zero; else None."""
    subs = {v: t if isinstance(t, sympy.Basic) else sympy.Rational(t)
            for v, t in zip(problem.variables, x)}
    try:
        val = g.xreplace(subs)
        if val.is_Number:
            return val
        if val.is_zero:
            return sympy.S.Zero
    except (TypeError, ValueError):
        return None
    return None


def _away(problem: ModeProblem, x) -> bool:
    if not problem.eq_vars:
        return False
    for v, t in zip(problem.variables, x):
        if v in problem.x_star and float(t) != float(problem.x_star[v]):
            return True
    return False


def _value_at_equilibrium(v: sympy.Expr, problem: ModeProblem):
    """V at the equilibrium, for every value of the free variables (t, registers with a
    domain, ``free`` coordinates): ("zero",), ("nonzero", point, value) with a point of
    the domain where V(x*) != 0 for certain, or ("unknown", why)."""
    v0 = v.xreplace(problem.x_star)
    if v0.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        return ("unknown", "V is undefined at x*")
    if v0 == 0 or _identically_zero(v0):
        return ("zero",)
    free = [x for x in problem.variables if x not in problem.x_star]
    try:
        prog = iv.compile_program(v0, free)
    except iv.UnsupportedExpression as exc:
        return ("unknown", str(exc))
    lo = np.array([problem.box[x][0] for x in free])
    hi = np.array([problem.box[x][1] for x in free])
    rng = np.random.default_rng(0)
    points = [(lo + hi) / 2]
    if free and len(free) <= 4:
        points += [np.array(c) for c in itertools.product(*zip(lo, hi))]
    points += list(lo + (hi - lo) * rng.random((INVERSE_SAMPLES, len(free))))
    for p in points:
        val = certain_value(prog, p)
        if val is not None and val != 0:
            full = dict(zip(free, p))
            point = {str(x): float(problem.x_star[x]) if x in problem.x_star
                     else float(full[x]) for x in problem.variables}
            return ("nonzero", point, float(val))
    return ("unknown", f"V(x*) = {v0} is not certainly 0 nor certainly non-zero")


def _counterexample_does_not_count(problem: ModeProblem, ce: Mapping[str, float]):
    """Why a point where V or V-dot violates its inequality is no counterexample for
    the automaton, or None: it must be a state of the mode (error coordinates shown to
    be coordinates, and closing, so that the point is a state and not a pairing of
    coordinates with free original variables no state has) inside its invariant."""
    if any(not (problem.box[x][0] <= ce[str(x)] <= problem.box[x][1])
           for x in problem.variables):
        return "it lies outside the domain"
    if not problem.coordinates_valid:
        return "the error coordinates are not shown to be a change of coordinates"
    if problem.coordinates is not None and not problem.closes:
        why = _not_a_state(problem, ce)
        if why:
            return why
    if problem.invariant is None or problem.invariant is sympy.true:
        return None
    inv = problem.invariant
    missing = inv.free_symbols - set(problem.variables)
    if missing:
        return ("the invariant depends on " + ", ".join(sorted(map(str, missing)))
                + ", which the point does not give")
    with np.errstate(all="ignore"):
        inside = _cond_state(inv, {}, {x: (ce[str(x)], ce[str(x)]) for x in problem.variables})
    if inside is True:
        return None
    return "it is not certainly inside the mode's invariant"


def _cond_state(cond, consts, box):
    """True / False if a condition is decided on the whole box, else None."""
    try:
        c = _rationalize(cond.xreplace(consts))
        vars_ = sorted(c.free_symbols, key=str)
        if any(v not in box for v in vars_):
            return None
        prog = iv.Program(iv.normalize_functions(c), vars_)
        lo = np.array([[box[v][0] for v in vars_]])
        hi = np.array([[box[v][1] for v in vars_]])
        vals = [None] * len(prog.ops)
        for k, op in enumerate(prog.ops):
            vals[k] = prog._interval_op(op, vals, lo, hi, 1)
        may_t, may_f = vals[prog.root]
        may_t, may_f = bool(np.all(may_t)), bool(np.all(may_f))
        if may_t and not may_f:
            return True
        if may_f and not may_t:
            return False
    except (iv.UnsupportedExpression, TypeError, ValueError):
        return None
    return None


def _star_in_box(problem: ModeProblem) -> bool:
    """Whether the equilibrium lies in the domain box."""
    return all(problem.box[x][0] <= float(problem.x_star[x]) <= problem.box[x][1]
               for x in problem.eq_vars)


def _not_a_state(problem: ModeProblem, ce: Mapping[str, float]) -> str | None:
    """With error dynamics that do not close, a point pairs error coordinates z with
    kept state variables: it is a state only if the state x rebuilt from it (inverse,
    or z_i = x_i) gives back z = phi(x).  Why not, or None."""
    realize = problem.realize
    pairs = ("the error dynamics do not close, and the point pairs error coordinates "
             "with original variables in a way no state is shown to have")
    if realize is None:
        return pairs
    point = {x: ce[str(x)] for x in problem.variables}
    state = {}
    for x, e in realize["state"].items():
        if e == x and x not in point:
            return pairs                    # a state variable with no value
        try:
            prog = iv.compile_program(e, list(point))
        except iv.UnsupportedExpression:
            return pairs
        val = certain_value(prog, [point[v] for v in point])
        if val is None and e not in point:
            return pairs
        state[x] = float(val) if val is not None else point[e]
    for zi, p in realize["phi"].items():
        try:
            prog = iv.compile_program(p, list(state))
        except iv.UnsupportedExpression:
            return pairs
        val = certain_value(prog, [state[v] for v in state])
        if val is None or abs(float(val) - point[zi]) > REALIZE_TOL * (1 + abs(point[zi])):
            return pairs
    return None


def _certain_float(expr: sympy.Expr, problem: ModeProblem, point) -> float | None:
    """``expr`` at a point when its value is certain (see :func:`certain_value`)."""
    try:
        val = certain_value(iv.compile_program(expr, problem.variables), point)
    except iv.UnsupportedExpression:
        return None
    return float(val) if val is not None else None
