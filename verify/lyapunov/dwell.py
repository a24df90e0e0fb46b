"""Linear modes under time-dependent switching: what holds for *every* switching signal.

A switching transition (``switching: {rate, dwell}``, docs/FORMAT.md) may fire at any
instant once its source mode has been active for ``dwell`` seconds; the simulator
samples such instants, the results here hold for all of them (any rate, any choice
among the enabled switches, any `provided`).  Two theorems, each hypothesis checked
exactly in rational arithmetic before a result is ``proved``:

* **arbitrary switching** (``switched: common``): one P > 0 with A_q^T P + P A_q < 0 for
  every mode (:func:`verify.synthesis.common_quadratic_lyapunov`) and no reset
  increasing V = x^T P x: V falls at least like exp(-lambda t) along every run,
  whatever the switching signal (:data:`ARBITRARY_THEOREM`);
* **dwell time** (``switched: multiple``): the theorem of Morse (1996) and Hespanha &
  Morse (1999) (Liberzon, *Switching in Systems and Control*, 2003, section 3.2),
  per switch: V_q' <= -lambda_q V_q along mode q and V_j(R x) <= mu V_i(x) at a switch
  i -> j whose dwell tau satisfies tau > ln(mu) / lambda_i (:data:`DWELL_THEOREM`).
  The classic form (lambda = min lambda_q, mu = max mu, tau_D > ln(mu)/lambda) is
  reported too; it implies the per-switch one.

lambda_q is a rational checked by an exact LDL^T of -(A^T P + P A) - lambda P; mu a
rational checked by an exact LDL^T of mu P_i - R^T P_j R; mu < exp(lambda tau) by a
rational lower bound of the exponential (a partial sum of its series).  V_q are the
file's (a quadratic ``lyapunov`` per mode) or synthesized for the declared dwell times
(an LMI per decay rate on a grid, cvxpy + Clarabel, rounded and re-checked exactly).
"""
from __future__ import annotations

__all__ = ["DWELL_THEOREM", "ARBITRARY_THEOREM", "LAMBDA_GRID", "MU_TARGET_MAX",
           "SwitchEdge", "has_switching", "switching_edges", "decay_rate", "jump_bound",
           "exp_lower_bound", "DwellEvaluation", "evaluate_dwell", "synthesize_for_dwell",
           "dwell_time_result", "common_switching_result"]

import math
import time
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import sympy

from hybrid.model import symbol

from .. import synthesis as syn
from ..synthesis.exact import _floats, _lyap, _madd, _matmul, _neg, _transpose
from ..synthesis.solver import MIN_MARGIN, _NoValue, _solve, _val
from .problem import exact_parameters
from .registers import register_values
from .result import LyapunovResult, _jsonable
from .simplify import _rationalize

#: What a ``switched: multiple`` proof under time-dependent switching shows.
DWELL_THEOREM = (
    "Theorem (dwell time; Morse 1996, Hespanha & Morse 1999; Liberzon 2003, section "
    "3.2, here per switch): let each mode q have V_q = (x-x*)^T P_q (x-x*) with (D1) "
    "P_q > 0 and (D2) dV_q/dt <= -lambda_q V_q along mode q, and let every switch k: "
    "i -> j with reset R satisfy (D3) V_j(R x) <= mu_k V_i(x) and (D4) mu_k <= 1, or "
    "its dwell time tau_k > ln(mu_k)/lambda_i (the switch fires only after tau_k s in "
    "i); (D5) every transition of these modes stays among them, with linear flows "
    "around a common equilibrium x* and linear resets (a guard transition counts "
    "with dwell 0).  Then W(t) = V_q(t)(x(t)) <= exp(-c t) W(0) with c = min over "
    "modes and switches of lambda_i - ln(max(mu_k, 1))/tau_k > 0, so |x(t) - x*|^2 "
    "<= (b/a) exp(-c t) |x(0) - x*|^2 (a, b: extreme eigenvalues of the P_q): "
    "global uniform exponential stability over every switching signal that respects "
    "the dwell times (any rate, any order; a run with a dwell-0 switch may be Zeno, "
    "bounded in flow time).  The classic form, tau_D = min tau_k > ln(mu)/lambda "
    "with lambda = min lambda_q and mu = max mu_k, implies it")
#: What a ``switched: common`` proof under time-dependent switching shows.
ARBITRARY_THEOREM = (
    "Theorem (common quadratic Lyapunov function; Liberzon 2003, section 2.1): if "
    "V = (x-x*)^T P (x-x*) with P > 0 satisfies dV/dt <= -lambda_q V along every mode "
    "q (lambda_q > 0) and no transition among the modes increases V (R^T P R <= P "
    "for each linear reset R), then V(x(t)) <= exp(-lambda t) V(x(0)), lambda = min "
    "lambda_q, along every run: global uniform exponential stability under "
    "arbitrary switching (any switching signal, any dwell time, any rate; a Zeno run "
    "is bounded in flow time)")
#: Decay rates tried by the synthesis, as fractions of 2 alpha (alpha: the smallest
#: |Re| of the modes' eigenvalues; no V_q decays faster than exp(-2 alpha t)).
LAMBDA_GRID = (0.98, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.05, 0.02)
#: Largest jump factor mu the synthesis imposes (exp(lambda tau) grows without bound
#: with tau; beyond this the LMI is numerically meaningless, the exact check decides).
MU_TARGET_MAX = 1e6
#: Denominators of the rational candidates for lambda and mu (small first: a rate
#: that is a simple fraction, e.g. 2, is found exactly).
_DENOMINATORS = (1000, 10**6, 10**9)
#: Relative shifts of the candidates away from the floating-point value.
_SHIFTS = (1e-12, 1e-9, 1e-6, 1e-3, 1e-1, 0.5)
#: Terms of the exponential series at most, and the digits a dwell time that is not
#: rational (pi/2) is rounded down to.
_EXP_TERMS = 600
_DWELL_DIGITS = 40


@dataclass(frozen=True)
class SwitchEdge:
    """A transition among the modes: ``reset`` its exact matrix around x* (None: not
    linear), ``dwell`` an exact lower bound of its dwell time [s] (0 for a guard
    transition, which may fire at any time as far as this argument knows)."""

    name: str
    source: str
    target: str
    reset: list | None
    dwell: Fraction
    switching: bool
    dwell_text: str = "0"


def has_switching(automaton, names) -> bool:
    """Whether a switching transition leaves one of ``names``."""
    inside = set(names)
    return any(tr.nondeterministic and tr.source in inside for tr in automaton.transitions)


def _lower_rational(value: sympy.Expr) -> Fraction:
    """An exact rational <= value (the value itself when rational), at least 0."""
    if value.is_Rational:
        return max(Fraction(int(value.p), int(value.q)), Fraction(0))
    digits = sympy.N(value, _DWELL_DIGITS)
    low = Fraction(str(digits)) - Fraction(1, 10**(_DWELL_DIGITS - 10))
    return max(low, Fraction(0))


def _constants(automaton, options, mode):
    consts = dict(exact_parameters(automaton))
    box = options.domain_for(mode) if options is not None else {}
    known = register_values(automaton, consts)
    for r, d in zip(automaton.registers, automaton.register_defaults):
        if r in box and box[r][0] == box[r][1]:
            value = box[r][0]
        elif known.value(r) is not None:
            consts[symbol(r)] = known.value(r)
            continue
        else:
            value = d      # a register with no single value is refused before
        consts[symbol(r)] = sympy.Rational(repr(float(value))) \
            if not float(value).is_integer() else sympy.Integer(int(value))
    return consts


def switching_edges(automaton, names, variables, center, options=None
                    ) -> tuple[list[SwitchEdge], list[str]]:
    """The transitions touching ``names`` as :class:`SwitchEdge` s, and the gaps (in
    words) that keep the theorems from covering them."""
    inside = set(names)
    consts = _constants(automaton, options, names[0]) if names else {}
    shift = {x: x + sympy.nsimplify(c) for x, c in zip(variables, center)}
    flow_symbols = set()
    for m in names:
        for e in automaton.mode(m).flow:
            flow_symbols |= automaton.expand(e).free_symbols
    edges, gaps = [], []
    for tr in automaton.transitions:
        if tr.source not in inside and tr.target not in inside:
            continue
        if (tr.source in inside) != (tr.target in inside):
            where = "leaves" if tr.source in inside else "enters"
            gaps.append(f"transition {tr.name} {where} the modes {', '.join(names)}")
            continue
        reset = dict(tr.reset)
        regs = [r for r in automaton.registers if r in reset and symbol(r) in flow_symbols]
        if regs:
            gaps.append(f"transition {tr.name} resets register {regs[0]}, which a flow "
                        "uses: the modes' matrices would change")
        r_matrix = []
        for x, c in zip(variables, center):
            if str(x) not in reset:
                r_matrix.append([Fraction(int(x == y)) for y in variables])
                continue
            try:
                e = sympy.expand(_rationalize(automaton.expand(reset[str(x)])
                                              .xreplace(consts)).xreplace(shift)
                                 - sympy.nsimplify(c))
                row = syn.linear_flow_matrix([e], variables)
            except (TypeError, ValueError):
                row = None
            if row is None:
                r_matrix = None
                gaps.append(f"the reset of {tr.name} is not linear around the "
                            "equilibrium")
                break
            r_matrix.append(row[0])
        if tr.switching is not None:
            # exact: a decimal parameter is the rational it was written as
            value = _rationalize(tr.switching.dwell.xreplace(exact_parameters(automaton)))
            try:
                dwell = _lower_rational(value)
            except (TypeError, ValueError):
                dwell = Fraction(0)          # not a number: no dwell is assumed
            text = _show_number(value)
        else:
            dwell, text = Fraction(0), "0 (a guard transition)"
        edges.append(SwitchEdge(tr.name, tr.source, tr.target, r_matrix, dwell,
                                tr.switching is not None, text))
    return edges, gaps


def _show_number(value) -> str:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return str(value)
    return f"{f:.6g}"


# --------------------------------------------------------------------------- exact bounds

def _generalized(a, b) -> np.ndarray:
    """Eigenvalues of the pencil (a, b), b > 0 (floats, ascending)."""
    import scipy.linalg
    return np.asarray(scipy.linalg.eigh(_floats(a), _floats(b), eigvals_only=True))


def _candidates(x: float, below: bool):
    """Rationals near x, tried in order: simple fractions first, then shifted away
    (downwards when ``below``), each to be checked exactly."""
    seen = set()
    for den in _DENOMINATORS:
        f = Fraction(x).limit_denominator(den)
        if f not in seen and (f <= x * (1 + 1e-12) + 1e-15 if below
                              else f >= x * (1 - 1e-12) - 1e-15):
            seen.add(f)
            yield f
    for rel in _SHIFTS:
        y = x - rel * abs(x) if below else x + rel * abs(x) + (rel if x == 0 else 0)
        f = Fraction(y).limit_denominator(10**9)
        if f not in seen:
            seen.add(f)
            yield f


def decay_rate(a, p) -> Fraction | None:
    """The largest rational lambda > 0 found with dV/dt <= -lambda V, V = x^T P x
    along x' = A x, checked exactly: -(A^T P + P A) - lambda P PSD; None if P or
    -(A^T P + P A) is not positive definite (exact)."""
    q = _neg(_lyap(a, p))
    if not syn.is_positive_definite(p) or not syn.is_positive_definite(q):
        return None
    lam = float(_generalized(q, p).min())
    for cand in _candidates(lam, below=True):
        if cand > 0 and syn.is_positive_semidefinite(_madd(q, p, scale=[1, -cand])):
            return cand
    return None


def jump_bound(p_source, p_target, reset) -> Fraction | None:
    """The smallest rational mu found with V_target(R x) <= mu V_source(x), checked
    exactly: mu P_source - R^T P_target R PSD (P_source > 0 assumed checked)."""
    m = _matmul(_matmul(_transpose(reset), p_target), reset)
    mu = float(_generalized(m, p_source).max())
    for cand in _candidates(max(mu, 0.0), below=False):
        if cand >= 0 and syn.is_positive_semidefinite(_madd(p_source, m,
                                                            scale=[cand, -1])):
            return cand
    return None


def exp_lower_bound(x: Fraction) -> Fraction:
    """A rational lower bound of exp(x), x >= 0: a partial sum of the series (every
    term positive), of x rounded down to a denominator 10^6; strictly below exp(x)
    for x > 0."""
    if x <= 0:
        return Fraction(1) if x == 0 else Fraction(0)
    x = Fraction(math.floor(x * 10**6), 10**6)
    total, term = Fraction(1), Fraction(1)
    for k in range(1, _EXP_TERMS):
        term = term * x / k
        total += term
        if k > x and term < total * Fraction(1, 10**30):
            break
    return total


# --------------------------------------------------------------------------- evaluation

@dataclass
class DwellEvaluation:
    """The exact check of given P_q against the edges: ``ok`` when every hypothesis
    holds; ``failures`` in words otherwise."""

    ok: bool
    p: dict
    lambdas: dict = field(default_factory=dict)
    mus: dict = field(default_factory=dict)
    needed: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)
    #: (switch, declared dwell as written, needed dwell [s]) of the switches whose
    #: declared dwell is too short for these P_q.
    short: list = field(default_factory=list)
    hypotheses: list = field(default_factory=list)
    classic: dict = field(default_factory=dict)
    rate: float = 0.0


def _ln(f: Fraction) -> float:
    return math.log(f.numerator) - math.log(f.denominator)


def evaluate_dwell(p: dict, mats: dict, edges: list[SwitchEdge]) -> DwellEvaluation:
    """Check (D1)-(D4) exactly for the P_q of ``p`` (mode -> rational matrix)."""
    ev = DwellEvaluation(ok=False, p=p)
    for m, a in mats.items():
        if not syn.is_positive_definite(p[m]):
            ev.failures.append(f"V_{m} is not positive definite")
            continue
        lam = decay_rate(a, p[m])
        if lam is None:
            ev.failures.append(f"V_{m} does not decrease along mode {m} "
                               "(-(A^T P + P A) is not positive definite)")
            continue
        ev.lambdas[m] = lam
        ev.hypotheses.append(f"D1 P_{m} > 0 (exact LDL^T); D2 dV_{m}/dt <= -{lam} V_{m} "
                             f"along {m}: -(A^T P + P A) - {lam} P PSD (exact LDL^T)")
    if ev.failures:
        return ev
    rates = [float(v) for v in ev.lambdas.values()]
    for e in edges:
        mu = jump_bound(p[e.source], p[e.target], e.reset)
        if mu is None:
            ev.failures.append(f"no factor mu with V_{e.target} <= mu V_{e.source} at "
                               f"{e.name} was verified")
            continue
        ev.mus[e.name] = mu
        lam = ev.lambdas[e.source]
        need = max(_ln(mu), 0.0) / float(lam)
        ev.needed[e.name] = need
        d3 = (f"D3 V_{e.target}(R x) <= {mu} V_{e.source}(x) at {e.name}: "
              f"{mu} P_{e.source} - R^T P_{e.target} R PSD (exact LDL^T)")
        if mu <= 1:
            ev.hypotheses.append(d3 + "; D4 mu <= 1: no dwell time needed")
            rates.append(float(lam))
            continue
        if e.dwell > 0 and mu <= exp_lower_bound(lam * e.dwell):
            ev.hypotheses.append(
                d3 + f"; D4 dwell {e.dwell_text} s > ln(mu)/lambda_{e.source} = "
                f"{need:.6g} s: mu <= a partial sum of exp({float(lam):.6g} x "
                f"{float(e.dwell):.6g}) (exact)")
            rates.append(float(lam) - _ln(mu) / float(e.dwell))
            continue
        what = "may fire at any time (dwell 0)" if e.dwell == 0 else \
            f"has dwell {e.dwell_text} s"
        ev.short.append((e.name, e.dwell_text, need))
        ev.failures.append(f"{e.name} {what}, but these V_q need a dwell > ln(mu)/"
                           f"lambda_{e.source} = {need:.6g} s (mu = {float(mu):.6g}, "
                           f"lambda_{e.source} = {float(lam):.6g})")
    lam_min = min(ev.lambdas.values())
    mu_max = max([Fraction(1), *ev.mus.values()])
    dwells = [e.dwell for e in edges]
    tau_d = min(dwells) if dwells else Fraction(0)
    ev.classic = {"lambda": lam_min, "mu": mu_max, "tau_needed": _ln(mu_max) / float(lam_min),
                  "tau_declared": tau_d,
                  "holds": bool(mu_max <= 1 or (tau_d > 0 and mu_max <= exp_lower_bound(
                      lam_min * tau_d)))}
    ev.rate = min(rates)
    ev.ok = not ev.failures
    return ev


# --------------------------------------------------------------------------- synthesis

def _groups(names, edges) -> dict:
    """Modes joined by dwell-0 edges share one P (their switches may come at any time,
    so V must not jump there: mu <= 1 both ways for identity resets)."""
    parent = {m: m for m in names}

    def find(m):
        while parent[m] != m:
            parent[m] = parent[parent[m]]
            m = parent[m]
        return m
    for e in edges:
        if e.dwell == 0:
            a, b = find(e.source), find(e.target)
            if a != b:
                parent[max(a, b)] = min(a, b)
    return {m: find(m) for m in names}


def synthesize_for_dwell(mats: dict, edges: list[SwitchEdge]
                         ) -> tuple[DwellEvaluation | None, str]:
    """P_q satisfying the theorem for the declared dwell times, or (None, why).

    For each decay rate lambda of :data:`LAMBDA_GRID` one LMI: P_g >= I, A_q^T P +
    P A_q + lambda P <= -s I, R^T P_j R <= min(exp(lambda tau_k), MU_TARGET_MAX) P_i -
    s I per edge (mu 1 for dwell 0), maximize s <= 1; each solution is rounded to
    rationals and checked exactly (:func:`evaluate_dwell`), the first that passes
    is returned.
    """
    import cvxpy as cp
    names = list(mats)
    n = len(next(iter(mats.values())))
    alphas = {m: -float(np.max(np.linalg.eigvals(_floats(a)).real)) for m, a in mats.items()}
    bad = [m for m, al in alphas.items() if al <= 0]
    if bad:
        return None, (f"mode {bad[0]} is not Hurwitz: no V_{bad[0]} decreasing along it "
                      "exists")
    alpha = min(alphas.values())
    group = _groups(names, edges)
    eye = np.eye(n)
    # One problem with the decay rate and the jump factors as parameters: compiled
    # once, solved once per grid point.
    lam = cp.Parameter(nonneg=True)
    ps = {g: cp.Variable((n, n), symmetric=True) for g in sorted(set(group.values()))}
    s = cp.Variable()
    cons = [ps[g] >> eye for g in ps] + [s <= 1]
    for m, a in mats.items():
        af, pm = _floats(a), ps[group[m]]
        cons.append(af.T @ pm + pm @ af + lam * pm << -s * eye)
    factors = []
    for e in edges:
        r = _floats(e.reset)
        if group[e.source] == group[e.target] and np.array_equal(r, eye):
            continue
        mu = cp.Parameter(nonneg=True)
        factors.append((mu, e))
        cons.append(r.T @ ps[group[e.target]] @ r << mu * ps[group[e.source]] - s * eye)
    prob = cp.Problem(cp.Maximize(s), cons)
    last = "the LMI found no V_q for the declared dwell times"
    for frac in LAMBDA_GRID:
        lam.value = frac * 2 * alpha
        for mu, e in factors:
            mu.value = 1.0 if e.dwell == 0 else min(
                math.exp(min(lam.value * float(e.dwell), 50.0)), MU_TARGET_MAX)
        why = _solve(prob)
        here = f"LMI at lambda = {lam.value:.4g}"
        if why is not None:
            last = f"{here}: {why}"
            continue
        try:
            margin = float(_val(s))
            values = {g: _val(v) for g, v in ps.items()}
        except _NoValue as exc:
            last = f"{here}: {exc}"
            continue
        if margin <= MIN_MARGIN:
            last = f"{here}: not strictly feasible (margin {margin:.3g})"
            continue
        rounded = {g: syn.fraction_matrix((v + v.T) / 2) for g, v in values.items()}
        ev = evaluate_dwell({m: rounded[group[m]] for m in names}, mats, edges)
        if ev.ok:
            return ev, ""
        last = (f"{here} solved, but the rounded V_q fail the exact check: "
                f"{ev.failures[0]}")
    lams = [f * 2 * alpha for f in LAMBDA_GRID]
    last = (f"no V_q found for the declared dwell times: the LMI gave no exactly "
            f"verified solution at any decay rate tried (lambda from {min(lams):.3g} to "
            f"{max(lams):.3g}; last: {last})")
    if edges and all(e.dwell == 0 for e in edges):
        last += ("; every switch may come at any time (dwell 0), so only one common V "
                 "would do")
    return None, last


# --------------------------------------------------------------------------- results

def _shown(p: dict, variables, center) -> str:
    return "; ".join(f"V_{m} = {syn.quadratic_expression(pm, variables, center)}"
                     for m, pm in p.items())


def _certificate(ev: DwellEvaluation, edges, given: bool) -> dict:
    return _jsonable({
        "P_exact": {m: [[str(x) for x in row] for row in pm] for m, pm in ev.p.items()},
        "P": {m: [[float(x) for x in row] for row in pm] for m, pm in ev.p.items()},
        "lambda": {m: float(v) for m, v in ev.lambdas.items()},
        "lambda_exact": {m: str(v) for m, v in ev.lambdas.items()},
        "mu": {k: float(v) for k, v in ev.mus.items()},
        "mu_exact": {k: str(v) for k, v in ev.mus.items()},
        "dwell_declared": {e.name: float(e.dwell) for e in edges},
        "dwell_needed": dict(ev.needed),
        "classic": {k: (float(v) if isinstance(v, Fraction) else v)
                    for k, v in ev.classic.items()},
        "decay_rate": ev.rate, "given_V": given, "hypotheses": list(ev.hypotheses),
    })


def _structure_hypothesis(names, edges) -> str:
    kinds = sum(e.switching for e in edges)
    return (f"D5 {len(edges)} transition(s) among {', '.join(names)} ({kinds} "
            "switching, the rest guard transitions counted with dwell 0), linear flows "
            "around a common equilibrium, linear resets")


def dwell_time_result(automaton, names, mats_list, variables, center, label, t0,
                      given, why_not_given, gaps=()) -> LyapunovResult:
    """``switched: multiple`` for modes with switching transitions: the dwell-time
    theorem with the file's V_q (``given``, mode -> exact P) or synthesized ones.

    Returns
    -------
    LyapunovResult
        ``proved`` only when (D1)-(D5) were all checked exactly; otherwise
        ``unknown`` with the failed hypothesis (e.g. a dwell shorter than needed) in
        ``obstacles``.
    """
    mats = dict(zip(names, mats_list))
    edges, edge_gaps = switching_edges(automaton, names, variables, center)
    gaps = list(gaps) + edge_gaps
    usable = [e for e in edges if e.reset is not None]
    tried, ev, from_file, first = [], None, False, None
    if given is not None:
        first = evaluate_dwell(given, mats, usable)
        if first.ok:
            ev, from_file = first, True
        else:
            tried.append("the file's V_q: " + "; ".join(first.failures)
                         + "; synthesizing V_q for the declared dwell times")
    else:
        tried.append(why_not_given)
    if ev is None:
        ev, why = synthesize_for_dwell(mats, usable)
        if ev is None:
            tried.append(why)
    proved = ev is not None and not gaps
    obstacles = list(gaps)
    if ev is None:
        if first is not None and first.short and len(first.short) == len(first.failures):
            shown = ", ".join(f"{name} {text} s < {need:.3g} s"
                              for name, text, need in first.short)
            obstacles.append(
                f"declared dwell shorter than needed with the file's V_q: {shown} "
                f"(needed: ln(mu)/lambda); and {tried[-1]}")
        elif first is not None and first.failures:
            obstacles.append("dwell-time theorem not shown: the file's V_q: "
                             + "; ".join(first.failures) + f"; and {tried[-1]}")
        else:
            obstacles.append(f"dwell-time theorem not shown: {tried[-1]}")
    cert = _certificate(ev, usable, from_file) if ev is not None else (
        _certificate(first, usable, True) if first is not None and first.lambdas else {})
    hyps = []
    if ev is not None:
        hyps = list(ev.hypotheses) + [_structure_hypothesis(names, edges)]
        cert["hypotheses"] = hyps
    method = "dwell-time theorem (multiple quadratic Lyapunov functions"
    if ev is not None:
        method += (", the file's V_q" if from_file else ", synthesized V_q")
        per = ", ".join(f"{e.name} {e.dwell_text} s > {ev.needed[e.name]:.3g} s"
                        for e in usable if e.name in ev.needed)
        c = ev.classic
        method += (f"; declared dwell > needed per switch: {per}; classic bound "
                   f"ln(mu)/lambda = {c['tau_needed']:.3g} s with lambda = "
                   f"{float(c['lambda']):.4g}, mu = {float(c['mu']):.4g}")
    method += "; exact re-check)"
    notes = ()
    if proved:
        notes = (DWELL_THEOREM, "every hypothesis was checked exactly: " + "; ".join(hyps),
                 f"W(t) <= exp(-c t) W(0) with c = {ev.rate:.4g} 1/s for every switching "
                 "signal that respects the declared dwell times")
    return LyapunovResult(
        mode=label, verdict="proved" if proved else "unknown",
        property="negative_definite" if proved else "none", method=method, vdot="",
        positive_definite="proved" if ev is not None or (
            first is not None and len(first.lambdas) == len(mats)) else "unknown",
        certificate=cert, tried=tuple(tried), seconds=time.perf_counter() - t0,
        lyapunov=_shown((ev or first).p, variables, center) if ev is not None or
        first is not None else "",
        notes=notes, obstacles=tuple(obstacles))


def common_switching_result(automaton, names, mats_list, variables, center, label, t0,
                            p, summary: dict, gaps=()) -> LyapunovResult:
    """``switched: common`` for modes with switching transitions, the common P found:
    proved stable under arbitrary switching once every reset is shown not to increase
    V (mu <= 1, exact) and every transition stays among the modes."""
    mats = dict(zip(names, mats_list))
    edges, edge_gaps = switching_edges(automaton, names, variables, center)
    gaps = list(gaps) + edge_gaps
    usable = [SwitchEdge(e.name, e.source, e.target, e.reset, Fraction(0), e.switching,
                         "any") for e in edges if e.reset is not None]
    ev = evaluate_dwell({m: p for m in names}, mats, usable)
    if not ev.ok:
        gaps += ev.failures
    proved = not gaps
    hyps = list(ev.hypotheses) + [_structure_hypothesis(names, edges)]
    cert = dict(_jsonable(summary))
    cert.update(_certificate(ev, usable, False))
    cert["hypotheses"] = hyps
    lam = min(ev.lambdas.values()) if ev.lambdas else None
    method = ("common quadratic Lyapunov function (LMI, exact re-check): stable under "
              "arbitrary switching" + (f", V falls like exp(-{float(lam):.4g} t) for every "
                                       "switching signal" if lam is not None else ""))
    return LyapunovResult(
        mode=label, verdict="proved" if proved else "unknown",
        property="negative_definite" if proved else "none", method=method, vdot="",
        positive_definite="proved", certificate=cert, seconds=time.perf_counter() - t0,
        lyapunov=str(syn.quadratic_expression(p, variables, center)),
        notes=(ARBITRARY_THEOREM, "every hypothesis was checked exactly: "
               + "; ".join(hyps)) if proved else (),
        obstacles=tuple(gaps))
