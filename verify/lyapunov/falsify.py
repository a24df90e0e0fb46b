"""The ``falsify`` method: sampling and local search for a violation, re-evaluated until
certain.
"""
from __future__ import annotations

__all__ = []

import itertools
import math
import time
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np
import sympy

from .. import interval as iv
from .evaluation import _confirm, _exact_value, _point_dict, _star_in_box
from .tuning import LOCAL_ITERATIONS, LOCAL_SEARCHES

if TYPE_CHECKING:
    from .evaluation import Outcome
    from .problem import ModeProblem


def _try_falsify(g: sympy.Expr, problem: ModeProblem, out: Outcome, options, deadline,
                 role: str) -> None:
    try:
        prog = iv.compile_program(g, problem.variables)
    except iv.UnsupportedExpression as exc:
        out.tried.append(f"falsification: {exc}")
        return
    lo, hi = problem.lo, problem.hi
    n = len(lo)
    rng = np.random.default_rng(options.seed)
    pts = [lo + (hi - lo) * rng.random((max(1, options.samples), n))]
    if n <= 10:
        corners = np.array(list(itertools.product(*[(l, h) for l, h in zip(lo, hi)])))
        pts.append(corners)
    pts = np.concatenate(pts)
    vals = prog.numeric(pts)
    vals = np.where(np.isfinite(vals), vals, -np.inf)
    order = np.argsort(-vals)[:LOCAL_SEARCHES]
    best = float(vals[order[0]]) if len(order) else -math.inf
    cands = [pts[k] for k in order]
    if time.perf_counter() < deadline and len(cands):
        found = _local_search(prog, np.array(cands), lo, hi, rng, deadline)
        cands += list(found)
        fv = prog.numeric(found)
        if np.any(np.isfinite(fv)):
            best = max(best, float(np.nanmax(fv)))
    cands.sort(key=lambda x: -prog.numeric(np.asarray(x)[None, :])[0])
    for x in cands[:4]:
        kind, val = _confirm(problem, g, x, False)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, x), val)
            out.tried.append(f"falsification: {'V' if role == 'V' else 'V-dot'} > 0 found "
                             "by sampling and re-evaluated with mpmath")
            return
    name = "-V" if role == "V" else "V-dot"
    out.tried.append(f"falsification: {len(pts)} samples + local search, max {name} = "
                     f"{best:.3g}; no violation")


def _local_search(prog, starts: np.ndarray, lo, hi, rng, deadline: float,
                  iterations: int = LOCAL_ITERATIONS) -> np.ndarray:
    """Vectorised pattern search maximising ``prog`` from each start (within the box).

    Each step evaluates every start's axis and random neighbours at once, moves to the
    best one if it improves, and halves the step otherwise.
    """
    x = np.array(starts, dtype=float)
    k, n = x.shape
    width = np.where(hi > lo, hi - lo, 0.0)
    step = np.full(k, 0.1)
    fx = prog.numeric(x)
    fx = np.where(np.isfinite(fx), fx, -np.inf)
    dirs_axis = np.concatenate([np.eye(n), -np.eye(n)])
    for _ in range(iterations):
        if time.perf_counter() > deadline:
            break
        rand = rng.normal(size=(2 * n, n))
        rand /= np.linalg.norm(rand, axis=1, keepdims=True)
        dirs = np.concatenate([dirs_axis, rand])            # (m, n)
        m = len(dirs)
        cand = x[:, None, :] + step[:, None, None] * dirs[None, :, :] * width
        cand = np.clip(cand, lo, hi).reshape(k * m, n)
        fc = prog.numeric(cand).reshape(k, m)
        fc = np.where(np.isfinite(fc), fc, -np.inf)
        j = np.argmax(fc, axis=1)
        better = fc[np.arange(k), j] > fx
        x = np.where(better[:, None], cand.reshape(k, m, n)[np.arange(k), j], x)
        fx = np.where(better, fc[np.arange(k), j], fx)
        step = np.where(better, step, step / 2)
        if np.all(step < 1e-9):
            break
    return x


def _ignored_variables(g: sympy.Expr, problem: ModeProblem) -> list[sympy.Symbol]:
    """Equilibrium variables (with a proper interval) that ``g`` does not depend on."""
    return [x for x in problem.eq_vars
            if not g.has(x) and problem.box[x][0] < problem.box[x][1]]


def _refute_definite_along(g: sympy.Expr, problem: ModeProblem, ignored, out: Outcome,
                           role: str) -> None:
    """g does not see ``ignored``: g(x* + s e_y) = g(x*), so g < 0 away from x* fails
    where g(x*) = 0 (exactly) -- recorded as a definite counterexample."""
    y = ignored[0]
    if not _star_in_box(problem):
        return              # the line through x* is not in the domain
    lo, hi = problem.box[y]
    c = float(problem.x_star[y])
    far = hi if hi - c >= c - lo else lo
    values = []
    for x in problem.variables:
        if x == y:
            values.append(sympy.Rational(Fraction((c + far) / 2)))
        elif x in problem.x_star:
            values.append(problem.x_star[x])
        else:
            a, b = problem.box[x]
            values.append(sympy.Rational(Fraction((a + b) / 2)))
    exact = _exact_value(g, problem, values)
    name = "V" if role == "V" else "V-dot"
    if exact is not None and exact >= 0:
        out.falsify_definite({str(x): float(v) for x, v in zip(problem.variables, values)},
                             float(exact))
        out.tried.append(f"{name} does not depend on {y}: it vanishes on the line through "
                         f"x* along {y}, not only at the equilibrium")
    else:
        out.tried.append(f"{name} does not depend on {', '.join(map(str, ignored))}: not "
                         "definite in it unless it is negative at x*")
