"""The driver: each mode's methods in order, the verdict, the entry point
:func:`check_lyapunov`.
"""
from __future__ import annotations

__all__ = ['check_lyapunov']

import math
import time
from dataclasses import replace
from typing import TYPE_CHECKING

import sympy

from hybrid.errors import ModelError

from .. import interval as iv
from .branch_and_bound import _try_interval
from .evaluation import Outcome, _certain_float, _counterexample_does_not_count, _value_at_equilibrium
from .falsify import _ignored_variables, _refute_definite_along, _try_falsify
from .lasalle import _lasalle
from .options import _err, lyapunov_options
from .point_set import set_result
from .problem import build_problem
from .quadratic import _try_quadratic
from .result import LyapunovResult, _jsonable
from .sign import _try_sign
from .sos import _try_sos
from .switched import _switched_result, _synthesize
from .tuning import LASALLE_SECONDS, T

if TYPE_CHECKING:
    from hybrid.model import HybridAutomaton
    from .options import LyapunovOptions
    from .problem import ModeProblem


def _analyze(g: sympy.Expr, problem: ModeProblem, options: LyapunovOptions, role: str,
             deadline: float) -> Outcome:
    """Decide g <= 0 and g < 0 away from the equilibrium on the box."""
    out = Outcome()
    if not problem.variables:
        val = float(g) if g.is_number else math.nan
        if val < 0:
            out.prove_definite("constant", {"value": val})
        elif val == 0:
            out.prove_semi("constant", {"value": 0.0})
        elif val > 0:
            out.falsify_semi({}, val)
        return out
    methods = options.methods
    ignored = _ignored_variables(g, problem)
    if ignored:
        _refute_definite_along(g, problem, ignored, out, role)

    def run(name, fn, *args):
        # a failing method decides nothing; the others still run
        try:
            fn(*args)
        except (KeyboardInterrupt, MemoryError):
            raise
        except Exception as exc:  # noqa: BLE001 - reported in `tried`
            out.tried.append(f"{name}: failed ({type(exc).__name__}: {exc})")

    if "sign" in methods:
        run("sign analysis", _try_sign, g, problem, out, role)
        if out.done:
            return out
    if "quadratic" in methods:
        run("quadratic form", _try_quadratic, g, problem, out, role)
        if out.done:
            return out
    if "falsify" in methods and out.semi == "unknown":
        run("falsification", _try_falsify, g, problem, out, options, deadline, role)
        if out.done:
            return out
    if "sos" in methods and out.definite == "unknown" and time.perf_counter() < deadline \
            and not ignored:
        # (SOS's reference function covers only the variables g depends on)
        run("SOS", _try_sos, g, problem, out, True, deadline)
        if out.semi == "unknown" and time.perf_counter() < deadline and \
                out.definite == "unknown":
            run("SOS", _try_sos, g, problem, out, False, deadline)
        if out.done:
            return out
    if "interval" in methods and (out.definite == "unknown" or out.semi == "unknown"):
        run("interval", _try_interval, g, problem, out, role, options, deadline)
    return out


def _mode_result(automaton: HybridAutomaton, mode: str, options: LyapunovOptions,
                 candidate: sympy.Expr | None = None, extra_cert: dict | None = None,
                 method_prefix: str = "") -> LyapunovResult:
    t0 = time.perf_counter()
    try:
        problem = build_problem(automaton, mode, options, candidate)
    except (ValueError, iv.UnsupportedExpression, TypeError) as exc:
        return LyapunovResult(mode=mode, verdict="unknown", property="none", method="",
                              vdot="", tried=(f"setup: {exc}",),
                              seconds=time.perf_counter() - t0)
    t1 = time.perf_counter()       # the budget is for the provers, not the set-up
    deadline = t1 + options.seconds
    notes = list(problem.notes)
    # V positive definite (as -V negative definite); V(x*) must be 0
    v = problem.v
    at_star = _value_at_equilibrium(v, problem)
    if at_star[0] == "zero":
        pd = _analyze(-v, problem, options, "V", t1 + options.seconds / 3)
    else:
        pd = Outcome()
        if at_star[0] == "nonzero":
            _, point, value = at_star
            pd.falsify_definite(point, -value)
            pd.tried.append(f"V(x*) = {value:.6g} != 0 (certain): V is not positive "
                            "definite around the declared equilibrium (give the "
                            "equilibrium or error coordinates where V vanishes)")
        else:
            pd.tried.append(f"V(x*) was not shown to be 0 ({at_star[1]}); V is not "
                            "proved positive definite")
    vd_options = options
    if pd.definite == "falsified":
        # the verdict is decided; only the cheap methods describe V-dot
        vd_options = replace(options, methods=tuple(m for m in options.methods
                                                    if m in ("sign", "quadratic", "falsify")))
    vd = _analyze(problem.vdot, problem, vd_options, "Vdot", deadline)
    if vd.definite == "proved":
        prop, method, cert = "negative_definite", vd.method_definite, vd.cert_definite
    elif vd.semi == "proved":
        prop, method, cert = "negative_semidefinite", vd.method_semi, vd.cert_semi
    else:
        prop, method, cert = "none", "", {}
    lasalle = None
    if prop == "negative_semidefinite" and T in problem.variables:
        lasalle = ("not shown: the flow or V depends on t, and LaSalle's invariance "
                   "principle needs an autonomous system")
    elif prop == "negative_semidefinite":
        try:
            lasalle = _lasalle(problem, vd, deadline + LASALLE_SECONDS)
        except (TypeError, ValueError, iv.UnsupportedExpression, sympy.PolynomialError) as exc:
            lasalle = f"not shown: {type(exc).__name__}"
    ce = ce_of = None
    ce_val = v_val = None
    if vd.semi == "falsified":
        verdict, ce, ce_of = "falsified", vd.ce_semi, "Vdot"
        method = method or "counterexample"
    elif pd.definite == "falsified":
        verdict, ce, ce_of = "falsified", pd.ce_definite, "V"
        method = method or "counterexample"
    elif pd.definite == "proved" and prop != "none":
        verdict = "proved"
    else:
        verdict = "unknown"
    pd_verdict = pd.definite
    tried = list(dict.fromkeys([f"V: {t}" for t in pd.tried] +
                               [f"V-dot: {t}" for t in vd.tried]))
    obstacles = list(problem.obstacles)
    if problem.v.has(T):
        obstacles.append("V depends on t: a proof of stability also needs W(x) <= "
                         "V(t, x) for all t >= 0 with W positive definite, which is not "
                         "checked; write V without t")
    if verdict == "proved" and obstacles:
        verdict = "unknown"
    if verdict == "falsified" and any("has no single value" in o for o in obstacles):
        # the counterexample holds at a register value the runs may never take
        verdict = "unknown"
    if not problem.coordinates_valid:
        # V-dot in coordinates that are not shown to be coordinates is not the
        # automaton's: nothing about it is claimed
        if prop != "none":
            tried.append(f"V-dot {prop.replace('_', ' ')} in these coordinates, not "
                         "counted")
        prop, method, cert, lasalle = "none", "", {}, None
    if verdict == "falsified":
        why = _counterexample_does_not_count(problem, ce)
        if why:
            tried.append(f"counterexample {', '.join(f'{k}={v:.4g}' for k, v in ce.items())}"
                         f" not counted: {why}")
            if ce_of == "V":
                pd_verdict = "unknown"
            verdict, ce, ce_of, method = "unknown", None, None, ""
    if ce is not None and ce:
        pt = [ce[str(x)] for x in problem.variables]
        ce_val = _certain_float(problem.vdot, problem, pt)
        v_val = _certain_float(problem.v, problem, pt)
    if vd.definite == "falsified" and prop == "negative_semidefinite" and vd.ce_definite:
        tried.append("V-dot: negative definite refuted at " + ", ".join(
            f"{k}={v:.4g}" for k, v in vd.ce_definite.items()) + " (V-dot = 0 there)")
    certificate = dict(cert)
    if pd.definite == "proved":
        certificate["positive_definite"] = {"method": pd.method_definite,
                                            **_jsonable(pd.cert_definite)}
    if extra_cert:
        certificate.update(extra_cert)
    return LyapunovResult(
        mode=mode, verdict=verdict, property=prop,
        method=(method_prefix + method) if method else method_prefix.rstrip(": "),
        vdot=problem.vdot_display, positive_definite=pd_verdict, lasalle=lasalle,
        counterexample=ce, vdot_at_counterexample=ce_val, certificate=_jsonable(certificate),
        tried=tuple(tried), seconds=time.perf_counter() - t0,
        coordinates=problem.coordinates, lyapunov=str(problem.v),
        counterexample_of=ce_of, v_at_counterexample=v_val,
        domain={str(x): [float(a), float(b)] for x, (a, b) in problem.box.items()},
        equilibrium={str(x): float(val) for x, val in problem.x_star.items()},
        notes=tuple(notes), obstacles=tuple(obstacles))


def _guarded_mode_result(automaton, mode, options, **kw) -> LyapunovResult:
    """A mode's result; an unexpected failure makes it ``unknown`` (never a proof)."""
    t0 = time.perf_counter()
    try:
        return _mode_result(automaton, mode, options, **kw)
    except (ModelError, KeyboardInterrupt, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - reported in the result
        return LyapunovResult(mode=mode, verdict="unknown", property="none", method="",
                              vdot="", tried=(f"analysis failed: {type(exc).__name__}: "
                                              f"{exc}",),
                              seconds=time.perf_counter() - t0)


def check_lyapunov(automaton: HybridAutomaton,
                   options: LyapunovOptions | None = None) -> tuple[LyapunovResult, ...]:
    """The Lyapunov verdict of every checked mode (and of the switched certificate).

    Parameters
    ----------
    automaton : HybridAutomaton
    options : LyapunovOptions, optional
        Default: :func:`lyapunov_options` of the automaton's ``checks.lyapunov``.

    Returns
    -------
    tuple of LyapunovResult
        One per checked mode, in the order of ``modes`` (default: every mode with a
        lyapunov, plus with ``synthesize`` every mode without), then one for
        ``switched`` if requested.

    Raises
    ------
    ModelError
        For bad options (see :func:`lyapunov_options`), or a listed mode without a
        candidate when nothing can supply one.
    """
    if options is None:
        options = lyapunov_options(automaton)
    if options.modes is not None:
        modes = list(options.modes)
    else:
        modes = [m.name for m in automaton.modes
                 if m.lyapunov is not None or options.synthesize != "off" or
                 (options.coordinates_for(m.name) is not None and
                  options.coordinates_for(m.name).lyapunov is not None)]
    results = []
    for m in modes:
        mode = automaton.mode(m)
        spec = options.coordinates_for(m)
        has = mode.lyapunov is not None or (spec is not None and spec.lyapunov is not None)
        if has and options.points_for(m):
            results.append(set_result(automaton, m, options,
                                      lambda o, m=m: _guarded_mode_result(automaton, m, o)))
            continue
        if has:
            results.append(_guarded_mode_result(automaton, m, options))
            continue
        if options.synthesize == "off":
            raise _err(automaton, "modes", f"mode {m!r} has no lyapunov candidate; give "
                       "one (modes.{m}.lyapunov) or set synthesize: auto")
        t0 = time.perf_counter()
        v, info = _synthesize(automaton, m, options)
        if v is None:
            linear = "not Hurwitz" in info.get("synthesis", "")
            results.append(LyapunovResult(
                mode=m, verdict="falsified" if linear else "unknown", property="none",
                method="synthesis", vdot="", certificate=_jsonable(info),
                tried=(info.get("synthesis", ""),), seconds=time.perf_counter() - t0))
            continue
        r = _guarded_mode_result(automaton, m, options, candidate=v, extra_cert=info,
                                 method_prefix="synthesized V; ")
        results.append(replace(r, seconds=time.perf_counter() - t0))
    if options.switched != "none":
        t0 = time.perf_counter()
        try:
            sw = _switched_result(automaton, modes, options)
        except (ModelError, KeyboardInterrupt, MemoryError):
            raise
        except Exception as exc:  # noqa: BLE001 - the per-mode results are kept
            sw = LyapunovResult(mode=f"{options.switched}({','.join(modes)})",
                                verdict="unknown", property="none",
                                method=f"switched={options.switched}", vdot="",
                                tried=(f"switched analysis failed: {type(exc).__name__}: "
                                       f"{exc}",), seconds=time.perf_counter() - t0)
        if sw is not None:
            results.append(sw)
    return tuple(results)
