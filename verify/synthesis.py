"""Lyapunov certificates by convex optimisation (cvxpy + Clarabel), re-verified exactly.

* :func:`quadratic_form_matrix`, :func:`is_positive_definite`, ... : exact rational
  linear algebra (LDL^T with :class:`fractions.Fraction`), used to re-check every
  certificate a solver returns: a float answer only counts after its rational rounding
  passes an exact test.
* :func:`sos_certificate`: a sum-of-squares proof that a polynomial (or a polynomial
  in ``sin``/``cos`` of some variables, with c^2 + s^2 = 1) is non-negative, or at least
  ``eps * |u|^2``, on a box (Positivstellensatz multipliers for the box sides).
* :func:`quadratic_lyapunov`: V = x^T P x for a linear mode x' = A x.
* :func:`sos_lyapunov`: a polynomial V for a polynomial mode (SOS program).
* :func:`common_quadratic_lyapunov`: one P for several linear modes (arbitrary
  switching), or the dual certificate R_i >= 0 with sum(A_i R_i + R_i A_i^T) >= 0 that
  proves no such P exists.
* :func:`multiple_quadratic_lyapunov`: one P_i per linear mode with the S-procedure for
  the mode regions (outgoing guards and invariants) and the switching surfaces
  (state-dependent switching): V_i decreases in its region and does not increase at a
  switch.
"""
from __future__ import annotations

__all__ = [
    "SOLVER", "MAX_DENOMINATOR", "to_fraction", "fraction_matrix", "ldl_pivots",
    "is_positive_definite", "is_positive_semidefinite", "quadratic_form_matrix",
    "linear_flow_matrix", "QuadraticCertificate", "quadratic_lyapunov",
    "CommonQuadraticResult", "common_quadratic_lyapunov", "MultipleQuadraticResult",
    "multiple_quadratic_lyapunov", "SOSCertificate", "sos_certificate", "sos_lyapunov",
    "quadratic_expression",
]

import itertools
import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Mapping, Sequence

import numpy as np
import sympy

#: The conic solver used through cvxpy.
SOLVER = "CLARABEL"
#: Denominator bound when a float certificate is rounded to rationals.
MAX_DENOMINATOR = 10**9
#: Smallest solver margin (min eigenvalue of a Gram matrix, eps) taken as strict.
MIN_MARGIN = 1e-9
#: Largest Gram basis an SOS program may use (keeps each mode fast).
MAX_GRAM = 40
#: Re-solves of an SOS program after dropping unused Gram monomials.
PRUNE_ROUNDS = 3
#: Largest total degree an SOS program accepts.
MAX_SOS_DEGREE = 8
#: cvxpy statuses whose variable values are used (each is re-verified exactly).
SOLVED = ("optimal", "optimal_inaccurate")


class _NoValue(Exception):
    """A cvxpy variable of a solved problem has no value (``.value is None``)."""


def _solve(prob) -> str | None:
    """Solve ``prob`` with :data:`SOLVER`; None when solved (status in :data:`SOLVED`),
    else why not ("infeasible", "unbounded", "solver failed: status ..." or
    "solver failed: <exception>").  Never raises (except KeyboardInterrupt)."""
    try:
        prob.solve(solver=SOLVER)
    except (MemoryError, KeyboardInterrupt):
        raise
    except Exception as exc:  # noqa: BLE001 - SolverError, ValueError, ArithmeticError...
        return f"solver failed: {type(exc).__name__}: {exc}"
    status = str(prob.status)
    if status in SOLVED:
        return None
    if status.startswith("infeasible"):
        return f"infeasible (solver status {status})"
    if status.startswith("unbounded"):
        return f"unbounded (solver status {status})"
    return f"solver failed: status {status}"


def _val(var, prob=None, default=None):
    """``var.value`` as a float numpy array; a variable the problem does not use (cvxpy
    leaves its value None) gets ``default`` when given; any other None raises
    :class:`_NoValue` (never a silent number)."""
    if var is None:
        if default is None:
            raise _NoValue("no variable")
        return np.asarray(default, dtype=float)
    v = var.value
    if v is None:
        unused = prob is not None and all(var.id != u.id for u in prob.variables())
        if unused and default is not None:
            return np.full(var.shape, float(default)) if var.shape else \
                np.asarray(float(default))
        raise _NoValue(f"variable {var.name()} has no value")
    v = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise _NoValue(f"variable {var.name()} has a non-finite value")
    return v


# =========================================================================== exact LA

def to_fraction(value) -> Fraction:
    """An exact Fraction of an int, float (its binary value), Fraction or sympy number."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, (int, np.integer)):
        return Fraction(int(value))
    if isinstance(value, (float, np.floating)):
        return Fraction(float(value))
    if isinstance(value, sympy.Basic):
        if value.is_Integer:
            return Fraction(int(value))
        if value.is_Rational:
            return Fraction(int(value.p), int(value.q))
        if value.is_Float:
            return Fraction(sympy.Rational(value).p, sympy.Rational(value).q)
    raise TypeError(f"not an exact number: {value!r}")


def _round(value: float, den: int = MAX_DENOMINATOR) -> Fraction:
    return Fraction(float(value)).limit_denominator(den)


def fraction_matrix(a, exact: bool = False) -> list[list[Fraction]]:
    """A square float / sympy matrix as nested lists of Fractions.

    ``exact`` keeps float values exactly; otherwise they are rounded to small
    denominators (:data:`MAX_DENOMINATOR`) and symmetrised.
    """
    rows = [[x for x in row] for row in (a.tolist() if hasattr(a, "tolist") else a)]
    n = len(rows)
    out = []
    for i in range(n):
        out.append([to_fraction(rows[i][j]) if exact or not isinstance(rows[i][j], float)
                    else _round(rows[i][j]) for j in range(n)])
    if not exact:
        for i in range(n):
            for j in range(i + 1, n):
                m = (out[i][j] + out[j][i]) / 2
                out[i][j] = out[j][i] = m
    return out


def ldl_pivots(m: Sequence[Sequence[Fraction]]) -> list[Fraction] | None:
    """Pivots of the symmetric elimination of ``m`` (exact), or None if a zero pivot
    has a non-zero row (then ``m`` is indefinite).

    A symmetric matrix is positive definite iff every pivot is > 0, and positive
    semidefinite iff every pivot is >= 0 and zero pivots have zero rows.
    """
    a = [list(map(to_fraction, row)) for row in m]
    n = len(a)
    pivots: list[Fraction] = []
    for k in range(n):
        p = a[k][k]
        if p == 0:
            if any(a[k][j] != 0 for j in range(k + 1, n)):
                return None
            pivots.append(p)
            continue
        pivots.append(p)
        if p < 0:
            return pivots
        for i in range(k + 1, n):
            if a[i][k] != 0:
                f = a[i][k] / p
                row_i, row_k = a[i], a[k]
                for j in range(k + 1, n):
                    if row_k[j] != 0:
                        row_i[j] -= f * row_k[j]
    return pivots


def is_positive_definite(m) -> bool:
    """Exact test that a symmetric rational matrix is positive definite."""
    if len(m) == 0:
        return True
    piv = ldl_pivots(m)
    return piv is not None and len(piv) == len(m) and all(p > 0 for p in piv)


def is_positive_semidefinite(m) -> bool:
    """Exact test that a symmetric rational matrix is positive semidefinite."""
    if len(m) == 0:
        return True
    piv = ldl_pivots(m)
    return piv is not None and len(piv) == len(m) and all(p >= 0 for p in piv)


def _matmul(a, b):
    n, k, m = len(a), len(b), len(b[0])
    return [[sum((a[i][t] * b[t][j] for t in range(k)), Fraction(0)) for j in range(m)]
            for i in range(n)]


def _transpose(a):
    return [list(col) for col in zip(*a)]


def _madd(*ms, scale=None):
    n = len(ms[0])
    scale = scale or [1] * len(ms)
    return [[sum((s * m[i][j] for s, m in zip(scale, ms)), Fraction(0))
             for j in range(len(ms[0][0]))] for i in range(n)]


def _neg(a):
    return [[-x for x in row] for row in a]


def _lyap(a, p):
    """A^T P + P A (exact)."""
    atp = _matmul(_transpose(a), p)
    return _madd(atp, _transpose(atp))


def _floats(m) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in m])


def _min_eig(m) -> float:
    return float(np.linalg.eigvalsh(_floats(m)).min()) if len(m) else math.inf


def quadratic_form_matrix(expr: sympy.Expr, variables: Sequence[sympy.Symbol]):
    """The exact symmetric M with ``expr == u^T M u`` if ``expr`` is a homogeneous
    quadratic polynomial of ``variables`` with rational coefficients, else None."""
    try:
        poly = sympy.Poly(sympy.expand(expr), *variables, domain="QQ")
    except (sympy.PolynomialError, sympy.CoercionFailed, sympy.GeneratorsNeeded):
        return None
    n = len(variables)
    m = [[Fraction(0)] * n for _ in range(n)]
    for monom, coeff in poly.terms():
        if sum(monom) != 2:
            if coeff != 0:
                return None
            continue
        idx = [i for i, e in enumerate(monom) for _ in range(e)]
        c = to_fraction(sympy.Rational(coeff))
        i, j = idx
        if i == j:
            m[i][i] += c
        else:
            m[i][j] += c / 2
            m[j][i] += c / 2
    return m


def quadratic_expression(p, variables: Sequence[sympy.Symbol],
                         center: Sequence = None) -> sympy.Expr:
    """``(x - c)^T P (x - c)`` as a sympy expression with rational coefficients."""
    n = len(variables)
    center = center or [0] * n
    u = [variables[i] - sympy.nsimplify(center[i]) for i in range(n)]
    return sympy.expand(sum(sympy.Rational(p[i][j].numerator, p[i][j].denominator)
                            * u[i] * u[j] for i in range(n) for j in range(n)))


def linear_flow_matrix(flow: Sequence[sympy.Expr], variables: Sequence[sympy.Symbol],
                       center: Sequence = None):
    """The exact A with ``flow == A (x - center)`` if the flow is affine and vanishes at
    ``center``, else None (a list of lists of Fractions)."""
    n = len(variables)
    center = center or [0] * n
    shift = {v: v + sympy.nsimplify(c) for v, c in zip(variables, center)}
    a = []
    for f in flow:
        g = sympy.expand(sympy.sympify(f).xreplace(shift))
        try:
            poly = sympy.Poly(g, *variables, domain="QQ")
        except (sympy.PolynomialError, sympy.CoercionFailed, sympy.GeneratorsNeeded):
            if g.free_symbols & set(variables):
                return None
            try:
                poly = sympy.Poly(g, *variables, domain="QQ")
            except Exception:
                return None
        row = [Fraction(0)] * n
        for monom, coeff in poly.terms():
            d = sum(monom)
            if d == 0 and coeff != 0:
                return None
            if d > 1:
                return None
            if d == 1:
                row[monom.index(1)] = to_fraction(sympy.Rational(coeff))
        a.append(row)
    return a


# =========================================================================== quadratic

@dataclass(frozen=True)
class QuadraticCertificate:
    """V = (x - c)^T P (x - c) with P > 0 and A^T P + P A < 0, verified exactly."""

    p: tuple[tuple[Fraction, ...], ...]
    min_eig_p: float
    min_eig_decrease: float        # min eigenvalue of -(A^T P + P A), per mode: min
    verified: str = "exact rational arithmetic (LDL^T pivots)"
    method: str = "Lyapunov equation"

    def summary(self) -> dict:
        return {"P": [[float(x) for x in row] for row in self.p],
                "min_eig_P": self.min_eig_p, "min_eig_decrease": self.min_eig_decrease,
                "verified": self.verified, "method": self.method}


def _verify_quadratic(p, mats) -> tuple[bool, float, float]:
    if not is_positive_definite(p):
        return False, 0.0, 0.0
    margins = []
    for a in mats:
        d = _neg(_lyap(a, p))
        if not is_positive_definite(d):
            return False, 0.0, 0.0
        margins.append(_min_eig(d))
    return True, _min_eig(p), min(margins) if margins else math.inf


def quadratic_lyapunov(a) -> QuadraticCertificate | None:
    """A quadratic Lyapunov function for x' = A x, or None if A is not Hurwitz.

    Solves A^T P + P A = -I (scipy), rounds P to rationals and verifies exactly; falls
    back to the LMI (cvxpy + Clarabel) if rounding breaks the check.

    Parameters
    ----------
    a : list of lists of Fraction (or floats), n x n

    Returns
    -------
    QuadraticCertificate or None
    """
    import scipy.linalg
    af = _floats(a)
    if np.max(np.linalg.eigvals(af).real) >= 0:
        return None
    ae = [[to_fraction(x) for x in row] for row in a]
    try:
        pf = scipy.linalg.solve_continuous_lyapunov(af.T, -np.eye(len(af)))
        p = fraction_matrix((pf + pf.T) / 2)
        ok, e1, e2 = _verify_quadratic(p, [ae])
        if ok:
            return QuadraticCertificate(tuple(map(tuple, p)), e1, e2)
    except (np.linalg.LinAlgError, ValueError):
        pass
    res = _cqlf_primal([ae])
    if res is not None:
        p, e1, e2 = res
        return QuadraticCertificate(tuple(map(tuple, p)), e1, e2, method="LMI")
    return None


def _cqlf_primal(mats):
    import cvxpy as cp
    n = len(mats[0])
    P = cp.Variable((n, n), symmetric=True)
    eye = np.eye(n)
    cons = [P >> eye]
    for a in mats:
        af = _floats(a)
        cons.append(af.T @ P + P @ af << -eye)
    prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
    if _solve(prob) is not None:
        return None
    try:
        pv = _val(P)
    except _NoValue:
        return None
    p = fraction_matrix((pv + pv.T) / 2)
    ok, e1, e2 = _verify_quadratic(p, mats)
    return (p, e1, e2) if ok else None


@dataclass(frozen=True)
class CommonQuadraticResult:
    """A common quadratic Lyapunov function (``found``) or the proof there is none.

    ``p``: the verified P; ``dual``: matrices R_i >= 0 (trace sum 1) with
    sum_i (A_i R_i + R_i A_i^T) >= 0, verified exactly; then no P > 0 with
    A_i^T P + P A_i < 0 for all i exists (tr(P S) >= 0 but = sum tr((A_i^T P + P A_i) R_i) < 0).
    """

    found: bool
    p: tuple | None = None
    dual: tuple | None = None
    margin: float = 0.0
    verified: str = ""
    message: str = ""

    def summary(self) -> dict:
        out = {"found": self.found, "verified": self.verified, "message": self.message,
               "margin": self.margin}
        if self.p is not None:
            out["P"] = [[float(x) for x in row] for row in self.p]
        if self.dual is not None:
            out["dual_R"] = [[[float(x) for x in row] for row in r] for r in self.dual]
        return out


def common_quadratic_lyapunov(mats: Sequence) -> CommonQuadraticResult:
    """A common quadratic Lyapunov function of x' = A_i x, or its dual certificate.

    Parameters
    ----------
    mats : sequence of n x n matrices (lists of Fractions or floats)

    Returns
    -------
    CommonQuadraticResult
        ``found`` with P verified exactly; or not found with the dual certificate
        (verified exactly) when the dual LMI is strictly feasible; else not found
        with ``verified == ""`` (undecided: both LMIs numerically borderline).
    """
    try:
        return _common_quadratic_lyapunov(mats)
    except (MemoryError, KeyboardInterrupt):
        raise
    except Exception as exc:  # noqa: BLE001 - an honest "undecided", never a crash
        return CommonQuadraticResult(False, message=f"solver failed: "
                                     f"{type(exc).__name__}: {exc}; undecided")


def _common_quadratic_lyapunov(mats: Sequence) -> CommonQuadraticResult:
    mats = [[[to_fraction(x) for x in row] for row in a] for a in mats]
    res = _cqlf_primal(mats)
    if res is not None:
        p, _, e2 = res
        return CommonQuadraticResult(True, tuple(map(tuple, p)), margin=e2,
                                     verified="exact rational arithmetic (LDL^T pivots)",
                                     message="common P > 0 with A_i^T P + P A_i < 0")
    dual = _cqlf_dual(mats)
    if dual is not None:
        rs, margin = dual
        return CommonQuadraticResult(
            False, dual=tuple(tuple(map(tuple, r)) for r in rs), margin=margin,
            verified="exact rational arithmetic (LDL^T pivots)",
            message="no common quadratic Lyapunov function: R_i >= 0, sum tr R_i = 1, "
                    "sum (A_i R_i + R_i A_i^T) >= 0")
    return CommonQuadraticResult(False, message="neither the LMI nor its dual is "
                                 "strictly feasible (borderline); undecided")


def _cqlf_dual(mats):
    import cvxpy as cp
    n = len(mats[0])
    rs = [cp.Variable((n, n), symmetric=True) for _ in mats]
    t = cp.Variable()
    s = sum(_floats(a) @ r + r @ _floats(a).T for a, r in zip(mats, rs))
    cons = [r >> 0 for r in rs] + [sum(cp.trace(r) for r in rs) == 1,
                                   s >> t * np.eye(n), t <= 1]
    prob = cp.Problem(cp.Maximize(t), cons)
    if _solve(prob) is not None:
        return None
    try:
        margin = float(_val(t))
        rvs = [_val(r) for r in rs]
    except _NoValue:
        return None
    if margin <= MIN_MARGIN:
        return None
    out = []
    for rv in rvs:
        rv = (rv + rv.T) / 2
        shift = max(0.0, -float(np.linalg.eigvalsh(rv).min())) + margin * 1e-3 / n
        out.append(fraction_matrix(rv + shift * np.eye(n)))
    for r in out:
        if not is_positive_semidefinite(r):
            return None
    sm = _madd(*[_madd(_matmul(a, r), _transpose(_matmul(a, r))) for a, r in zip(mats, out)])
    if not is_positive_semidefinite(sm):
        return None
    if all(all(x == 0 for row in r for x in row) for r in out):
        return None
    return out, margin


# =========================================================================== MQLF

@dataclass(frozen=True)
class MultipleQuadraticResult:
    """Piecewise quadratic V_i = x^T P_i x for state-dependent switching.

    ``conditions`` lists each verified condition: ("positive", mode), ("flow", mode),
    ("switch", transition).
    """

    found: bool
    p: Mapping[str, tuple] = field(default_factory=dict)
    conditions: tuple[tuple[str, str, str], ...] = ()
    verified: str = ""
    message: str = ""

    def summary(self) -> dict:
        return {"found": self.found, "verified": self.verified, "message": self.message,
                "P": {k: [[float(x) for x in row] for row in v] for k, v in self.p.items()},
                "conditions": [list(c) for c in self.conditions]}


@dataclass(frozen=True)
class SwitchedMode:
    """A linear mode x' = A x active in a region described by quadratic forms
    x^T S x >= 0 (S-procedure terms)."""

    name: str
    a: list
    region: tuple = ()


@dataclass(frozen=True)
class SwitchSurface:
    """A switch ``source -> target`` on {x^T G x = 0} (linear guards: G = c c^T) with
    reset x+ = R x and the crossing direction x^T T x >= 0 (T = -(G A + A^T G))."""

    name: str
    source: str
    target: str
    g: list
    r: list
    crossing: list | None = None


def multiple_quadratic_lyapunov(modes: Sequence[SwitchedMode],
                                surfaces: Sequence[SwitchSurface]) -> MultipleQuadraticResult:
    """Multiple quadratic Lyapunov functions with the S-procedure.

    Conditions, each with a common margin t > 0 that the solver maximises (trace of
    the P_i summing to 1), then rescaled to t = 1 so that rounding to rationals keeps
    them:

    * P_i - sum_k mu_ik S_ik > 0                 (V_i > 0 on region i)
    * -(A_i^T P_i + P_i A_i) - sum_k nu_ik S_ik > 0    (V_i decreases on region i)
    * P_i - R^T P_j R + tau G - sum_k eta_k S_ik - zeta T > 0 for each switch i -> j
      (V_j(R x) < V_i(x) on the switching surface {x^T G x = 0} within region i where
      the guard is crossed as it fires, x^T T x >= 0); tau free, mu, nu, eta, zeta >= 0.

    Each condition is then verified in exact rational arithmetic.

    Returns
    -------
    MultipleQuadraticResult
    """
    if not modes:
        return MultipleQuadraticResult(False, message="no linear modes")
    try:
        return _multiple_quadratic_lyapunov(modes, surfaces)
    except (MemoryError, KeyboardInterrupt):
        raise
    except Exception as exc:  # noqa: BLE001 - an honest "undecided", never a crash
        return MultipleQuadraticResult(False, message=f"solver failed: "
                                       f"{type(exc).__name__}: {exc}")


def _multiple_quadratic_lyapunov(modes, surfaces) -> MultipleQuadraticResult:
    import cvxpy as cp
    n = len(modes[0].a)
    eye = np.eye(n)
    t = cp.Variable()
    P = {m.name: cp.Variable((n, n), symmetric=True) for m in modes}
    by_name = {m.name: m for m in modes}
    cons = [sum(cp.trace(p) for p in P.values()) == 1, t <= 1]
    mvars: dict = {}

    def combo(base, mats, mult):
        return base - sum(mult[k] * mats[k] for k in range(len(mats))) if mats else base

    for m in modes:
        S = [_floats(x) for x in m.region]
        mu = cp.Variable(len(S), nonneg=True) if S else None
        nu = cp.Variable(len(S), nonneg=True) if S else None
        af = _floats(m.a)
        cons += [combo(P[m.name], S, mu) >> t * eye,
                 combo(-(af.T @ P[m.name] + P[m.name] @ af), S, nu) >> t * eye]
        mvars[("mode", m.name)] = (mu, nu)
    for sf in surfaces:
        S = [_floats(x) for x in by_name[sf.source].region]
        eta = cp.Variable(len(S), nonneg=True) if S else None
        tau = cp.Variable()
        zeta = cp.Variable(nonneg=True)
        rf, gf = _floats(sf.r), _floats(sf.g)
        e = combo(P[sf.source] - rf.T @ P[sf.target] @ rf + tau * gf, S, eta)
        if sf.crossing is not None:
            e = e - zeta * _floats(sf.crossing)
        cons.append(e >> t * eye)
        mvars[("switch", sf.name)] = (eta, tau, zeta)
    prob = cp.Problem(cp.Maximize(t), cons)
    why = _solve(prob)
    if why is not None:
        if why.startswith("infeasible"):
            why = ("LMI infeasible: no multiple quadratic Lyapunov function of this form "
                   f"({why})")
        return MultipleQuadraticResult(False, message=why)
    try:
        tv = float(_val(t))
    except _NoValue as exc:
        return MultipleQuadraticResult(False, message=f"solver failed: status "
                                       f"{prob.status} but {exc}")
    if tv <= MIN_MARGIN:
        return MultipleQuadraticResult(False, message="LMI infeasible: no multiple "
                                       "quadratic Lyapunov function of this form "
                                       f"(best margin {tv:.3g})")
    scale = 1.0 / tv

    def mat(v):
        x = _val(v) * scale
        return fraction_matrix((x + x.T) / 2)

    def nonneg(v):
        # a multiplier the problem does not use (e.g. zeta without a crossing
        # condition) has no value: it is 0 (it multiplies nothing)
        if v is None:
            return []
        return [max(Fraction(0), _round(x * scale))
                for x in np.atleast_1d(_val(v, prob, default=0.0))]

    try:
        return _mqlf_verify(modes, surfaces, by_name, mvars, mat, nonneg, scale, prob, P)
    except _NoValue as exc:
        return MultipleQuadraticResult(False, message=f"solver failed: status "
                                       f"{prob.status} but {exc}")


def _mqlf_verify(modes, surfaces, by_name, mvars, mat, nonneg, scale, prob, P):
    """Round the multiple-Lyapunov LMI solution to rationals and check it exactly."""
    pr = {k: mat(v) for k, v in P.items()}
    conditions = []
    for m in modes:
        mu, nu = (nonneg(x) for x in mvars[("mode", m.name)])
        S = list(m.region)
        pos = _madd(pr[m.name], *S, scale=[1] + [-x for x in mu])
        dec = _madd(_neg(_lyap(m.a, pr[m.name])), *S, scale=[1] + [-x for x in nu])
        if not (is_positive_definite(pos) and is_positive_definite(dec)):
            return MultipleQuadraticResult(False, message=f"rounded certificate failed the "
                                           f"exact check in mode {m.name}")
        conditions += [("positive", m.name, "exact"), ("flow", m.name, "exact")]
    for sf in surfaces:
        eta_v, tau_v, zeta_v = mvars[("switch", sf.name)]
        eta = nonneg(eta_v)
        tau = _round(float(_val(tau_v, prob, default=0.0)) * scale)
        zeta = nonneg(zeta_v)[0]
        rtp = _matmul(_matmul(_transpose(sf.r), pr[sf.target]), sf.r)
        mats = [pr[sf.source], rtp, sf.g] + list(by_name[sf.source].region)
        coef = [1, -1, tau] + [-x for x in eta]
        if sf.crossing is not None:
            mats.append(sf.crossing)
            coef.append(-zeta)
        if not is_positive_definite(_madd(*mats, scale=coef)):
            return MultipleQuadraticResult(False, message=f"rounded certificate failed the "
                                           f"exact check at switch {sf.name}")
        conditions.append(("switch", sf.name, "exact"))
    return MultipleQuadraticResult(True, {k: tuple(map(tuple, v)) for k, v in pr.items()},
                                   tuple(conditions),
                                   verified="exact rational arithmetic (LDL^T pivots)",
                                   message="V_i = x^T P_i x: positive and decreasing on "
                                           "each region, decreasing at each switch")


# =========================================================================== SOS

Monomial = tuple[int, ...]


def _monomials(nvars: int, low: int, high: int) -> list[Monomial]:
    out = []
    for d in range(low, high + 1):
        for combo in itertools.combinations_with_replacement(range(nvars), d):
            m = [0] * nvars
            for i in combo:
                m[i] += 1
            out.append(tuple(m))
    return out


def _madd_mono(a: Monomial, b: Monomial) -> Monomial:
    return tuple(x + y for x, y in zip(a, b))


def _poly_dict(expr: sympy.Expr, gens) -> dict[Monomial, Fraction] | None:
    try:
        poly = sympy.Poly(sympy.expand(expr), *gens, domain="QQ")
    except (sympy.PolynomialError, sympy.CoercionFailed, sympy.GeneratorsNeeded):
        return None
    return {m: to_fraction(sympy.Rational(c)) for m, c in poly.terms() if c != 0}


def _pmul(a: dict, b: dict) -> dict:
    out: dict = {}
    for ma, ca in a.items():
        for mb, cb in b.items():
            m = _madd_mono(ma, mb)
            out[m] = out.get(m, Fraction(0)) + ca * cb
    return {m: c for m, c in out.items() if c != 0}


def _padd(*ps, scale=None) -> dict:
    scale = scale or [1] * len(ps)
    out: dict = {}
    for s, p in zip(scale, ps):
        for m, c in p.items():
            out[m] = out.get(m, Fraction(0)) + s * c
    return {m: c for m, c in out.items() if c != 0}


def _gram_poly(basis: list[Monomial], q) -> dict:
    out: dict = {}
    for i, mi in enumerate(basis):
        for j, mj in enumerate(basis):
            if q[i][j] != 0:
                m = _madd_mono(mi, mj)
                out[m] = out.get(m, Fraction(0)) + q[i][j]
    return {m: c for m, c in out.items() if c != 0}


@dataclass(frozen=True)
class SOSCertificate:
    """p - eps*l = m^T Q m + sum_i g_i m_i^T Q_i m_i + sum_j lambda_j h_j, exactly.

    ``g_i`` are box constraints (u - lo)(hi - u) >= 0, ``h_j`` the trigonometric
    identities s^2 + k^2 - 2k = 0 (k = 1 - cos), ``l`` the positive definite
    reference function (sum of squares of the variables, with (s^2 + k^2)/2 for angles).
    """

    epsilon: Fraction
    gram_size: int
    gram_min_eig: float
    multipliers: int
    variables: tuple[str, ...]
    degree: int
    verified: str = "exact rational arithmetic (coefficients and LDL^T pivots)"

    @property
    def positive(self) -> bool:
        return self.epsilon > 0

    def summary(self) -> dict:
        return {"kind": "SOS", "epsilon": float(self.epsilon), "gram_size": self.gram_size,
                "gram_min_eig": self.gram_min_eig, "box_multipliers": self.multipliers,
                "variables": list(self.variables), "degree": self.degree,
                "verified": self.verified}


def _trig_substitute(expr: sympy.Expr, variables, angles_ok):
    """Replace sin(v), cos(v) by s_v, 1 - k_v for the variables ``v`` in ``angles_ok``
    that appear only inside sin(v) and cos(v); returns (expr, [(v, s_v, k_v)])."""
    pairs = []
    for v in variables:
        if v not in angles_ok or not (expr.has(sympy.sin(v)) or expr.has(sympy.cos(v))):
            continue
        s = sympy.Symbol(f"_s_{v}", real=True)
        k = sympy.Symbol(f"_k_{v}", real=True)
        trial = expr.xreplace({sympy.sin(v): s, sympy.cos(v): 1 - k})
        if trial.has(v):
            continue     # v also appears outside sin(v), cos(v): no substitution
        expr = trial
        pairs.append((v, s, k))
    return expr, pairs


def sos_certificate(p: sympy.Expr, variables: Sequence[sympy.Symbol], *,
                    box: Mapping[sympy.Symbol, tuple[float, float]] | None = None,
                    positive: bool = False, deadline: float | None = None,
                    angles: Sequence[sympy.Symbol] = ()) -> SOSCertificate | None:
    """An SOS proof that ``p >= 0`` (or ``p >= eps*l`` with eps > 0) on a box.

    The equilibrium is the origin of ``variables`` (shift before calling).  Variables in
    ``angles`` may appear as ``sin(v)``, ``cos(v)``: they are replaced by s and 1 - k with
    s^2 + k^2 - 2k = 0; such a variable that also appears polynomially is kept as an
    independent variable (a sound relaxation).  For ``positive`` the reference function
    l vanishes only where every variable is 0 (and the angles are multiples of 2 pi).

    Returns
    -------
    SOSCertificate or None
        None if ``p`` is not polynomial (after the substitution), too large, the solver
        finds no certificate, or the rounded certificate fails the exact check.
    """
    box = box or {}
    q_expr, pairs = _trig_substitute(sympy.expand(p), variables, set(angles))
    poly_vars = [v for v in variables if q_expr.has(v)]
    gens = poly_vars + [s for _, s, _ in pairs] + [k for _, _, k in pairs]
    if not gens:
        return None
    pd = _poly_dict(q_expr, gens)
    if pd is None or not pd:
        return None
    nv = len(gens)
    deg = max(sum(m) for m in pd)
    if deg > MAX_SOS_DEGREE:
        return None
    half = max(1, (deg + 1) // 2)
    const = pd.get(tuple([0] * nv), Fraction(0))
    if const < 0:
        return None
    low = 0 if const > 0 else 1
    basis = _monomials(nv, low, half)
    if len(basis) > MAX_GRAM:
        return None
    # reference function l
    ell: dict = {}
    if positive:
        for v in poly_vars:
            m = [0] * nv
            m[gens.index(v)] = 2
            ell[tuple(m)] = Fraction(1)
        for _, s, k in pairs:
            for g in (s, k):
                m = [0] * nv
                m[gens.index(g)] = 2
                ell[tuple(m)] = ell.get(tuple(m), Fraction(0)) + Fraction(1, 2)
    # box constraints g = (u - lo)(hi - u) for polynomial variables (degree 2)
    gpolys = []
    if half >= 2:
        for v in poly_vars:
            if v in box:
                lo, hi = box[v]
                if not (math.isfinite(lo) and math.isfinite(hi)):
                    continue
                i = gens.index(v)
                e1 = [0] * nv
                e1[i] = 1
                e2 = [0] * nv
                e2[i] = 2
                lo_f, hi_f = _round(lo, 10**6), _round(hi, 10**6)
                if lo_f > Fraction(lo) or hi_f < Fraction(hi):
                    lo_f, hi_f = Fraction(lo), Fraction(hi)
                g = {tuple([0] * nv): -lo_f * hi_f, tuple(e1): lo_f + hi_f, tuple(e2): Fraction(-1)}
                gpolys.append({m: c for m, c in g.items() if c != 0})
    mbasis = _monomials(nv, 1, half - 1) if gpolys else []
    # equality constraints h = s^2 + k^2 - 2k
    hpolys = []
    for _, s, k in pairs:
        i, j = gens.index(s), gens.index(k)
        m_s2 = [0] * nv
        m_s2[i] = 2
        m_k2 = [0] * nv
        m_k2[j] = 2
        m_k = [0] * nv
        m_k[j] = 1
        hpolys.append({tuple(m_s2): Fraction(1), tuple(m_k2): Fraction(1),
                       tuple(m_k): Fraction(-2)})
    lam_basis = _monomials(nv, 0, max(0, 2 * half - 2)) if hpolys else []
    if deadline is not None and time.perf_counter() > deadline:
        return None
    for round_ in range(PRUNE_ROUNDS + 1):
        if round_ and deadline is not None and time.perf_counter() > deadline:
            return None
        sol = _sos_solve(pd, basis, gpolys, mbasis, hpolys, lam_basis, ell, positive)
        if sol is None:
            return None
        tv, qv, qis, lams = sol
        if round_ == PRUNE_ROUNDS or tv > MIN_MARGIN or not qv.size:
            break
        # monomials the Gram matrix does not use (zero diagonal) keep it singular:
        # drop them and solve again (a cheap stand-in for the Newton polytope)
        diag = np.diag(qv)
        top = max(1.0, float(diag.max()))
        keep = [m for m, dv in zip(basis, diag) if dv > 1e-3 * top]
        if len(keep) == len(basis):
            break
        basis = keep
    if positive and tv <= MIN_MARGIN:
        return None
    cert = _sos_verify(pd, basis, gpolys, mbasis, hpolys, lam_basis, ell, positive,
                       tv, qv, qis, lams, gens, pairs)
    if cert is None:
        return None
    eps, q0 = cert
    names = tuple(str(v) for v in poly_vars) + tuple(f"sin({v})" for v, _, _ in pairs) + \
        tuple(f"1-cos({v})" for v, _, _ in pairs)
    return SOSCertificate(epsilon=eps, gram_size=len(basis),
                          gram_min_eig=_min_eig(q0) if q0 else 0.0,
                          multipliers=len(gpolys), variables=names, degree=2 * half)


def _sos_solve(pd, basis, gpolys, mbasis, hpolys, lam_basis, ell, positive):
    """The SOS program: maximise the margin t (Gram matrix >= t I, eps = t)."""
    import cvxpy as cp
    k0 = len(basis)
    Q = cp.Variable((k0, k0), symmetric=True) if k0 else None
    Qs = [cp.Variable((len(mbasis), len(mbasis)), symmetric=True) for _ in gpolys]
    lams = [cp.Variable(len(lam_basis)) for _ in hpolys]
    t = cp.Variable()
    rows: dict[Monomial, list] = {}

    def put(m, term):
        rows.setdefault(m, []).append(term)

    for i, mi in enumerate(basis):
        for j, mj in enumerate(basis):
            put(_madd_mono(mi, mj), Q[i, j])
    for g, Qi in zip(gpolys, Qs):
        for i, mi in enumerate(mbasis):
            for j, mj in enumerate(mbasis):
                for mg, cg in g.items():
                    put(_madd_mono(_madd_mono(mi, mj), mg), float(cg) * Qi[i, j])
    for h, lam in zip(hpolys, lams):
        for a, ma in enumerate(lam_basis):
            for mh, ch in h.items():
                put(_madd_mono(ma, mh), float(ch) * lam[a])
    if positive:
        for m, c in ell.items():
            put(m, float(c) * t)
    cons = []
    for m in set(rows) | set(pd):
        lhs = sum(rows.get(m, []))
        rhs = float(pd.get(m, 0))
        if isinstance(lhs, int):
            if abs(rhs) > 0:
                return None      # a monomial of p no term can produce
            continue
        cons.append(lhs == rhs)
    cons.append(t <= 10.0)
    if k0:
        cons.append(Q >> t * np.eye(k0))
    elif not positive:
        cons.append(t == 0)
    cons += [Qi >> 0 for Qi in Qs]
    prob = cp.Problem(cp.Maximize(t), cons)
    if _solve(prob) is not None:
        return None
    try:
        tv = float(_val(t))
        qv = _val(Q) if k0 else np.zeros((0, 0))
        qis = [_val(Qi) for Qi in Qs]
        lam_values = [_val(lam, prob, default=0.0) for lam in lams]
    except _NoValue:
        return None
    qv = (qv + qv.T) / 2 if k0 else qv
    qis = [(q + q.T) / 2 for q in qis]
    return tv, qv, qis, lam_values


def _sos_verify(pd, basis, gpolys, mbasis, hpolys, lam_basis, ell, positive, tv, qv, qis,
                lams, gens, pairs):
    """Round the solver's answer to rationals and make the identity exact: returns
    (eps, Gram matrix) if the exact Gram matrix is positive (semi)definite."""
    eps = _round(tv * 0.5, 10**6) if positive else Fraction(0)
    rq = []
    for v in qis:
        qi = fraction_matrix(v) if v.size else []
        if qi and not is_positive_semidefinite(qi):
            shift = max(0.0, -float(np.linalg.eigvalsh(v).min())) + max(tv, 1e-12) * 1e-4
            qi = fraction_matrix(v + shift * np.eye(len(v)))
            if not is_positive_semidefinite(qi):
                return None
        rq.append(qi)
    lam_vals = [[_round(x) for x in lv] for lv in lams]
    nv = len(gens)
    zero = tuple([0] * nv)

    def residual():
        rest = _padd(pd, _poly_scale(ell, -eps))
        for g, qi in zip(gpolys, rq):
            if qi:
                rest = _padd(rest, _pmul(g, _gram_poly(mbasis, qi)), scale=[1, -1])
        for h, lv in zip(hpolys, lam_vals):
            lp = {m: c for m, c in zip(lam_basis, lv) if c != 0}
            rest = _padd(rest, _pmul(h, lp), scale=[1, -1])
        return rest

    rest = residual()
    # linear terms in k_j come only from lambda_j's constant times -2 k_j: fix them
    if pairs and zero in lam_basis:
        c0 = lam_basis.index(zero)
        for j, (_, _, k) in enumerate(pairs):
            mk = [0] * nv
            mk[gens.index(k)] = 1
            r = rest.get(tuple(mk), Fraction(0))
            if r:
                lam_vals[j][c0] -= r / 2
        rest = residual()
    q0 = fraction_matrix(qv) if len(basis) else []
    resid = _padd(rest, _gram_poly(basis, q0), scale=[1, -1]) if q0 else rest
    pos = {}
    for i, mi in enumerate(basis):
        for j in range(i, len(basis)):
            m = _madd_mono(mi, basis[j])
            if m not in pos or (i == j and pos[m][0] != pos[m][1]):
                pos[m] = (i, j)
    for m, c in resid.items():
        if m not in pos:
            return None
        i, j = pos[m]
        if i == j:
            q0[i][i] += c
        else:
            q0[i][j] += c / 2
            q0[j][i] += c / 2
    if positive:
        return (eps, q0) if is_positive_definite(q0) else None
    return (eps, q0) if is_positive_semidefinite(q0) else None


def _poly_scale(p: dict, s: Fraction) -> dict:
    return {m: c * s for m, c in p.items() if c * s != 0}


def sos_lyapunov(flow: Sequence[sympy.Expr], variables: Sequence[sympy.Symbol],
                 degree: int = 2) -> sympy.Expr | None:
    """A polynomial Lyapunov candidate V (no constant or linear terms) with V - eps l
    and -V' SOS (one joint SOS program); None if there is none of ``degree``.

    The result is only a candidate: prove it with :func:`verify.lyapunov.check_lyapunov`
    (the caller does), which re-verifies everything.

    Parameters
    ----------
    flow : sequence of sympy.Expr, polynomial with rational coefficients, f(0) = 0
    variables : sequence of sympy.Symbol
    degree : int, even, 2 or 4

    Returns
    -------
    sympy.Expr with rational coefficients, or None
    """
    import cvxpy as cp
    nv = len(variables)
    fd = [_poly_dict(f, variables) for f in flow]
    if any(d is None for d in fd):
        return None
    fdeg = max([sum(m) for d in fd for m in d] or [1])
    vmonos = _monomials(nv, 2, degree)
    c = cp.Variable(len(vmonos))
    # V' = sum_i dV/dx_i f_i: coefficients linear in c
    vdot_terms: dict[Monomial, list] = {}
    for a, mono in enumerate(vmonos):
        for i in range(nv):
            if mono[i] == 0:
                continue
            dm = list(mono)
            dm[i] -= 1
            for mf, cf in fd[i].items():
                m = _madd_mono(tuple(dm), mf)
                vdot_terms.setdefault(m, []).append(float(cf) * mono[i] * c[a])
    vdeg = degree - 1 + fdeg
    half_v = degree // 2
    half_d = max(1, (vdeg + 1) // 2)
    b1 = _monomials(nv, 1, half_v)
    b2 = _monomials(nv, 1, half_d)
    if len(b1) > MAX_GRAM or len(b2) > MAX_GRAM:
        return None
    Q1 = cp.Variable((len(b1), len(b1)), symmetric=True)
    Q2 = cp.Variable((len(b2), len(b2)), symmetric=True)
    eps = 1e-3
    cons = [Q1 >> 0, Q2 >> 0]
    r1: dict[Monomial, list] = {}
    for i, mi in enumerate(b1):
        for j, mj in enumerate(b1):
            r1.setdefault(_madd_mono(mi, mj), []).append(Q1[i, j])
    r2: dict[Monomial, list] = {}
    for i, mi in enumerate(b2):
        for j, mj in enumerate(b2):
            r2.setdefault(_madd_mono(mi, mj), []).append(Q2[i, j])
    sq = {tuple(2 if k == i else 0 for k in range(nv)) for i in range(nv)}
    vcoef = {m: c[a] for a, m in enumerate(vmonos)}
    for m in set(r1) | set(vcoef):
        cons.append(sum(r1.get(m, [])) == (vcoef[m] if m in vcoef else 0)
                    - (eps if m in sq else 0))
    for m in set(r2) | set(vdot_terms):
        cons.append(sum(r2.get(m, [])) == -(sum(vdot_terms[m]) if m in vdot_terms else 0))
    cons.append(cp.sum(cp.hstack([vcoef[m] for m in sq if m in vcoef])) == 1)
    prob = cp.Problem(cp.Minimize(0), cons)
    if _solve(prob) is not None:
        return None
    try:
        cv = _val(c)
    except _NoValue:
        return None
    expr = sympy.S.Zero
    for a, m in enumerate(vmonos):
        coeff = _round(cv[a], 10**6)
        if coeff != 0:
            expr += sympy.Rational(coeff.numerator, coeff.denominator) * \
                sympy.Mul(*[v**e for v, e in zip(variables, m)])
    return expr
