"""LaSalle's invariance principle on the zero set of V-dot."""
from __future__ import annotations

__all__ = []

import time
from typing import TYPE_CHECKING

import sympy

from .problem import _box_interval
from .sign import _SignCtx, _describe, _is_equilibrium, _sign_analysis, _solve_piece, _zeros_of
from .simplify import _ops, _simplify, lie_derivative
from .tuning import FU_MAX_OPS, MAX_PIECES

if TYPE_CHECKING:
    from .evaluation import Outcome
    from .problem import ModeProblem


def _lasalle(problem: ModeProblem, out: Outcome, deadline: float) -> str:
    """Largest invariant set in {V-dot = 0}: shown to be the equilibrium, or not.

    Each piece {u_1 = ... = u_k = 0} of the zero set (from the sign analysis) is
    refined by the conditions d/dt u_i = 0 that a trajectory staying in it must meet,
    until it is empty, the equilibrium, a point that is not an equilibrium of the flow,
    or nothing new follows (not shown).
    """
    pieces = out.zero_pieces
    if pieces is None:
        res = _sign_analysis(problem.vdot, problem)
        if res is None:
            return "not shown: {V-dot = 0} could not be described"
        pieces = res[1]
    ctx = _SignCtx(problem)
    steps: list[str] = []
    work = [tuple(p) for p in pieces]
    budget = MAX_PIECES
    while work:
        budget -= 1
        if budget < 0:
            return "not shown: too many pieces"
        if time.perf_counter() > deadline:
            return "not shown: time budget exhausted"
        atoms = tuple(work.pop())
        for _ in range(len(problem.variables) + 2):
            r = _solve_piece(atoms, problem, ctx)
            if r[0] == "empty":
                break
            if r[0] == "point":
                if _is_equilibrium(problem, r[1]):
                    break
                rates_at = [problem.rates.get(v, sympy.S.Zero).xreplace(r[1])
                            for v in problem.variables]
                if any(_nonzero(e, problem, r[1]) for e in rates_at):
                    break   # a point that is not an equilibrium is not invariant
                return ("not shown: {V-dot = 0} contains another equilibrium "
                        + ", ".join(f"{k} = {v}" for k, v in r[1].items()))
            sub = r[1]
            added: list = []
            split = None
            dead = False
            for a in atoms:
                h = lie_derivative(a, problem.rates)
                if sub:
                    h = h.xreplace(sub)
                h = _simplify(h, thorough=_ops(h) <= FU_MAX_OPS)
                if h == 0:
                    continue
                z = _zeros_of(h, ctx)
                if () in z:
                    continue         # d/dt u may vanish on the whole piece
                if not z:
                    dead = True      # d/dt u != 0 on the piece: nothing stays in it
                    steps.append(f"on {_describe(atoms)}: d/dt({a}) = {h} != 0")
                    break
                if len(z) == 1:
                    fresh = [c for c in z[0] if c not in atoms and c not in added]
                    if fresh:
                        added += fresh
                        steps.append(f"on {_describe(atoms)}: d/dt({a}) = {h}")
                elif split is None:
                    split = z
            if dead:
                break
            if not added and split is not None:
                for conj in split:
                    work.append(atoms + tuple(c for c in conj if c not in atoms))
                break
            if not added:
                return (f"not shown: {{V-dot = 0}} contains {_describe(atoms)}, which may "
                        "hold an invariant set other than the equilibrium")
            atoms = atoms + tuple(added)
        else:
            return "not shown: iteration limit"
    zero = " or ".join(map(_describe, pieces)) if pieces else "the equilibrium"
    reason = "; ".join(steps[:4]) if steps else "no trajectory stays in it"
    return (f"shown: {{V-dot = 0}} = {zero}; {reason}; so the largest invariant set in "
            "it is the equilibrium")


def _nonzero(e: sympy.Expr, problem: ModeProblem, at) -> bool:
    if e.is_number:
        return e != 0
    box = dict(problem.box)
    for v, s in at.items():
        box[v] = (float(s), float(s))
    lo, hi = _box_interval(e, box)
    return lo > 0 or hi < 0
