"""The ``interval`` method: rigorous branch-and-bound, mean-value forms only where
differentiable, a Hessian closure at x*.
"""
from __future__ import annotations

__all__ = ['BranchAndBound', 'SmoothnessTest']

import math
import time
from dataclasses import dataclass
from typing import Sequence, TYPE_CHECKING

import numpy as np
import sympy

from .. import interval as iv
from .evaluation import _confirm, _point_dict, _star_in_box
from .problem import _resolve_on_box
from .simplify import _is_zero, _ops
from .tuning import BATCH, LOCAL_RADII, NORMAL_FORM_MAX_OPS, WRAP_MARGIN

if TYPE_CHECKING:
    from .evaluation import Outcome
    from .options import LyapunovOptions
    from .problem import ModeProblem


def _smooth(expr: sympy.Expr, box) -> sympy.Expr | None:
    e = _resolve_on_box(expr, {}, box, None)
    if e.has(sympy.Piecewise) or any(iv.is_wrap(a) for a in e.atoms(sympy.Function)) \
            or e.has(sympy.sign) or e.has(sympy.Heaviside):
        return None
    return e


def _local_closure(g: sympy.Expr, problem: ModeProblem):
    """A box around the equilibrium on which g < 0 except at the equilibrium, proved by
    g(x*) = 0, grad g(x*) = 0 and the interval Hessian (in the equilibrium variables)
    negative definite on the box (Rohn's test).  Returns (radii, certificate) or None."""
    eqv = problem.eq_vars
    if not eqv or not _star_in_box(problem):
        return None         # a Taylor argument at x* needs x* in the box
    star = {v: problem.x_star[v] for v in eqv}
    at = g.xreplace(star)
    if not (at == 0 or _is_zero(at)):
        return None
    grads = [sympy.diff(g, v) for v in eqv]
    for d in grads:
        if not _is_zero(d.xreplace(star)):
            return None
    n = len(eqv)
    hess = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            hess[i][j] = sympy.diff(grads[i], eqv[j])
    lo_all, hi_all = problem.lo, problem.hi
    idx = [problem.variables.index(v) for v in eqv]
    smooth = SmoothnessTest(g, problem.variables)
    for frac in LOCAL_RADII:
        lo, hi = lo_all.copy(), hi_all.copy()
        radii = {}
        for k, v in zip(idx, eqv):
            c = float(star[v])
            r = frac * max(hi_all[k] - c, c - lo_all[k])
            lo[k], hi[k] = max(lo_all[k], c - r), min(hi_all[k], c + r)
            radii[v] = r
        sub_box = {v: (lo[k], hi[k]) for k, v in enumerate(problem.variables)}
        if not smooth.mask(lo[None, :], hi[None, :])[0]:
            continue        # a Taylor argument needs g twice differentiable there
        mats_lo = np.zeros((n, n))
        mats_hi = np.zeros((n, n))
        ok = True
        for i in range(n):
            for j in range(i, n):
                h = _smooth(hess[i][j], sub_box)
                if h is None:
                    return None
                try:
                    prog = iv.compile_program(h, problem.variables)
                except iv.UnsupportedExpression:
                    return None
                l, u = prog.interval(lo[None, :], hi[None, :])
                if not (np.isfinite(l[0]) and np.isfinite(u[0])):
                    ok = False
                    break
                mats_lo[i, j] = mats_lo[j, i] = l[0]
                mats_hi[i, j] = mats_hi[j, i] = u[0]
            if not ok:
                break
        if not ok:
            continue
        if _rohn_negative_definite(mats_lo, mats_hi):
            return sub_box, {"local_box": {str(v): [float(sub_box[v][0]), float(sub_box[v][1])]
                                           for v in eqv},
                             "local": "g(x*) = 0, grad g(x*) = 0, interval Hessian negative "
                                      "definite on the local box (Rohn's test)"}
    return None


def _rohn_negative_definite(lo: np.ndarray, hi: np.ndarray) -> bool:
    """Every symmetric matrix in [lo, hi] negative definite (sufficient test).

    -[H] = [C - R, C + R] is positive definite if lambda_min(C) > rho(R); the radius
    is rounded up and the eigenvalue error of eigvalsh bounded by n*eps*||C||_F*16.
    """
    c = -(lo + hi) / 2
    r = np.maximum(iv.round_up(-lo - c), iv.round_up(c + hi))
    r = np.maximum(r, 0.0)
    n = len(c)
    lam = float(np.linalg.eigvalsh(c).min())
    err = 16 * n * np.finfo(float).eps * float(np.linalg.norm(c))
    rho = float(iv.round_up(np.max(np.sum(r, axis=1)), 2))
    return lam - err > rho


@dataclass
class BranchAndBound:
    proved: bool
    boxes: int
    fraction: float
    reason: str
    candidates: list
    local: dict | None = None


def _branch_and_bound(g: sympy.Expr, problem: ModeProblem, strict: bool, local_box,
                      max_boxes: int, deadline: float) -> BranchAndBound:
    """Prove g < 0 (``strict``: except inside ``local_box``) or g <= 0 on the box."""
    variables = problem.variables
    prog = iv.compile_program(g, variables)
    grads = None
    smooth = SmoothnessTest(g, variables)
    if not smooth.never:
        try:
            grads = [iv.compile_program(sympy.diff(g, v), variables) for v in variables]
        except iv.UnsupportedExpression:
            grads = None
    lo0, hi0 = problem.lo, problem.hi
    width0 = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    if local_box is not None:
        llo = np.array([local_box[v][0] for v in variables])
        lhi = np.array([local_box[v][1] for v in variables])
    queue_lo = [lo0[None, :]]
    queue_hi = [hi0[None, :]]
    pending = 1
    boxes = 0
    proved_vol = 0.0
    candidates = []
    flat = hi0 == lo0
    while pending:
        if boxes >= max_boxes:
            return BranchAndBound(False, boxes, proved_vol, f"box budget ({max_boxes}) exhausted",
                       candidates)
        if time.perf_counter() > deadline:
            return BranchAndBound(False, boxes, proved_vol, "time budget exhausted", candidates)
        lo = np.concatenate(queue_lo)
        hi = np.concatenate(queue_hi)
        take = min(BATCH, len(lo))
        cur_lo, cur_hi = lo[-take:], hi[-take:]
        rest_lo, rest_hi = lo[:-take], hi[:-take]
        boxes += take
        with np.errstate(all="ignore"):
            elo, ehi = prog.interval(cur_lo, cur_hi)
            if grads is not None:
                # the mean-value form only where g is differentiable on the box
                mlo, mhi = _mean_value(prog, grads, cur_lo, cur_hi)
                use = smooth.mask(cur_lo, cur_hi) & np.isfinite(mlo) & np.isfinite(mhi)
                elo = np.where(use, np.maximum(elo, mlo), elo)
                ehi = np.where(use, np.minimum(ehi, mhi), ehi)
        ok = ehi < 0 if strict else ehi <= 0
        if local_box is not None:
            inside = np.all((cur_lo >= llo) & (cur_hi <= lhi), axis=1)
            ok = ok | inside
        bad = elo > 0
        vol = np.prod(np.where(flat, 1.0, (cur_hi - cur_lo) / width0), axis=1)
        proved_vol += float(np.sum(vol[ok]))
        if np.any(bad):
            idx = np.nonzero(bad)[0][:4]
            for k in idx:
                candidates.append((cur_lo[k] + cur_hi[k]) / 2)
            return BranchAndBound(False, boxes, proved_vol, "a box where g > 0 everywhere",
                       candidates)
        todo = ~ok
        t_lo, t_hi = cur_lo[todo], cur_hi[todo]
        if len(t_lo):
            mids = (t_lo + t_hi) / 2
            vals = prog.numeric(mids)
            pos = np.nonzero(vals > 0)[0]
            for k in pos[:4]:
                candidates.append(mids[k])
            if len(candidates) > 8:
                return BranchAndBound(False, boxes, proved_vol, "points with g > 0 found", candidates)
            rel = (t_hi - t_lo) / width0
            rel[:, flat] = -1
            if np.min(np.max(rel, axis=1)) < 1e-12:
                return BranchAndBound(False, boxes, proved_vol, "boxes too small (g = 0 away from the "
                           "local box?)", candidates)
            dim = np.argmax(rel, axis=1)
            rows = np.arange(len(t_lo))
            mid = (t_lo[rows, dim] + t_hi[rows, dim]) / 2
            a_hi = t_hi.copy()
            a_hi[rows, dim] = mid
            b_lo = t_lo.copy()
            b_lo[rows, dim] = mid
            queue_lo = [rest_lo, t_lo, b_lo]
            queue_hi = [rest_hi, a_hi, t_hi]
        else:
            queue_lo, queue_hi = [rest_lo], [rest_hi]
        pending = sum(len(q) for q in queue_lo)
    return BranchAndBound(True, boxes, 1.0, "every box proved", candidates)


class SmoothnessTest:
    """Where an expression is differentiable: the boxes on which none of its
    non-smooth sub-expressions (abs, sign, min/max, wrap and atan2 at their jumps,
    fractional powers, log, acos/asin/atanh at the edge of their domain) is at a
    point where it is not smooth.  Mean-value and Taylor enclosures are valid only on
    such boxes.

    Parameters
    ----------
    expr : sympy.Expr
    variables : sequence of sympy.Symbol, the box columns' order
    """

    def __init__(self, expr: sympy.Expr, variables: Sequence[sympy.Symbol]):
        self.never = expr.has(sympy.Piecewise)
        self.tests: list[tuple[str, iv.Program, iv.Program | None]] = []
        seen = set()
        for node in sympy.preorder_traversal(expr) if _ops(expr) <= NORMAL_FORM_MAX_OPS \
                else ():
            test = self._test(node)
            if test is None or test in seen:
                continue
            seen.add(test)
            kind, a, b = test
            try:
                self.tests.append((kind, iv.compile_program(a, variables),
                                   iv.compile_program(b, variables) if b is not None
                                   else None))
            except iv.UnsupportedExpression:
                self.never = True
        if _ops(expr) > NORMAL_FORM_MAX_OPS:
            self.never = True

    @staticmethod
    def _test(node):
        if isinstance(node, (sympy.Abs, sympy.sign, sympy.Heaviside)):
            return ("nonzero", node.args[0], None)
        if isinstance(node, (sympy.Min, sympy.Max)):
            a, *rest = node.args
            if len(rest) == 1:
                return ("nonzero", a - rest[0], None)
            return ("never", sympy.S.Zero, None)
        if iv.is_wrap(node):
            return ("wrap", node.args[0], None)
        if isinstance(node, sympy.atan2):
            return ("atan2", node.args[0], node.args[1])
        if isinstance(node, sympy.log):
            return ("positive", node.args[0], None)
        if isinstance(node, (sympy.asin, sympy.acos, sympy.atanh)):
            return ("unit", node.args[0], None)
        if node.is_Pow and not node.exp.is_Integer:
            return ("positive", node.base, None)
        if node.is_Pow and node.exp.is_negative:
            return ("nonzero", node.base, None)
        if node.is_Function and type(node).__name__ in ("floor", "ceiling", "frac"):
            return ("never", sympy.S.Zero, None)
        return None

    def mask(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(N,) bool: the expression is differentiable on box k (lo, hi: (N, n))."""
        ok = np.full(len(lo), not self.never)
        if self.never:
            return ok
        with np.errstate(all="ignore"):
            for kind, a, b in self.tests:
                if kind == "never":
                    return np.zeros(len(lo), bool)
                alo, ahi = a.interval(lo, hi)
                if kind == "nonzero":
                    ok &= (alo > 0) | (ahi < 0)
                elif kind == "positive":
                    ok &= alo > 0
                elif kind == "unit":
                    ok &= (alo > -1) & (ahi < 1)
                elif kind == "wrap":
                    # jumps at odd multiples of pi: smooth when [alo, ahi] lies inside
                    # one branch ((2n - 1) pi, (2n + 1) pi), with a margin
                    na = np.floor((alo / math.pi + 1) / 2 - WRAP_MARGIN)
                    nb = np.floor((ahi / math.pi + 1) / 2 + WRAP_MARGIN)
                    ok &= (na == nb) & (np.abs(alo) < 1e9) & (np.abs(ahi) < 1e9)
                elif kind == "atan2":
                    xlo, xhi = b.interval(lo, hi)
                    ok &= (xlo > 0) | (alo > 0) | (ahi < 0)
        return ok


def _mean_value(prog, grads, lo, hi):
    """Mean-value form: g(c) + sum_i g_i(X) (X_i - c_i), rigorous."""
    c = (lo + hi) / 2
    flo, fhi = prog.interval(c, c)
    acc = (flo, fhi)
    for i, gp in enumerate(grads):
        glo, ghi = gp.interval(lo, hi)
        dlo = iv.round_down(lo[:, i] - c[:, i])
        dhi = iv.round_up(hi[:, i] - c[:, i])
        dlo = np.minimum(dlo, 0.0)
        dhi = np.maximum(dhi, 0.0)
        acc = iv.add_intervals(acc, iv.mul_intervals((glo, ghi), (dlo, dhi)))
    return acc


def _try_interval(g: sympy.Expr, problem: ModeProblem, out: Outcome, role: str,
                  options: LyapunovOptions, deadline: float) -> None:
    """Branch-and-bound for g < 0 away from the equilibrium (with the local box closed
    by the Hessian) or, failing a local argument, for g <= 0."""
    want_definite = out.definite == "unknown"
    try:
        local = _local_closure(g, problem)
    except (iv.UnsupportedExpression, TypeError, ValueError):
        local = None
    strict = want_definite and local is not None
    if want_definite and local is None:
        out.tried.append("interval: no local argument at the equilibrium (g(x*) != 0, "
                         "grad g(x*) != 0, or Hessian not negative definite)")
        if out.semi != "unknown":
            return
    try:
        bb = _branch_and_bound(g, problem, strict, local[0] if local else None,
                               options.max_boxes, deadline)
    except iv.UnsupportedExpression as exc:
        out.tried.append(f"interval: {exc}")
        return
    cert = {"boxes": bb.boxes, "rounding": "outward (numpy.nextafter)"}
    if local:
        cert.update(local[1])
    if bb.proved:
        if strict:
            out.prove_definite("interval branch-and-bound", cert)
        else:
            out.prove_semi("interval branch-and-bound", cert)
        return
    out.tried.append(f"interval branch-and-bound ({'g < 0' if strict else 'g <= 0'}): "
                     f"{bb.reason} after {bb.boxes} boxes, {100 * bb.fraction:.4g}% of the "
                     "domain (by volume) proved")
    for pt in bb.candidates:
        kind, val = _confirm(problem, g, pt, want_definite)
        if kind == "semi":
            out.falsify_semi(_point_dict(problem, pt), val)
            return
        if kind == "definite":
            out.falsify_definite(_point_dict(problem, pt), val)
