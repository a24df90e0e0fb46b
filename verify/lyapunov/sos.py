"""The ``sos`` method: sum-of-squares certificates re-checked exactly."""
from __future__ import annotations

__all__ = []

import math
from typing import TYPE_CHECKING

from .. import synthesis as syn
from .quadratic import _shifted

if TYPE_CHECKING:
    import sympy

    from .evaluation import Outcome
    from .problem import ModeProblem


def _try_sos(g: sympy.Expr, problem: ModeProblem, out: Outcome, definite: bool,
             deadline: float) -> None:
    gs = _shifted(problem, g)
    if gs is None:
        return
    gs = -gs
    angles = []
    for v in problem.variables:
        lo, hi = problem.box[v]
        if problem.x_star[v] == 0 and lo > -2 * math.pi and hi < 2 * math.pi:
            angles.append(v)
    box = {v: (problem.box[v][0] - float(problem.x_star[v]),
               problem.box[v][1] - float(problem.x_star[v])) for v in problem.variables}
    try:
        cert = syn.sos_certificate(gs, problem.variables, box=box, positive=definite,
                                   deadline=deadline, angles=angles)
    except Exception as exc:  # solver trouble never decides anything
        out.tried.append(f"SOS: solver error {type(exc).__name__}")
        return
    if cert is None:
        out.tried.append("SOS: no certificate (not polynomial, too large, or infeasible)")
        return
    summary = cert.summary()
    if cert.positive:
        out.prove_definite("SOS certificate (cvxpy + Clarabel, exact re-check)", summary)
    else:
        out.prove_semi("SOS certificate (cvxpy + Clarabel, exact re-check)", summary)
        out.tried.append("SOS: only -V-dot >= 0 certified")
