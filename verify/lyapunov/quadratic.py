"""The ``quadratic`` method: an exact quadratic-form (LMI) test."""
from __future__ import annotations

__all__ = []

import math
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np
import sympy

from .. import synthesis as syn
from .evaluation import _confirm, _exact_value, _point_dict

if TYPE_CHECKING:
    from .evaluation import Outcome
    from .problem import ModeProblem


def _shifted(problem: ModeProblem, g: sympy.Expr):
    """g in u = x - x* (only when every variable is an equilibrium variable)."""
    if problem.free_vars:
        return None
    return sympy.expand(g.xreplace({v: v + problem.x_star[v] for v in problem.eq_vars}))


def _try_quadratic(g: sympy.Expr, problem: ModeProblem, out: Outcome, role: str) -> None:
    gs = _shifted(problem, g)
    if gs is None:
        return
    m = syn.quadratic_form_matrix(gs, problem.variables)
    if m is None:
        out.tried.append("quadratic form: not a quadratic form of x - x*")
        return
    neg = [[-x for x in row] for row in m]
    if syn.is_positive_definite(neg):
        out.prove_definite("quadratic form (LMI, exact)",
                           {"matrix": [[float(x) for x in row] for row in m],
                            "test": "-M positive definite: LDL^T pivots > 0 (exact)"})
        return
    # an eigenvector with the largest eigenvalue, rationalised and put in the box
    mf = np.array([[float(x) for x in row] for row in m])
    w, vecs = np.linalg.eigh(mf)
    vec = vecs[:, -1]
    pt = _scaled_into_box(problem, vec)
    if syn.is_positive_semidefinite(neg):
        out.prove_semi("quadratic form (LMI, exact)",
                       {"matrix": mf.tolist(), "test": "-M positive semidefinite (exact)"})
        null = _null_vector(neg)
        if null is not None:
            pt = _scaled_into_box(problem, null)
            if pt is not None:
                val = _exact_value(g, problem, pt)
                if val is not None and val == 0:
                    out.falsify_definite(_point_dict(problem, pt), 0.0)
                    out.tried.append("quadratic form: singular; V-dot = 0 on its null space"
                                     if role != "V" else "quadratic form: singular")
        return
    if pt is not None:
        kind, val = _confirm(problem, g, pt, True)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, pt), val)
            out.tried.append(f"quadratic form: indefinite (eigenvalue {w[-1]:.4g})")


def _scaled_into_box(problem: ModeProblem, vec) -> list[float] | None:
    vec = np.asarray(vec, dtype=float)
    if not np.any(vec):
        return None
    star = np.array([float(problem.x_star[v]) for v in problem.variables])
    lo, hi = problem.lo, problem.hi
    t = math.inf
    for k in range(len(vec)):
        if vec[k] > 0:
            t = min(t, (hi[k] - star[k]) / vec[k])
        elif vec[k] < 0:
            t = min(t, (lo[k] - star[k]) / vec[k])
    if not (t > 0 and math.isfinite(t)):
        return None
    pt = star + 0.5 * t * vec
    pt = [float(Fraction(x).limit_denominator(10**6)) for x in pt]
    if any(not (l <= x <= h) for x, l, h in zip(pt, lo, hi)):
        return None
    return pt


def _null_vector(m):
    mm = sympy.Matrix([[sympy.Rational(x.numerator, x.denominator) for x in row] for row in m])
    ns = mm.nullspace()
    if not ns:
        return None
    return [float(x) for x in ns[0]]
