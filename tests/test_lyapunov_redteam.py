"""Files written from outside on which the Lyapunov analyzer once said something
false: each gives the truth or "unknown" now, and every counterexample it gives is
re-evaluated here, independently, at 100 digits."""
from __future__ import annotations

import os
import time

import mpmath
import pytest
import sympy as sp

from hybrid import load
from hybrid.model import symbol
from verify.lyapunov import build_problem, check_lyapunov, lyapunov_options

HERE = os.path.join(os.path.dirname(__file__), "data", "redteam")


def results(name):
    a = load(os.path.join(HERE, name + ".yaml"))
    return a, check_lyapunov(a)


def value_at(a, result, which: str, point: dict) -> mpmath.mpf:
    """V or V-dot of the result's mode at ``point``, from the problem's exact
    expressions, at 100 digits (sympy's evalf, not the analyzer's evaluator)."""
    problem = build_problem(a, result.mode, lyapunov_options(a))
    expr = problem.v if which == "V" else problem.vdot
    subs = {x: sp.Rational(repr(point[str(x)])) for x in problem.variables}
    value = sp.N(expr.xreplace(subs), 100, maxn=2000)
    return mpmath.mpf(sp.Float(value, 100)._mpf_)


def assert_counterexample_is_real(a, r):
    """A counterexample violates its inequality for certain, inside the domain."""
    assert r.counterexample is not None
    for k, v in r.counterexample.items():
        lo, hi = r.domain[k]
        assert lo <= v <= hi, (k, v, r.domain)
    if r.counterexample_of == "V":
        v = value_at(a, r, "V", r.counterexample)
        at_star = all(r.counterexample[k] == r.equilibrium[k] for k in r.equilibrium)
        assert (v != 0 if at_star else v <= 0), v
    else:
        assert value_at(a, r, "Vdot", r.counterexample) > 0


@pytest.mark.parametrize("name", ["f1", "f2", "f3", "f3b", "f4", "f4b", "f5", "f5b",
                                  "f6", "f7", "f8", "f9", "f10", "f11", "e37_wrapbig"])
def test_every_counterexample_is_real_and_every_verdict_finite(name):
    a, rs = results(name)
    for r in rs:
        if r.verdict == "falsified":
            assert_counterexample_is_real(a, r)
            for v in (r.vdot_at_counterexample, r.v_at_counterexample):
                assert v is None or abs(v) < 1e300


def test_f1_v_that_is_not_zero_at_the_equilibrium_is_refuted():
    # V = x + 1: V(0) = 1 for every t of the time-varying flow
    a, (r,) = results("f1")
    assert r.verdict == "falsified" and r.counterexample_of == "V"
    assert r.counterexample["x"] == 0 and r.v_at_counterexample == 1.0


def test_f2_mean_value_form_is_not_used_across_the_atan2_cut():
    # V-dot(3.0000005) is about 3 > 0 inside a 1e-6 wide bump at atan2's branch cut
    a, (r,) = results("f2")
    assert r.verdict != "proved"
    assert value_at(a, r, "Vdot", {"y": 3.0000005}) > 2


@pytest.mark.parametrize("name", ["f3", "f3b"])
def test_f3_a_line_of_equilibria_is_not_negative_definite(name):
    # -y*abs(x)**k with k (or 1 + t) positive: V-dot = -x**2 - y**2|x|**k is 0 on x = 0
    a, (r,) = results(name)
    assert r.property != "negative_definite"
    assert not (r.lasalle or "").startswith("shown")
    if r.property == "negative_semidefinite":
        assert value_at(a, r, "Vdot", {"x": 0.0, "y": 0.5, "k": 1.5, "t": 2.0}) == 0


@pytest.mark.parametrize("name", ["f4", "f4b"])
def test_f4_a_wrong_inverse_proves_and_refutes_nothing(name):
    a, (r,) = results(name)
    assert r.verdict == "unknown"
    assert any("does not invert" in o for o in r.obstacles)
    assert "does not invert" in r.summary()


@pytest.mark.parametrize("name", ["f5", "f5b"])
def test_f5_exact_constants_are_not_refuted_by_their_decimals(name):
    # V(x*) = 0 exactly: pi/4 kept exact; Machin's identity atan(1/2) + atan(1/3) = pi/4
    a, (r,) = results(name)
    assert r.verdict in ("proved", "unknown")
    assert r.positive_definite != "falsified"
    if name == "f5":
        assert r.verdict == "proved" and r.property == "negative_definite"


def test_f6_lasalle_is_not_shown_on_a_line_of_equilibria():
    # V-dot = -x**2; every point of {x = 0} is an equilibrium (0**k = 0 for k > 0)
    a, (r,) = results("f6")
    assert r.property == "negative_semidefinite"
    assert not (r.lasalle or "").startswith("shown")


def test_f7_wrap_of_huge_arguments_gives_no_false_counterexample():
    # |wrap| <= pi, so V-dot = x**2 (w**2 - pi**2) - y**2 <= 0 (e37's counterexamples,
    # if any, are re-evaluated by the test above)
    a, (r,) = results("f7")
    assert r.verdict != "falsified"


def test_f8_sos_does_not_prove_definiteness_in_a_variable_it_never_saw():
    a, (r,) = results("f8")
    assert r.property != "negative_definite"
    assert value_at(a, r, "Vdot", {"x": 0.0, "y": 0.5}) == 0


def test_f9_a_degenerate_domain_proves_nothing_and_says_so():
    a, (r,) = results("f9")
    assert r.verdict != "proved"
    assert "degenerate domain" in r.summary()


def test_f10_v_that_ignores_a_state_variable_is_not_definite():
    a, (r,) = results("f10")
    assert r.verdict == "falsified" and r.counterexample_of == "V"
    assert r.counterexample["x"] == 0 and r.counterexample["y"] != 0
    assert "does not depend on y" in " ".join(r.notes)


def test_f11_time_varying_v_in_coordinates_is_never_proved():
    a, (r,) = results("f11")
    assert r.verdict == "unknown"
    assert "depends on t" in r.summary()


def _let_bomb(depth: int) -> sp.Expr:
    """l1 = x, l_{k+1} = l_k (l_k + 1): a DAG of 2 depth nodes, a tree of 2**depth."""
    x = symbol("x")
    e = x
    for _ in range(depth):
        e = sp.Mul(e, sp.Add(e, 1, evaluate=False), evaluate=False)
    return e


@pytest.mark.parametrize("flow, v, reason", [
    (lambda x: [x**(10**10)], lambda x: x**2, "polynomial degree"),
    (lambda x: [-x], lambda x: x**2 + sp.Rational(1, 10**300) * _let_bomb(40), "too large"),
])
def test_huge_expressions_are_declined_by_the_analyzer_in_seconds(flow, v, reason):
    # the loader refuses such files (docs/FORMAT.md, Limits); the analyzer declines them
    # too when they are built through the API
    from test_lyapunov import automaton
    x = symbol("x")
    a = automaton(["x"], {"m": (flow(x), v(x))})
    t0 = time.perf_counter()
    (r,) = check_lyapunov(a)
    assert r.verdict == "unknown"
    assert any(reason in t for t in r.tried), r.tried
    assert time.perf_counter() - t0 < 60      # bounded: the limits are structural
