"""Guards crossed in either direction (``when: lhs == rhs``): parsing, simulation
against closed-form crossing times, never on entry, and what the analyzers assume."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import ModelError, Status, loads, simulate
from hybrid.tableaus import METHODS

OSCILLATOR = """
name: oscillator
state: [x, v]
parameters: {{a: {a!r}, phi: {phi!r}, c: {c!r}}}
registers: {{n: 0}}
modes:
  run:
    flow: {{x: v, v: -x}}
transitions:
  - name: cross
    from: run
    to: run
    when: {when}
    reset: {{n: n + 1}}
initial:
  mode: run
  state: {{x: a*cos(phi), v: -a*sin(phi)}}
simulation: {{horizon: {horizon!r}, method: {method}}}
"""


def oscillator(a=1.0, phi=0.0, c=0.0, when="x == c", horizon=10.0, method="dopri5"):
    return loads(OSCILLATOR.format(a=a, phi=phi, c=c, when=when, horizon=horizon,
                                   method=method))


def crossing_times(a: float, phi: float, c: float, horizon: float) -> np.ndarray:
    """Times in (0, horizon] where a cos(t + phi) = c (|c| < a): t + phi = +-acos(c/a)
    + 2 k pi."""
    base = math.acos(c / a)
    out = []
    for k in range(-1, int(horizon / (2 * math.pi)) + 3):
        for root in (base, -base):
            t = root + 2 * math.pi * k - phi
            if 0 < t <= horizon:
                out.append(t)
    return np.sort(np.array(out))


# ------------------------------------------------------------------ parsing
def test_equality_is_a_guard_crossed_either_way():
    g = oscillator().transitions[0].guard
    assert g.either and not g.strict
    assert str(g.function) == "-c + x"


@pytest.mark.parametrize("where, text", [
    ("provided", "    provided: x == 0\n"),
    ("invariant", None),
])
def test_equality_outside_when_is_refused_with_the_rule(where, text):
    source = OSCILLATOR.format(a=1.0, phi=0.0, c=0.0, when="x <= c", horizon=1.0,
                               method="dopri5")
    if where == "provided":
        source = source.replace("    reset:", text + "    reset:")
    else:
        source = source.replace("    flow: {x: v, v: -x}",
                                "    flow: {x: v, v: -x}\n    invariant: x == 0")
    with pytest.raises(ModelError) as err:
        loads(source)
    message = str(err.value)
    assert "`==` is not allowed here" in message
    assert "a surface crossed in either direction" in message


@pytest.mark.parametrize("when", ["0 == x == 1", "x == 0 and v > 0", "x != 0"])
def test_equality_in_a_chain_or_with_conditions_is_refused(when):
    with pytest.raises(ModelError):
        oscillator(when=f'"{when}"')


# ------------------------------------------------------------------ simulation
@pytest.mark.parametrize("method", sorted(METHODS))
def test_zero_crossings_of_a_cosine_in_both_directions(method):
    tr = simulate(oscillator(method=method)).trace(0)
    expected = math.pi / 2 + math.pi * np.arange(3)          # pi/2, 3pi/2, 5pi/2 < 10
    assert tr.status is Status.HORIZON
    assert tr.n_jumps == 3
    np.testing.assert_allclose(tr.jump_times, expected, atol=1e-9)
    # the first crossing is downward (v < 0), the second upward (v > 0)
    assert tr.jumps[0].before[1] < 0 < tr.jumps[1].before[1]


def test_a_one_sided_guard_fires_only_downward_where_equality_fires_both_ways():
    one_sided = simulate(oscillator(when="x <= c")).trace(0)
    either = simulate(oscillator()).trace(0)
    # x <= 0: the downward crossings only, pi/2 and 5 pi/2 (3 pi/2 is upward)
    np.testing.assert_allclose(one_sided.jump_times, [math.pi / 2, 5 * math.pi / 2],
                               atol=1e-9)
    assert all(jp.before[1] < 0 for jp in one_sided.jumps)
    assert either.n_jumps == 3
    assert one_sided.jumps[0].t == pytest.approx(either.jumps[0].t, abs=1e-12)


def test_a_run_starting_on_the_surface_does_not_fire_on_entry():
    # x(0) = 0 exactly with v(0) = -1: leaves the surface downward, crosses back up
    # at t = pi
    text = OSCILLATOR.format(a=1.0, phi=0.0, c=0.0, when="x == c", horizon=4.0,
                             method="dopri5")
    text = text.replace("state: {x: a*cos(phi), v: -a*sin(phi)}", "state: {x: 0, v: -1}")
    tr = simulate(loads(text)).trace(0)
    assert tr.n_jumps == 1
    assert tr.jumps[0].t == pytest.approx(math.pi, abs=1e-9)


def test_a_reset_onto_the_surface_does_not_fire_its_followers_at_once():
    text = """
name: onto
state: [x]
modes:
  a: {flow: {x: -1}}
  b: {flow: {x: 1}}
transitions:
  - {from: a, to: b, when: x <= 0, reset: {x: 0}}
  - {from: b, to: a, when: x == 0}
initial: {mode: a, state: {x: 1}}
simulation: {horizon: 3}
"""
    tr = simulate(loads(text)).trace(0)
    # a -> b at t = 1 onto x = 0; b's flow leaves the surface: no instant loop
    assert tr.status is Status.HORIZON
    assert [j.transition for j in tr.jumps] == ["a->b#1"]
    assert tr.jumps[0].t == pytest.approx(1.0, abs=1e-9)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(a=st.floats(0.2, 5.0), phi=st.floats(0.0, 2 * math.pi),
       ratio=st.floats(-0.95, 0.95), method=st.sampled_from(sorted(METHODS)))
def test_random_levels_of_a_cosine_are_crossed_at_the_closed_form_times(a, phi, ratio,
                                                                        method):
    c = ratio * a
    horizon = 12.0
    expected = crossing_times(a, phi, c, horizon)
    # a crossing within the location tolerance of the start or the horizon is
    # ambiguous: leave such draws out
    if expected.size and (expected[0] < 1e-6 or expected[-1] > horizon - 1e-6):
        return
    tr = simulate(oscillator(a=a, phi=phi, c=c, horizon=horizon, method=method)).trace(0)
    assert tr.status is Status.HORIZON
    assert tr.n_jumps == expected.size
    np.testing.assert_allclose(tr.jump_times, expected, atol=2e-9)
    # every jump is a sign change: the state just after it lies on the other side of
    # the level from the state half-way to the previous jump
    x_after = np.array([j.after[0] for j in tr.jumps])
    sides = np.sign(x_after - c)
    assert np.all(sides[1:] == -sides[:-1])


# ------------------------------------------------------------------ analyzers
def test_multiple_lyapunov_functions_assume_no_side_of_a_surface_crossed_either_way():
    """Egerstedt's unstable switching written with ``==``: each mode is then active
    on both sides of its switching line, so no certificate may be found."""
    from verify import check
    report = check("sims/gallery/egerstedt_unstable.yaml", only="lyapunov")
    verdicts = {c["subject"] if "subject" in c else c.get("mode"): c["verdict"]
                for c in report.to_dict()["checks"]}
    assert verdicts.get("multiple(m1,m2)") == "unknown", verdicts


def test_the_stable_switching_written_with_equality_is_proved():
    from verify import check
    report = check("sims/gallery/egerstedt_stable.yaml", only="lyapunov")
    verdicts = [c["verdict"] for c in report.to_dict()["checks"]]
    assert verdicts == ["proved", "proved", "proved"]


def test_zeno_analysis_sees_no_instant_edge_into_a_surface_crossed_either_way():
    from hybrid import compile_automaton
    from verify.zeno.structural import _symbolic_edge
    text = """
name: onto
state: [x]
modes:
  a: {flow: {x: -1}}
  b: {flow: {x: -1}}
transitions:
  - {from: a, to: b, when: x <= 0, reset: {x: -1}}
  - {from: b, to: a, when: x == 0}
  - {from: b, to: a, when: x <= 0}
initial: {mode: a, state: {x: 1}}
"""
    a = compile_automaton(loads(text)).automaton
    assert _symbolic_edge(a, 0, 1) == "never"     # x = -1 is off the surface
    assert _symbolic_edge(a, 0, 2) == "always"    # x <= 0 holds at x = -1


def test_a_convergence_target_may_not_be_a_surface():
    from hybrid import HybridError
    from verify import check
    text = open("sims/gallery/cruise_control.yaml").read()
    with pytest.raises((HybridError, ValueError)) as err:
        check(replace_target(text, "v == 0"), only="convergence")
    assert "`==` is a surface" in str(err.value)


def replace_target(text: str, target: str) -> dict:
    import yaml
    data = yaml.safe_load(text)
    checks = data.setdefault("checks", {})
    conv = checks.get("convergence") or {"mode": next(iter(data["modes"]))}
    conv["target"] = target
    checks["convergence"] = conv
    return data
