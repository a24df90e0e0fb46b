"""Symbolic checks of the paper's equations (sympy; no text is ever evaluated).

Every expression is built with the sympy API.  Symbols (ASCII, as in the sims):

* ``e`` lateral error, ``th`` the heading error theta-tilde, ``c`` the curvature c(s),
  ``v``, ``omega`` the unicycle's inputs, ``k1``, ``k2`` the gains of eq. (2);
* ``d`` the robot-target distance, ``thR`` theta-tilde_R (Fig. 4), ``vmax``, ``k3``
  the go-to-goal gains of eq. (3).

Sign conventions (those of ``sims/robot``): e > 0 to the left of the reference,
``th = theta - theta_ref``, ``thR = atan2(yt - y, xt - x) - theta`` (the bearing of the
target minus the heading).  The pure functions (``frenet_from_unicycle``, ``tt_vdot``,
...) return sympy expressions; the ``check_*`` functions turn them into
:class:`~paper_checks.outcome.CheckOutcome` s.
"""
from __future__ import annotations

__all__ = [
    "E", "TH", "C", "V", "OMEGA", "K1", "K2", "K3", "VMAX", "D", "THR", "T",
    "frenet_from_unicycle", "eq1_printed_rates", "tt_omega", "tt_vdot",
    "tt_heading_rate_on_zero_heading", "bearing_rate", "gg_inputs", "gg_heading_rate",
    "distance_rate", "gg_vdot", "heading_exact_solution", "time_exact_linear_phase",
    "delta_t1_paper", "eq8_derived", "eq8_printed", "eq8_lambertw", "norm_and_vtt",
    "norm_bound_that_holds", "file_gg_residuals", "file_tt_vdot",
    "check_eq1", "check_eq2", "check_tt_asymptotic", "check_eq5", "check_eq6",
    "check_eq6_sims", "check_vgg", "check_eq7", "check_delta_t1", "check_exponential_phase",
    "check_eq8", "check_delta_t2_worst", "check_norm_bound", "check_typo_eq1",
    "check_typo_eq3", "check_typo_eq4", "check_typo_eq6", "check_typo_delta",
    "check_typo_notation",
]

import dataclasses
import functools
import math

import numpy as np
import sympy as sp

from hybrid.expr import sinc

from .models import load_robot, parameter
from .outcome import DOES_NOT_HOLD, FAIL, statement, verdict

# ------------------------------------------------------------------ symbols
E, TH, C, V, OMEGA = sp.symbols("e th c v omega", real=True)
K1, K2, K3, VMAX = sp.symbols("k1 k2 k3 vmax", positive=True)
D = sp.Symbol("d", positive=True)
THR = sp.Symbol("thR", real=True)
T = sp.Symbol("t", nonnegative=True)
_X, _Y, _THETA, _XT, _YT = sp.symbols("x y theta xt yt", real=True)

#: The paper's threshold for "theta_R >> 0" and the end of its exponential phase.
THETA_A = math.radians(10.0)
THETA_B = math.radians(1.0)


def _is_zero(expr: sp.Expr) -> bool:
    return sp.simplify(expr) == 0


def _s(expr) -> str:
    return sp.sstr(expr)


# ------------------------------------------------------------------ eq. (1)
@functools.lru_cache(maxsize=None)
def frenet_from_unicycle() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Derive (s', e', th') from the Cartesian unicycle x' = v cos(theta),
    y' = v sin(theta), theta' = omega.

    The robot is at p = r(s) + e n(s) on a reference r(s) with unit tangent
    (cos theta_r, sin theta_r), left normal n = (-sin theta_r, cos theta_r) and
    curvature c = d theta_r/ds; its heading is theta = theta_r(s) + th.  The chain rule
    is done by sympy on undefined functions; the three equations are solved for the
    rates.

    Returns
    -------
    (sdot, edot, thdot) : expressions in e, th, c, v, omega.
    """
    t = sp.Symbol("tau", real=True)
    s_f, e_f, th_f = (sp.Function(n)(t) for n in ("s", "e", "th"))
    X, Y, thr, c = (sp.Function(n) for n in ("X", "Y", "theta_r", "c"))
    p = (X(s_f) - e_f * sp.sin(thr(s_f)), Y(s_f) + e_f * sp.cos(thr(s_f)))
    heading = thr(s_f) + th_f
    geometry = {sp.Derivative(X(s_f), s_f): sp.cos(thr(s_f)),
                sp.Derivative(Y(s_f), s_f): sp.sin(thr(s_f)),
                sp.Derivative(thr(s_f), s_f): c(s_f)}
    sd, ed, thd, thr_v = sp.symbols("sdot edot thdot theta_ref", real=True)
    rates = {sp.Derivative(s_f, t): sd, sp.Derivative(e_f, t): ed,
             sp.Derivative(th_f, t): thd}
    values = {thr(s_f): thr_v, c(s_f): C, e_f: E, th_f: TH}

    def instant(expr):
        return expr.subs(geometry).subs(rates).subs(values)
    eqs = [instant(sp.diff(p[0], t)) - V * sp.cos(instant(heading)),
           instant(sp.diff(p[1], t)) - V * sp.sin(instant(heading)),
           instant(sp.diff(heading, t)) - OMEGA]
    sol = sp.solve(eqs, [sd, ed, thd], dict=True)[0]
    out = []
    for k in (sd, ed, thd):
        out.append(sp.simplify(sp.expand_trig(sol[k])))
    return tuple(out)


def eq1_printed_rates(theta: sp.Expr = TH) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Eq. (1) as printed, with the angle ``theta`` in cos/sin (the paper prints
    theta; the state is theta-tilde): (s', e', th')."""
    sdot = V * sp.cos(theta) / (1 - E * C)
    return sdot, V * sp.sin(theta), OMEGA - sdot * C


# ------------------------------------------------------------------ eq. (2)
def tt_omega() -> sp.Expr:
    """omega of eq. (2) with v = K (here the symbol v)."""
    return (-K1 * V * E * sp.sin(TH) / TH - K2 * sp.Abs(V) * TH
            + C * V * sp.cos(TH) / (1 - E * C))


@functools.lru_cache(maxsize=None)
def tt_vdot() -> sp.Expr:
    """dV_TT/dt along eq. (1) with eq. (2), V_TT = k1 e^2/2 + th^2/2 (simplified)."""
    sdot, edot, thdot = eq1_printed_rates(TH)
    thdot = thdot.subs(OMEGA, tt_omega())
    vtt = K1 * E**2 / 2 + TH**2 / 2
    return sp.simplify(sp.diff(vtt, E) * edot + sp.diff(vtt, TH) * thdot)


def tt_heading_rate_on_zero_heading() -> sp.Expr:
    """th' on the set {th = 0} (the limit th -> 0 of eq. (1) with eq. (2))."""
    thdot = eq1_printed_rates(TH)[2].subs(OMEGA, tt_omega())
    return sp.simplify(sp.limit(thdot, TH, 0))


# ------------------------------------------------------------------ eqs. (3), (5)-(7)
def _unicycle_rate(expr: sp.Expr, v: sp.Expr = V, omega: sp.Expr = OMEGA) -> sp.Expr:
    return (sp.diff(expr, _X) * v * sp.cos(_THETA) + sp.diff(expr, _Y) * v * sp.sin(_THETA)
            + sp.diff(expr, _THETA) * omega)


@functools.lru_cache(maxsize=None)
def bearing_rate(convention: str = "bearing-heading") -> sp.Expr:
    """theta-tilde_R' along the unicycle, in (thR, d, v, omega).

    Parameters
    ----------
    convention : {"bearing-heading", "heading-bearing"}
        thR = atan2(yt - y, xt - x) - theta (the sims, Fig. 4), or its negative.

    Returns
    -------
    sympy.Expr
        v sin(thR)/d - omega for the first convention; omega + v sin(thR)/d for the
        second.
    """
    bearing = sp.atan2(_YT - _Y, _XT - _X)
    sign = {"bearing-heading": 1, "heading-bearing": -1}[convention]
    rate = _unicycle_rate(sign * (bearing - _THETA))
    # The target seen from the robot: xt - x = d cos(theta + thR) (sign convention).
    target = {_XT: _X + D * sp.cos(_THETA + sign * THR), _YT: _Y + D * sp.sin(_THETA + sign * THR)}
    return sp.simplify(rate.subs(target))


def gg_inputs(angle_v: sp.Expr = THR, angle_w: sp.Expr = THR) -> tuple[sp.Expr, sp.Expr]:
    """(v, omega) of eq. (3) with the angle ``angle_v`` in v and ``angle_w`` in omega
    (the paper writes theta_R in v and theta-tilde_R in omega); 1 + |d| = 1 + d."""
    v = VMAX / (1 + sp.Abs(D)) * D * sp.cos(angle_v)
    w = VMAX / (1 + sp.Abs(D)) * sp.cos(angle_w) * sp.sin(angle_w) + K2 * sp.tanh(K3 * angle_w)
    return sp.simplify(v), sp.simplify(w)


@functools.lru_cache(maxsize=None)
def gg_heading_rate(convention: str = "bearing-heading",
                    angle_v: sp.Expr = THR) -> sp.Expr:
    """thR' with eq. (3) substituted in eq. (5) (in the given convention)."""
    v, w = gg_inputs(angle_v, THR)
    return sp.simplify(bearing_rate(convention).subs({V: v, OMEGA: w}))


@functools.lru_cache(maxsize=None)
def distance_rate(with_eq3: bool = True) -> sp.Expr:
    """d' along the unicycle: -v cos(thR), and with eq. (3) the right side of eq. (7)."""
    dist = sp.sqrt((_XT - _X)**2 + (_YT - _Y)**2)
    rate = _unicycle_rate(dist)
    target = {_XT: _X + D * sp.cos(_THETA + THR), _YT: _Y + D * sp.sin(_THETA + THR)}
    rate = sp.simplify(rate.subs(target))
    if with_eq3:
        rate = sp.simplify(rate.subs(V, gg_inputs()[0]))
    return rate


def gg_vdot() -> sp.Expr:
    """dV_GG/dt, V_GG = thR^2/2 + d^2/2, along eqs. (6) and (7)."""
    return sp.expand(THR * gg_heading_rate() + D * distance_rate())


# ------------------------------------------------------------------ Delta t1, eq. (8)
def heading_exact_solution(phi0: sp.Expr | None = None) -> sp.Expr:
    """thR(t) solving eq. (6) exactly: sinh(k3 thR(t)) = sinh(k3 thR(0)) exp(-k2 k3 t)."""
    phi0 = sp.Symbol("thR0", positive=True) if phi0 is None else phi0
    return sp.asinh(sp.sinh(K3 * phi0) * sp.exp(-K2 * K3 * T)) / K3


def time_exact_linear_phase(phi0: float, phi1: float, k2: float, k3: float) -> float:
    """Exact time of eq. (6) from thR = phi0 down to phi1 (0 < phi1 <= phi0)."""
    return math.log(math.sinh(k3 * phi0) / math.sinh(k3 * phi1)) / (k2 * k3)


def delta_t1_paper(phi0: float, phi1: float, k2: float, eps1: float) -> float:
    """The paper's delta t1 = (thR(t) - thR(t0))/(-k2 (1 - eps1))."""
    return (phi1 - phi0) / (-k2 * (1 - eps1))


_D0, _DF, _A = sp.symbols("d0 d_t a", positive=True)


def eq8_derived() -> sp.Expr:
    """Time for d' = -a d/(1 + d) (a = vmax (1 - eps2)) to go from d0 to d_t,
    by separation of variables: int (1 + d)/d dd = -a t."""
    u = sp.Symbol("u", positive=True)
    integral = sp.integrate((1 + u) / u, (u, _D0, _DF))
    return sp.simplify(integral / (-_A))


def eq8_printed() -> sp.Expr:
    """Eq. (8) as printed: (ln d(t) + d(t) - ln d(t0) - d(t0))/(-vmax (1 - eps2))."""
    return (sp.log(_DF) + _DF - sp.log(_D0) - _D0) / (-_A)


def eq8_lambertw() -> tuple[sp.Expr, bool]:
    """d(t) from sympy's dsolve of d' = -a d/(1 + d), d(0) = d0, and checkodesol."""
    f = sp.Function("dist")
    ode = sp.Eq(f(T).diff(T), -_A * f(T) / (1 + f(T)))
    sol = sp.dsolve(ode, f(T), ics={f(0): _D0})
    ok, _ = sp.checkodesol(ode, sol)
    return sol.rhs, bool(ok)


# ------------------------------------------------------------------ ||x_TT|| <= V_TT
def norm_and_vtt(e: float, th: float, k1: float) -> tuple[float, float]:
    """(||x_TT||, V_TT) at (e, th): sqrt(e^2 + th^2) and k1 e^2/2 + th^2/2."""
    return math.hypot(e, th), k1 * e**2 / 2 + th**2 / 2


def norm_bound_that_holds() -> bool:
    """Whether V_TT - m ||x||^2/2 >= 0 with m = min(k1, 1), in both cases.

    k1 >= 1 (m = 1) is written k1 = 1 + q, k1 < 1 (m = k1) is written k1 = 1 - q, with
    q >= 0; the difference is then a diagonal quadratic form in (e, th) whose
    coefficients sympy must find non-negative.  Hence ||x_TT||^2 <= 2 V_TT/min(k1, 1).
    """
    q = sp.Symbol("q", nonnegative=True)
    vtt = K1 * E**2 / 2 + TH**2 / 2
    for m, k1 in ((1, 1 + q), (K1, 1 - q)):
        rest = sp.expand((vtt - m * (E**2 + TH**2) / 2).subs(K1, k1))
        ce, ct = rest.coeff(E, 2), rest.coeff(TH, 2)
        if sp.expand(rest - ce * E**2 - ct * TH**2) != 0:
            return False
        if not (sp.simplify(ce).is_nonnegative and sp.simplify(ct).is_nonnegative):
            return False
    return True


# ------------------------------------------------------------------ the sims' files
def _lie(a, mode: str, expr: sp.Expr) -> sp.Expr:
    state = [a.symbols[n] for n in a.state]
    flow = [a.expand(f) for f in a.mode(mode).flow]
    expr = a.expand(expr)
    return sum(sp.diff(expr, s) * f for s, f in zip(state, flow))


@functools.lru_cache(maxsize=None)
def file_gg_residuals(name: str) -> tuple[sp.Expr, sp.Expr]:
    """Residuals thR' + k2 tanh(k3 thR) and d' + vmax d cos^2(thR)/(1 + d) of the GG
    flow of ``sims/robot/<name>.yaml`` (symbolic; zero when the file implements
    eqs. (6) and (7)).

    The file's let ``thR`` is replaced by a symbol phi after differentiation, and the
    target by P_t = p + d (cos(theta + phi), sin(theta + phi)) -- the definition of
    phi and d, up to the 2 pi of ``wrap``.
    """
    a = load_robot(name)
    sym = a.symbols
    x, y, theta = (sym[n] for n in a.state)
    xt, yt = sym["xt"], sym["yt"]
    k2, k3, vmax = sym["k2"], sym["k3"], sym["vmax"]
    thr_e = a.expand(sym["thR"])
    d_e = a.expand(sym["d"])
    phi, dist = sp.Symbol("phi", real=True), sp.Symbol("dd", positive=True)
    target = {xt: x + dist * sp.cos(theta + phi), yt: y + dist * sp.sin(theta + phi)}
    r6 = (_lie(a, "GG", sym["thR"]) + k2 * sp.tanh(k3 * thr_e)).xreplace({thr_e: phi})
    r7 = (_lie(a, "GG", sym["d"]) + vmax * d_e * sp.cos(thr_e)**2 / (1 + d_e)
          ).xreplace({thr_e: phi})
    return sp.simplify(r6.subs(target)), sp.simplify(r7.subs(target))


@functools.lru_cache(maxsize=None)
def file_tt_vdot(name: str) -> sp.Expr:
    """dV_TT/dt along the TT flow of ``sims/robot/<name>.yaml``, in (phi = th, ...).

    Straight reference (three_mode, hard_switching): th = wrap(theta) is replaced by
    phi, theta by phi.  Circle (circular): x = rho cos(psi), y = rho sin(psi) and
    theta = phi + psi + pi/2 (th = phi), c = 1/Rc.
    """
    a = load_robot(name)
    sym = a.symbols
    x, y, theta = (sym[n] for n in a.state)
    vdot = _lie(a, "TT", a.mode("TT").lyapunov)
    th_e = a.expand(sym["th"])
    phi = sp.Symbol("phi", real=True)
    vdot = vdot.xreplace({th_e: phi})
    if "Rc" in a.parameter_dict:
        rho, psi = sp.Symbol("rho", positive=True), sp.Symbol("psi", real=True)
        vdot = vdot.subs({x: rho * sp.cos(psi), y: rho * sp.sin(psi)})
        vdot = vdot.subs(theta, phi + psi + sp.pi / 2).subs(sym["c"], 1 / sym["Rc"])
    else:
        vdot = vdot.subs(theta, phi)
    vdot = vdot.replace(sinc, lambda u: sp.sin(u) / u)
    return sp.simplify(vdot)


# ================================================================== the checks
_K = {"k1": lambda: parameter("three_mode", "k1"), "k2": lambda: parameter("three_mode", "k2"),
      "k3": lambda: parameter("three_mode", "k3"), "vmax": lambda: parameter("three_mode", "vmax")}


def _p(key: str) -> float:
    return _K[key]()


@statement("eq. (1)",
           "s' = v cos(theta)/(1 - e c(s)), e' = v sin(theta), theta~' = omega - s' c(s) "
           "(\"the well-known equations\" of the unicycle in the Frenet frame)")
def check_eq1(ctx=None):
    """Eq. (1) derived from the Cartesian unicycle; numerically on the circular run."""
    sdot, edot, thdot = frenet_from_unicycle()
    want = (V * sp.cos(TH) / (1 - E * C), V * sp.sin(TH), OMEGA - C * V * sp.cos(TH) / (1 - E * C))
    ok = all(_is_zero(a - b) for a, b in zip((sdot, edot, thdot), want))
    found = (f"derived from x' = v cos(theta), y' = v sin(theta), theta' = omega with "
             f"p = r(s) + e n(s), theta = theta_r(s) + th: s' = {_s(sdot)}, e' = {_s(edot)}, "
             f"th' = omega + ({_s(sp.simplify(thdot - OMEGA))}) = omega - c s'; equal to "
             "eq. (1) with theta read as th (theta~) and "
             "e > 0 on the side of the centre of curvature (1 - e c)")
    if ctx is not None:
        res = ctx.frenet_residual
        found += (f"; along the simulated circular run (TT segments, {res['points']} points, "
                  f"Frenet errors from sims.robot.geometry.frenet_circle, central differences): "
                  f"max |e' - v sin th| = {res['e']:.1e}, max |s' - v cos th/(1 - e c)| = "
                  f"{res['s']:.1e}, max |th' - (omega - c s')| = {res['th']:.1e}")
        ok &= max(res["e"], res["s"], res["th"]) < 1e-4
    return found, verdict(ok)


@statement("eq. (2)",
           "omega = -k1 v e sin(theta~)/theta~ - k2 |v| theta~ + c(s) v cos(theta~)/(1 - e c(s)): "
           "\"Its candidate Lyapunov function V_TT = k1 e^2/2 + theta~^2/2 has a decreasing "
           "time derivative\"")
def check_eq2(ctx=None):
    """V_TT-dot along eqs. (1)-(2) is -k2 |v| th^2 (symbolic; and in the sims' files)."""
    vdot = tt_vdot()
    target = -K2 * sp.Abs(V) * TH**2
    ok = _is_zero(vdot - target)
    found = f"dV_TT/dt = {_s(vdot)} (th = theta~) for any curvature c"
    files = []
    for name in ("three_mode", "circular"):
        fv = file_tt_vdot(name)
        sym = load_robot(name).symbols
        want = -sym["k2"] * sp.Abs(sym["K"]) * sp.Symbol("phi", real=True)**2
        good = _is_zero(fv - want)
        ok &= good
        files.append(f"{name}.yaml TT: {_s(fv)} (phi = th){'' if good else ' MISMATCH'}")
    return found + "; the sims' TT flows: " + "; ".join(files), verdict(ok)


@statement("Section II-B",
           "\"This controller asymptotically stabilizes (e = 0, theta~ = 0) provided that "
           "the robot is not on the singular point e = 1/c(s).\"")
def check_tt_asymptotic(ctx=None):
    """V_TT-dot is only semidefinite; what LaSalle/Barbalat need for the claim."""
    vdot = tt_vdot()
    zero_at = vdot.subs({TH: 0, E: sp.Rational(1, 2)})
    v_there = (K1 * E**2 / 2 + TH**2 / 2).subs({TH: 0, E: sp.Rational(1, 2)})
    on_zero = tt_heading_rate_on_zero_heading()
    ok = zero_at == 0 and _is_zero(on_zero + K1 * V * E)
    found = (f"V_TT-dot = {_s(vdot)} is only negative SEMIdefinite: it vanishes on the whole "
             f"line th = 0 (e.g. e = 1/2, th = 0: V_TT = {_s(v_there)} > 0, V_TT-dot = 0). "
             f"Asymptotic stability needs LaSalle/Barbalat: on {{th = 0}}, th' = {_s(on_zero)}, "
             "so th stays 0 only if e = 0 -- this needs v = K != 0, sin(th)/th read as "
             "sinc (defined at 0), and e kept away from 1/c(s) along the whole motion, not "
             "just at the start: the sublevel set V_TT <= V_TT(0) gives |e| <= "
             "sqrt(2 V_TT(0)/k1), so V_TT(0) < k1/(2 max c^2) suffices; with c(s(t)) "
             "varying the closed loop is time-varying in (e, th) and Barbalat's lemma "
             "(bounded c, c') replaces LaSalle")
    try:
        from verify.lyapunov import check_lyapunov
        a = load_robot("three_mode")
        res = check_lyapunov(dataclasses.replace(a, checks={"lyapunov": {
            "modes": ["TT"], "free": ["x"],
            "domains": {"TT": {"x": [-5, 45], "y": [-2, 2], "theta": [-3, 3]}}}}))[0]
        found += (f"; verify.lyapunov on three_mode.yaml TT: {res.verdict}, "
                  f"{res.property.replace('_', ' ')} ({res.method}), V-dot = {res.vdot}, "
                  f"LaSalle {res.lasalle}")
        ok &= res.verdict == "proved" and res.property == "negative_semidefinite" and \
            (res.lasalle or "").startswith("shown")
        # the circle, with the file's own checks.lyapunov options (information only)
        from verify.lyapunov import lyapunov_options
        circ = load_robot("circular")
        rc = check_lyapunov(circ, dataclasses.replace(lyapunov_options(circ), modes=("TT",)))[0]
        found += (f"; on circular.yaml TT (the file's checks.lyapunov options): {rc.verdict}, "
                  f"{rc.property.replace('_', ' ')}, V-dot = {rc.vdot}, LaSalle "
                  f"{(rc.lasalle or 'none').split(':')[0]}")
    except ImportError:  # pragma: no cover - the analyzer is part of the project
        found += "; verify.lyapunov not available"
    return found, verdict(ok)


@statement("eq. (5)",
           "\"According to (cf. Figure 4) we get the simple equation of the derivative "
           "theta~_R: theta~_R' = v sin(theta~_R)/d - omega\"")
def check_eq5(ctx=None):
    """Eq. (5) from the geometry of Fig. 4, and the sign convention it needs."""
    a_rate = bearing_rate("bearing-heading")
    b_rate = bearing_rate("heading-bearing")
    ok = _is_zero(a_rate - (V * sp.sin(THR) / D - OMEGA))
    found = (f"with thR = atan2(yt - y, xt - x) - theta (bearing of P_t minus heading, "
             f"the sims' convention): thR' = {_s(a_rate)} = eq. (5); with the opposite sign "
             f"thR = theta - bearing: thR' = {_s(b_rate)}, not eq. (5). Singular at d = 0 "
             "(the paper: 'd ~ 0 but d != 0')")
    return found, verdict(ok)


@statement("eq. (6)",
           "\"By replacing v and omega from (3) in (5) we get: theta~_R = -k2 tanh(k3 theta~_R)\" "
           "(read with the dot: theta~_R' = -k2 tanh(k3 theta~_R))")
def check_eq6(ctx=None):
    """(3) in (5) gives (6) in the bearing-minus-heading convention only."""
    rate = gg_heading_rate("bearing-heading")
    ok = _is_zero(rate + K2 * sp.tanh(K3 * THR))
    wrong = gg_heading_rate("heading-bearing")
    num = {K2: _p("k2"), K3: _p("k3"), VMAX: _p("vmax"), D: 1.0, THR: 0.5}
    found = (f"eq. (5) with eq. (3): thR' = {_s(rate)}: v sin(thR)/d = vmax cos(thR) sin(thR)/"
             "(1 + d) cancels the first term of omega exactly, so thR' = -k2 tanh(k3 thR), "
             "independent of d, as the paper says -- but only in the convention "
             "thR = atan2(yt - y, xt - x) - theta, d >= 0 (|d| = d). With thR = theta - "
             f"bearing the cos*sin terms add instead: thR' = {_s(wrong)} (at thR = 0.5, d = 1 "
             f"with the sims' gains: {float(wrong.subs(num)):+.3f} rad/s instead of "
             f"{float((-K2 * sp.tanh(K3 * THR)).subs(num)):+.3f}: unstable)")
    return found, verdict(ok)


@statement("eqs. (6), (7) in the sims",
           "the GG flow of the robot files is eq. (3) (thR = wrap(atan2(yt - y, xt - x) - "
           "theta)), hence obeys eqs. (6) and (7)")
def check_eq6_sims(ctx=None):
    """The files' GG flows satisfy (6) and (7) identically (symbolic, from the YAML)."""
    parts, ok = [], True
    for name in ("three_mode", "circular"):
        r6, r7 = file_gg_residuals(name)
        ok &= r6 == 0 and r7 == 0
        parts.append(f"{name}.yaml: thR' + k2 tanh(k3 thR) = {_s(r6)}, "
                     f"d' + vmax d cos^2(thR)/(1 + d) = {_s(r7)}")
    found = ("Lie derivatives of the files' lets thR and d along the GG flow, simplified "
             "with P_t = p + d (cos(theta + thR), sin(theta + thR)): " + "; ".join(parts))
    return found, verdict(ok)


@statement("Section III-B",
           "\"Its time derivative V_GG' is negative for all (d, theta~_R) != (0, 0) ... "
           "V_GG = theta~_R^2/2 + d^2/2\"")
def check_vgg(ctx=None):
    """V_GG-dot = -k2 thR tanh(k3 thR) - vmax d^2 cos^2(thR)/(1 + d) < 0 off the origin."""
    vdot = gg_vdot()
    want = -K2 * THR * sp.tanh(K3 * THR) - VMAX * D**2 * sp.cos(THR)**2 / (1 + D)
    ok = _is_zero(vdot - want)
    # both terms <= 0; zero iff thR = 0 (x tanh(k3 x) > 0 for x != 0) and then d = 0
    zero_thr = sp.simplify(vdot.subs(THR, 0))
    f = sp.lambdify((D, THR), vdot.subs({K2: _p("k2"), K3: _p("k3"), VMAX: _p("vmax")}), "numpy")
    dd, tt = np.meshgrid(np.linspace(0, 5, 401), np.linspace(-np.pi, np.pi, 721))
    vals = f(dd, tt)
    away = np.hypot(dd, tt) >= 1e-2
    worst = float(vals[away].max())
    ok &= worst < 0 and zero_thr == -VMAX * D**2 / (1 + D)
    found = (f"V_GG-dot = {_s(vdot)}: a sum of -k2 thR tanh(k3 thR) (< 0 for thR != 0, tanh "
             f"odd and increasing) and -vmax d^2 cos^2(thR)/(1 + d) (<= 0); at thR = 0 it is "
             f"{_s(zero_thr)} < 0 for d > 0, so V_GG-dot < 0 for (d, thR) != (0, 0), d >= 0. "
             f"Grid d in [0, 5], thR in [-pi, pi] (sims' gains), away from the origin: "
             f"max V_GG-dot = {worst:.3g}")
    try:
        from verify.lyapunov import check_lyapunov
        a = load_robot("three_mode")
        res = check_lyapunov(dataclasses.replace(a, checks={"lyapunov": {
            "modes": ["GG"], "coordinates": {"GG": {
                "error": {"d": "d", "thR": "thR"},
                "inverse": {"x": "xt - d*cos(theta + thR)", "y": "yt - d*sin(theta + thR)"},
                "lyapunov": "d**2/2 + thR**2/2", "equilibrium": {"d": 0, "thR": 0},
                "domain": {"d": [0, 4], "thR": [-3, 3]}}}}}))[0]
        found += (f"; verify.lyapunov on three_mode.yaml GG in (d, thR): {res.verdict}, "
                  f"{res.property.replace('_', ' ')} ({res.method}), V-dot = {res.vdot}")
        ok &= res.verdict == "proved" and res.property == "negative_definite"
    except ImportError:  # pragma: no cover
        found += "; verify.lyapunov not available"
    found += (". Note: V_GG is discontinuous where thR wraps at +-pi; since |thR| only "
              "decreases (eq. (6)) the wrap is never crossed")
    return found, verdict(ok)


@statement("eq. (7)",
           "d' = -v cos(theta~_R) = -vmax d cos^2(theta~_R)/(1 + d)")
def check_eq7(ctx=None):
    """Eq. (7) from the geometry and eq. (3)."""
    plain = distance_rate(with_eq3=False)
    full = distance_rate(with_eq3=True)
    ok = _is_zero(plain + V * sp.cos(THR)) and \
        _is_zero(full + VMAX * D * sp.cos(THR)**2 / (1 + D))
    found = (f"d = |P_t - p|: d' = {_s(plain)}; with v of eq. (3): d' = {_s(full)} "
             "(1 + |d| of eq. (3) is 1 + d of eq. (7): d >= 0)")
    return found, verdict(ok)


@statement("Section III-C, Delta t1",
           "\"tanh(k theta~_R) -> 1 for every angle theta~_R >> 0 ... theta~_R >> 0 if "
           "theta~_R > 10 deg ... theta~_R' ~ -k2 (1 - eps1) ... delta t1 = (theta~_R(t) - "
           "theta~_R(t0))/(-k2 (1 - eps1))\"")
def check_delta_t1(ctx=None):
    """The exact solution of (6) and the paper's linear-phase time."""
    phi = heading_exact_solution()
    phi0 = sp.Symbol("thR0", positive=True)
    residual = sp.simplify(sp.diff(phi, T) + K2 * sp.tanh(K3 * phi))
    # sinh is injective: thR(0) = thR0 iff sinh(k3 thR(0)) = sinh(k3 thR0)
    initial = sp.simplify(sp.sinh(K3 * phi.subs(T, 0)) - sp.sinh(K3 * phi0))
    k2, k3 = _p("k2"), _p("k3")
    eps1 = 1 - math.tanh(k3 * THETA_A)
    exact = time_exact_linear_phase(math.pi, THETA_A, k2, k3)
    paper = delta_t1_paper(math.pi, THETA_A, k2, eps1)
    paper0 = delta_t1_paper(math.pi, THETA_A, k2, 0.0)
    k3_needed = math.atanh(0.99) / THETA_A
    ok = residual == 0 and initial == 0 and paper >= exact >= paper0
    found = (f"exact solution of eq. (6): thR(t) = {_s(phi)} (sinh(k3 thR(t)) = "
             f"sinh(k3 thR0) exp(-k2 k3 t)); sympy: thR' + k2 tanh(k3 thR) = {_s(residual)}, "
             f"sinh(k3 thR(0)) - sinh(k3 thR0) = {_s(initial)}. From thR0 = pi down to 10 deg with the sims' "
             f"k2 = {k2:g}, k3 = {k3:g}: exact {exact:.4f} s; the paper's delta t1 with "
             f"eps1 = 1 - tanh(k3 * 10 deg) = {eps1:.3f}: {paper:.4f} s, an upper bound "
             f"(tanh >= 1 - eps1 above 10 deg); with eps1 -> 0 ('eps1 << 1'): {paper0:.4f} s, "
             f"below the exact time (not a bound). eps1 << 1 is not true for k3 = {k3:g} "
             f"(eps1 = {eps1:.2f}); eps1 <= 0.01 at 10 deg needs k3 >= {k3_needed:.1f}")
    return found, verdict(ok)


@statement("Section III-C, exponential phase",
           "\"tanh(k3 theta_R) = k3 theta_R ... theta~_R(t2) = theta~_R(t1) e^{-k2 k3 (t2 - t1)}. "
           "It means that theta~_R is exponentially decreasing.\"")
def check_exponential_phase(ctx=None):
    """Linearised versus exact decay below 10 degrees."""
    k2, k3 = _p("k2"), _p("k3")
    exact = time_exact_linear_phase(THETA_A, THETA_B, k2, k3)
    linear = math.log(THETA_A / THETA_B) / (k2 * k3)
    factor = math.sinh(k3 * THETA_A) / (k3 * THETA_A)
    # exact thR(t) >= linearised for every t > 0 (tanh(u) <= u): sample
    ts = np.linspace(0, 3, 301)
    ex = np.arcsinh(np.sinh(k3 * THETA_A) * np.exp(-k2 * k3 * ts)) / k3
    lin = THETA_A * np.exp(-k2 * k3 * ts)
    ok = bool(np.all(ex >= lin - 1e-15)) and exact > linear and \
        abs(ex[-1] / lin[-1] - factor) < 1e-6 * factor
    found = (f"exact: sinh(k3 thR(t)) = sinh(k3 thR(t1)) e^(-k2 k3 (t - t1)), so thR decays "
             f"exponentially at the rate k2 k3 = {k2 * k3:g} 1/s, as claimed, but more slowly "
             f"than the linearised law (tanh(u) <= u): from 10 deg the exact thR stays above "
             f"thR(t1) e^(-k2 k3 (t - t1)) and their ratio tends to sinh(k3 thR(t1))/(k3 thR(t1)) "
             f"= {factor:.4f}. 10 deg -> 1 deg: exact {exact:.4f} s, linearised {linear:.4f} s "
             f"({100 * (exact - linear) / exact:.1f} % short): an approximation from below, "
             "so the paper's Delta t1 is not a rigorous bound")
    return found, verdict(ok)


@statement("eq. (8)",
           "\"After Delta t1, ... cos^2(theta~_R) = 1 - eps2 ... d' = -vmax d (1 - eps2)/(1 + d) "
           "... The solution of this differential equation gives Delta t2 = (ln(d(t)) + d(t) - "
           "ln(d(t0)) - d(t0))/(-vmax (1 - eps2))\"")
def check_eq8(ctx=None):
    """Eq. (8) solves (7) with cos^2 = 1 - eps2; its distance to the exact time."""
    derived = eq8_derived()
    printed = eq8_printed()
    same = _is_zero(derived - printed)
    sol, checked = eq8_lambertw()
    from verify.convergence import go_to_goal_exact, paper_bound
    k2, k3, vmax = _p("k2"), _p("k3"), _p("vmax")
    dmin = parameter("three_mode", "dmin")
    rows, ok_rows = [], True
    eps2 = 1 - math.cos(THETA_B)**2
    small_err, large_over = 0.0, True
    for deg in (0.0, 1.0, 10.0, 90.0, 180.0):
        th0 = math.radians(deg)
        exact = go_to_goal_exact(2.0, th0, dmin, vmax, k2, k3)
        eq8 = float(printed.subs({_DF: dmin, _D0: 2.0, _A: vmax * (1 - eps2)}))
        total, info = paper_bound(2.0, th0, dmin, vmax, k2, k3)
        rows.append(f"thR0 = {deg:g} deg: exact {exact:.4f} s, eq. (8) alone {eq8:.4f} s, "
                    f"Delta t1 + eq. (8) {total:.4f} s")
        ok_rows &= math.isfinite(exact) and exact > 0
        if deg <= 10:
            small_err = max(small_err, abs(eq8 - exact) / exact)
        else:
            large_over &= total > exact > eq8
    ok = same and checked and ok_rows
    found = (f"separation of variables: int_(d0)^(d_t) (1 + u)/u du / (-a) = {_s(derived)}, "
             f"a = vmax (1 - eps2); printed (8) minus derived = {_s(sp.simplify(printed - derived))}: "
             f"the printed sign and ordering are right (numerator and denominator both "
             f"negative). sympy dsolve: d(t) = {_s(sol)} (checkodesol: {checked}). Distance to "
             f"the exact time (cos^2 thR(t) from the exact thR(t), verify.convergence."
             f"go_to_goal_exact), d0 = 2 m -> dmin = {dmin:g} m, eps2 = 1 - cos^2(1 deg): "
             + "; ".join(rows)
             + f". For thR0 <= 10 deg eq. (8) is within {100 * small_err:.2f} % of the exact "
             "time; for larger thR0 eq. (8) alone is "
             + ("short and Delta t1 + eq. (8) exceeds the exact time" if large_over else
                "not consistently above or below the exact time"))
    return found, verdict(ok)


@statement("Section III-C, worst-case Delta t2",
           "\"max(Delta t2) ... = (ln(inf(1/c(s))/sin(Phi)) + inf(1/c(s))/sin(Phi) - "
           "ln(d(Delta t1)) - d(Delta t1))/(-vmax (1 - eps2)) ... Delta t2 is then finite too\"")
def check_delta_t2_worst(ctx=None):
    """The worst-case formula is finite; for the sims it is negative (read as 0)."""
    rc = parameter("circular", "Rc")
    vmax = parameter("circular", "vmax")
    eps2 = 1 - math.cos(THETA_B)**2
    if ctx is not None:
        d1 = max(e.d0 for e in ctx.gg("circular")[0])   # largest GG start distance
    else:
        d1 = parameter("circular", "R2") + parameter("circular", "eps")
    target = rc / 1.0  # sin(Phi) <= 1: the smallest target distance
    value = float(eq8_printed().subs({_DF: target, _D0: d1, _A: vmax * (1 - eps2)}))
    ok = math.isfinite(value) and value < 0
    found = (f"finite whenever c(s) != 0 and sin(Phi) != 0 (as the paper says). For the "
             f"circular reference e_delta = inf(1/c) = Rc = {rc:g} m, so the target distance "
             f"e_delta/sin(Phi) >= {target:g} m exceeds the GG start distance (<= {d1:.3f} m): the "
             f"formula gives {value:.3f} s < 0, i.e. Delta t2 = max(0, ...) = 0 -- the "
             "singularity never delays the switch back; for the straight line c = 0 and the "
             "formula is undefined (the paper: switching can occur everywhere)")
    return found, verdict(ok)


@statement("Section III-C, ||x_TT|| <= V_TT",
           "\"note that ||x_TT(t_k)|| <= V_TT (for every k1 >= 1 (cf. Subsection II-B)\"")
def check_norm_bound(ctx=None):
    """||x_TT|| <= V_TT fails for small errors; what holds instead."""
    k1 = _p("k1")
    norm, vtt = norm_and_vtt(0.1, 0.1, k1)
    norm1, vtt1 = norm_and_vtt(0.1, 0.1, 1.0)
    holds = norm_bound_that_holds()
    r = sp.Symbol("r", positive=True)
    crossing = sp.solve(sp.Eq((K1 + 1) * r**2 / 2, sp.sqrt(2) * r), r)
    found = (f"DOES NOT HOLD for small errors: e = th = 0.1 with the sims' k1 = {k1:g}: "
             f"||x_TT|| = {norm:.4f} > V_TT = {vtt:.4f} (k1 = 1: {norm1:.4f} > {vtt1:.4f}); "
             f"V_TT is quadratic and ||x|| linear, so for every k1 it fails near the origin "
             f"(on e = th = r: for r < {_s(crossing[0])}). What holds: "
             f"V_TT >= min(k1, 1) ||x_TT||^2/2, i.e. ||x_TT||^2 <= 2 V_TT/min(k1, 1) "
             f"(sympy: V_TT - min(k1, 1)||x||^2/2 is a non-negative quadratic form: {holds})")
    ok = norm > vtt and norm1 > vtt1 and holds
    if ctx is not None:
        for t, e, th, v in ctx.tt_switch_ins[1:]:
            found += (f"; simulated switch into TT at t = {t:.3f} s: ||x_TT|| = "
                      f"{math.hypot(e, th):.4f} vs V_TT = {v:.4f}"
                      f"{' (fails)' if math.hypot(e, th) > v else ''}")
    return found, DOES_NOT_HOLD if ok else FAIL


@statement("typo, eq. (1)",
           "eq. (1) as printed: s' = v cos(theta)/(1 - e c(s)), e' = v sin(theta), with "
           "theta (not theta~) in the cosine and sine")
def check_typo_eq1(ctx=None):
    """Eq. (1) with the absolute heading theta is wrong for a reference not along x."""
    thr = sp.pi / 2
    printed = eq1_printed_rates(thr + TH)
    derived = frenet_from_unicycle()
    at = {TH: 0, V: 1, E: 0, C: 0}
    p_e, d_e = printed[1].subs(at), derived[1].subs(at)
    found = (f"with the state theta~ the angle must be theta~ = theta - theta_r(s): for a "
             f"reference heading theta_r = pi/2 (travelling along +y), theta~ = 0, v = 1: "
             f"printed e' = v sin(theta) = {_s(p_e)}, true e' = {_s(d_e)}; the printed form is "
             "right only where theta_r = 0 (the sims' straight line)")
    return found, (DOES_NOT_HOLD if p_e != d_e else FAIL)


@statement("typo, eq. (3)",
           "v = vmax/(1 + |d|) d cos(theta_R), omega = vmax/(1 + |d|) cos(theta~_R) sin(theta~_R) + "
           "k2 tanh(k3 theta~_R): theta_R in v, theta~_R in omega; |d| here, d in eq. (7)")
def check_typo_eq3(ctx=None):
    """theta_R vs theta~_R in eq. (3): eq. (6) needs the same angle in v and omega."""
    other = sp.Symbol("a", real=True)
    rate = gg_heading_rate("bearing-heading", angle_v=other)
    residual = sp.simplify(rate + K2 * sp.tanh(K3 * THR))
    num = {VMAX: _p("vmax"), D: 1.0, THR: 1.0, other: 0.3}
    found = (f"with another angle a in v: thR' + k2 tanh(k3 thR) = {_s(residual)} "
             f"(a = 0.3, thR = 1, d = 1: {float(residual.subs(num)):.3f} != 0), so eq. (6) "
             "holds only if theta_R in v means theta~_R. |d| vs d: d is a distance (>= 0), "
             "1 + |d| = 1 + d, harmless but inconsistent with eq. (7)")
    return found, (DOES_NOT_HOLD if abs(float(residual.subs(num))) > 1e-3 else FAIL)


@statement("typo, eq. (4)",
           "\"v = 0, omega = k2 tanh(k3 theta^_R)\" to correct the final orientation at the goal")
def check_typo_eq4(ctx=None):
    """Eq. (4)'s angle is undefined at the goal; the sign must follow the orientation error."""
    vdot_plus = sp.simplify(TH * K2 * sp.tanh(K3 * TH))
    vdot_minus = sp.simplify(-TH * K2 * sp.tanh(K3 * TH))
    found = ("at the goal d = 0, so theta~_R = atan2(0, 0) - theta is undefined (and theta^_R is "
             "not defined anywhere): the angle must be the orientation error to the reference. "
             "With th = theta - theta_ref, V = th^2/2: omega = +k2 tanh(k3 th) gives V' = "
             f"{_s(vdot_plus)} > 0 (diverges), omega = k2 tanh(k3 (theta_ref - theta)) gives "
             f"V' = {_s(vdot_minus)} < 0 -- the sims' GO mode (omega = -k2 tanh(k3 th))")
    try:
        from verify.lyapunov import check_lyapunov
        a = load_robot("three_mode")
        res = check_lyapunov(dataclasses.replace(a, checks={"lyapunov": {
            "modes": ["GO"], "free": ["x", "y"],
            "domains": {"GO": {"x": [12, 12.5], "y": [-0.05, 0.05], "theta": [-3, 3]}}}}))[0]
        found += f"; verify.lyapunov GO: {res.verdict}, {res.property}, V-dot = {res.vdot}"
    except ImportError:  # pragma: no cover
        pass
    return found, DOES_NOT_HOLD


@statement("typo, eq. (6)",
           "\"theta~_R = -k2 tanh(k3 theta~_R)\" (6), printed without the dot")
def check_typo_eq6(ctx=None):
    """Eq. (6) read literally is an algebraic equation with the single root 0."""
    x = sp.Symbol("x", real=True)
    f = x + K2 * sp.tanh(K3 * x)
    slope = sp.simplify(sp.diff(f, x))
    k2, k3 = _p("k2"), _p("k3")
    rhs = -k2 * math.tanh(k3 * 0.5)
    found = (f"as printed it is an equation for theta~_R, not a dynamics: x + k2 tanh(k3 x) has "
             f"derivative {_s(slope)} > 0, so its only solution is theta~_R = 0. "
             f"Counterexample theta~_R = 0.5: left 0.5, right -k2 tanh(k3 0.5) = {rhs:.4f}. "
             "Meant: theta~_R' = -k2 tanh(k3 theta~_R) (checked in eq. (6))")
    return found, DOES_NOT_HOLD


@statement("typo, delta_1 vs delta_TT",
           "\"exists delta_TT > 0 : ||x_TT(0)|| < delta_1 => ||x_TT(t)|| -> 0\"; \"lead the robot "
           "to delta_1\"; \"the switch condition is ||x_TT(t_k)|| <= delta\"; \"delta_TT = "
           "(e_delta, theta~_delta)\"")
def check_typo_delta(ctx=None):
    """One radius, four names (and once a vector)."""
    found = ("the radius of the region of attraction of TT is introduced as delta_TT and "
             "used as delta_1 in the same formula (delta_1 is never defined), later called "
             "delta in the switch condition, and then defined as a pair delta_TT = (e_delta, "
             "theta~_delta) although ||x_TT|| <= delta_TT compares a norm with it; the "
             "MLF relaxation delta of the sims (V_TT <= max(V_TT(t_{k-1}), delta)) is a "
             "level of V_TT, not of ||x_TT|| (see the ||x_TT|| <= V_TT check)")
    return found, DOES_NOT_HOLD


@statement("typo, notation",
           "Section III: \"(d, theta-bar_R) != (0, 0)\", \"Delta t1 is the convergence time of "
           "theta^ to 0\", \"theta^_R(t2) = theta^_R(t1) e^...\", \"tanh(k3 theta_R) = k3 theta_R\", "
           "\"Since ||x_TT|| = (e, theta~)\", \"T_f <= (Delta t1 + Delta t2)\" ... \"T_f < Delta t1 "
           "+ Delta t2\", \"x_2 = (d, theta~_R)\" ... \"||x_GG(0)||\"")
def check_typo_notation(ctx=None):
    """Smaller inconsistencies of notation, named."""
    u = sp.Symbol("u", positive=True)
    err = sp.series(u - sp.tanh(u), u, 0, 5).removeO()
    found = ("theta~_R appears as theta-bar_R, theta^_R and theta_R (one angle); 'theta^' in "
             "the definition of Delta t1 is theta~; tanh(k3 theta_R) = k3 theta_R is an "
             f"approximation (error k3 theta - tanh(k3 theta) = {_s(err)} + ...), not an "
             "equality; '||x_TT|| = (e, theta~)' sets a norm equal to a vector; T_f <= "
             "Delta t1 + Delta t2 and later T_f < Delta t1 + Delta t2; x_2 and x_GG name the "
             "same error; V_GG-dot is claimed negative before V_GG is defined; t1, t2 of the "
             "exponential phase reuse the names of the switching moments t1, t2 of "
             "Section IV / Fig. 9(b); the switching indicator is '1 and 2 for trajectory "
             "tracking and obstacle avoidance' in Fig. 7 and gets the value 0 for go-to-goal "
             "in Fig. 9(c)")
    return found, DOES_NOT_HOLD
