"""The simulator against closed forms: event times, event iteration, priorities,
statuses, and the batch/single-run equivalence."""
from __future__ import annotations

import math
import os
import time
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import Status, compile_automaton, loads, simulate
from hybrid.tableaus import METHODS

#: Every closed-form test runs with each Runge-Kutta pair.
each_method = pytest.mark.parametrize("method", sorted(METHODS))


def run(text: str, method: str, **kw):
    """Simulate the automaton of ``text`` with ``simulation.method`` = ``method``."""
    a = loads(text)
    return simulate(a, settings=replace(a.simulation, method=method), **kw)

BALL = """
name: ball
state: [h, v]
parameters: {g: 9.81, e: 0.8, h0: 10.0}
registers: {n: 0}
modes:
  fall:
    flow: {h: v, v: -g}
    lyapunov: v**2/2 + g*h
transitions:
  - name: bounce
    from: fall
    to: fall
    when: h <= 0
    provided: v < 0
    reset: {v: -e*v, n: n + 1}
initial:
  mode: fall
  state: {h: h0, v: 0}
simulation: {horizon: 12}
"""


def ball_times(h0: float, g: float, e: float, count: int) -> np.ndarray:
    """Bounce times of a ball dropped from rest at h0."""
    t1 = math.sqrt(2 * h0 / g)
    v1 = g * t1
    times = [t1]
    for k in range(1, count):
        times.append(times[-1] + 2 * e ** k * v1 / g)
    return np.array(times)


@each_method
def test_bouncing_ball_bounce_times_match_closed_form(method):
    tr = run(BALL, method).trace(0)
    exact = ball_times(10.0, 9.81, 0.8, 10)
    assert tr.n_jumps >= 10
    np.testing.assert_allclose(tr.jump_times[:10], exact, rtol=0, atol=1e-9)
    assert tr.registers_final[0] == tr.n_jumps
    # The state after each bounce is just past the floor (the guard holds there)
    # and the reset turned the velocity upward.
    for jp in tr.jumps[:10]:
        assert -1e-8 < jp.before[0] <= 0.0
        assert jp.after[1] == pytest.approx(-0.8 * jp.before[1])


TWO_TANK = """
name: two-tank
description: Johansson et al. (1999); inflow w switched between two tanks.
state: [x1, x2]
parameters: {w: 0.75, v1: 0.5, v2: 0.5, r1: 0.0, r2: 0.0}
modes:
  q1:
    flow: {x1: w - v1, x2: -v2}
  q2:
    flow: {x1: -v1, x2: w - v2}
transitions:
  - {from: q1, to: q2, when: x2 <= r2}
  - {from: q2, to: q1, when: x1 <= r1}
initial:
  mode: q1
  state: {x1: 1.0, x2: 1.0}
simulation: {horizon: 7.99, max_jumps: 60}
"""


@each_method
def test_two_tank_switch_times_match_closed_form(method):
    # w = 3/4, v1 = v2 = 1/2, r = 0, x(0) = (1, 1): tank 2 drains first (t1 = 2, x1 =
    # 3/2), then tank 1 (3 s, x2 = 3/4), and from then on each level to drain is
    # half the previous one: t_k = 8 - 3 (1/2)^(k-2) for k >= 2, accumulating at the
    # Zeno time (x1 + x2)/(v1 + v2 - w) = 8.
    tr = run(TWO_TANK, method).trace(0)
    k = np.arange(1, tr.n_jumps + 1)
    expected = np.where(k == 1, 2.0, 8 - 3 * 0.5 ** (k - 2.0))
    assert tr.n_jumps >= 8
    np.testing.assert_allclose(tr.jump_times, expected, rtol=0, atol=1e-9)
    assert [j.transition for j in tr.jumps[:2]] == ["q1->q2#1", "q2->q1#1"]


THERMOSTAT = """
name: thermostat
state: [x]
parameters: {a: 0.1, low: 18, high: 22, heater: 30}
modes:
  off: {flow: {x: -a*x}}
  on:  {flow: {x: a*(heater - x)}}
transitions:
  - {name: heat, from: off, to: on, when: x <= low}
  - {name: cool, from: on, to: off, when: x >= high}
initial: {mode: off, state: {x: 25}}
simulation: {horizon: 60}
"""


@each_method
def test_thermostat_hysteresis_switch_times(method):
    tr = run(THERMOSTAT, method).trace(0)
    a = 0.1
    t_off_first = math.log(25 / 18) / a
    t_on = math.log((30 - 18) / (30 - 22)) / a
    t_off = math.log(22 / 18) / a
    expected = [t_off_first]
    while len(expected) < tr.n_jumps:
        expected.append(expected[-1] + (t_on if len(expected) % 2 else t_off))
    assert tr.n_jumps >= 5
    np.testing.assert_allclose(tr.jump_times, expected[:tr.n_jumps], atol=1e-8)
    assert [j.transition for j in tr.jumps[:3]] == ["heat", "cool", "heat"]


def test_guard_crossed_twice_inside_one_step_is_not_missed():
    # x = t - t^2/2 is integrated exactly by the RK method, so steps grow huge; the
    # guard x >= 0.4999 holds only on a window of 0.028 s around t = 1.
    text = """
name: dip
state: [x]
modes:
  a: {flow: {x: 1 - t}}
  b: {flow: {x: 0}}
transitions:
  - {from: a, to: b, when: x >= 0.4999}
initial: {mode: a, state: {x: 0}}
simulation: {horizon: 50}
"""
    tr = simulate(loads(text)).trace(0)
    assert tr.n_jumps == 1
    assert tr.jumps[0].t == pytest.approx(1 - math.sqrt(1 - 2 * 0.4999), abs=1e-9)
    first = tr.segments[0]
    assert np.diff(first.t).max() > 0.1  # the steps were large indeed


SIMULTANEOUS = """
name: tie
state: [x]
parameters: {c: 1.0}
modes:
  a: {flow: {x: 1}}
  b: {flow: {x: 0}}
  c: {flow: {x: 0}}
transitions:
  - {name: first, from: a, to: b, when: x >= c, provided: PROVIDED}
  - {name: second, from: a, to: c, when: 2*x >= 2*c}
initial: {mode: a, state: {x: 0}}
simulation: {horizon: 3}
"""


@pytest.mark.parametrize("provided, winner", [("x > 0", "first"), ("x < 0", "second")])
def test_simultaneous_crossings_the_first_listed_wins(provided, winner):
    tr = simulate(loads(SIMULTANEOUS.replace("PROVIDED", provided))).trace(0)
    assert [j.transition for j in tr.jumps] == [winner]
    assert tr.jumps[0].t == pytest.approx(1.0, abs=1e-9)


def test_reset_landing_on_another_guard_fires_at_the_same_instant():
    text = """
name: iterate
state: [x]
modes:
  a: {flow: {x: 1}}
  b: {flow: {x: 1}}
  c: {flow: {x: -1}}
transitions:
  - {name: up, from: a, to: b, when: x >= 1, reset: {x: 5}}
  - {name: over, from: b, to: c, when: x >= 3}
initial: {mode: a, state: {x: 0}}
simulation: {horizon: 2}
"""
    tr = simulate(loads(text)).trace(0)
    assert [(j.transition, j.j) for j in tr.jumps] == [("up", 1), ("over", 2)]
    assert tr.jumps[0].t == tr.jumps[1].t == pytest.approx(1.0, abs=1e-9)
    assert tr.mode_final == "c"
    assert tr.x_final[0] == pytest.approx(5 - 1.0, abs=1e-8)
    # The instantaneous visit of b is a segment of one point in hybrid time.
    assert [s.mode for s in tr.segments] == ["a", "b", "c"]
    assert len(tr.segments[1].t) == 1


def test_instant_cycle_stops_with_zeno_instant_and_names_the_cycle():
    text = """
name: loop
state: [x]
modes:
  a: {flow: {x: -1}}
  b: {flow: {x: -1}}
transitions:
  - {from: a, to: b, when: x <= 0}
  - {from: b, to: a, when: x <= 0}
initial: {mode: a, state: {x: -1}}
simulation: {horizon: 1, max_jumps_per_instant: 20}
"""
    tr = simulate(loads(text)).trace(0)
    assert tr.status is Status.ZENO_INSTANT
    assert tr.t_final == 0.0
    assert tr.n_jumps == 21
    assert "a->b#1 -> b->a#1 -> a->b#1" in tr.message or \
        "b->a#1 -> a->b#1 -> b->a#1" in tr.message


def test_sliding_relay_stops_within_seconds():
    text = """
name: relay
state: [x]
modes:
  pos: {flow: {x: -1}}
  neg: {flow: {x: 1}}
transitions:
  - {from: pos, to: neg, when: x <= 0}
  - {from: neg, to: pos, when: x >= 0}
initial: {mode: pos, state: {x: 1}}
simulation: {horizon: 5, max_jumps: 2000}
"""
    start = time.perf_counter()
    tr = simulate(loads(text)).trace(0)
    assert time.perf_counter() - start < 20
    # Each jump state lies just past x = 0 (never on it, where both guards would hold
    # and loop at one instant), so the run switches every ~1e-10 s until max_jumps.
    assert tr.status is Status.MAX_JUMPS and tr.n_jumps == 2000
    # Every switch happens at the surface x = 0, right after t = 1.
    assert tr.jumps[0].t == pytest.approx(1.0, abs=1e-9)
    assert tr.jump_times[-1] - 1.0 < 1e-5
    assert np.abs([j.before[0] for j in tr.jumps]).max() < 1e-8


def test_sign_flow_in_one_mode_ends_with_a_status():
    text = """
name: relay1
state: [x]
modes:
  m: {flow: {x: -sign(x)}}
initial: {mode: m, state: {x: 1}}
simulation: {horizon: 5}
"""
    start = time.perf_counter()
    tr = simulate(loads(text)).trace(0)
    assert time.perf_counter() - start < 20
    # The integrator crawls across the discontinuity at x = 0 (reached at t = 1) and
    # is stopped there, with x on the surface, instead of hanging.
    assert tr.status is Status.STEP_UNDERFLOW and "discontinuous" in tr.message
    assert tr.t_final == pytest.approx(1.0, abs=1e-3)
    assert abs(tr.x_final[0]) < 1e-6


def test_nan_flow_gives_non_finite_with_time_and_mode():
    text = """
name: nan
state: [x, y]
modes:
  m: {flow: {x: -1, y: sqrt(x)}}
initial: {mode: m, state: {x: 1, y: 0}}
simulation: {horizon: 3}
"""
    tr = simulate(loads(text)).trace(0)
    assert tr.status is Status.NON_FINITE
    assert "mode m" in tr.message
    assert 0.99 < tr.t_final <= 1.0 + 1e-6


def test_invariant_violation_is_located():
    text = """
name: inv
state: [x]
modes:
  m: {flow: {x: 1}, invariant: x <= 2}
initial: {mode: m, state: {x: 0.5}}
simulation: {horizon: 10}
"""
    tr = simulate(loads(text)).trace(0)
    assert tr.status is Status.INVARIANT_VIOLATED
    assert tr.t_final == pytest.approx(1.5, abs=1e-9)


def test_self_loop_reset_on_its_surface_fires_once():
    text = """
name: once
state: [x]
registers: {n: 0}
modes:
  m: {flow: {x: 1}}
transitions:
  - {from: m, to: m, when: x >= 1, reset: {n: n + 1}}
initial: {mode: m, state: {x: 0}}
simulation: {horizon: 4}
"""
    tr = simulate(loads(text)).trace(0)
    assert tr.status is Status.HORIZON
    assert tr.n_jumps == 1
    assert tr.registers_final[0] == 1


@settings(max_examples=40, deadline=None)
@given(x0=st.floats(-5, 5), v=st.floats(0.05, 5), c=st.floats(-5, 5),
       up=st.booleans(), method=st.sampled_from(sorted(METHODS)))
def test_random_linear_guards_are_located_to_tolerance(x0, v, c, up, method):
    velocity = v if up else -v
    op = ">=" if up else "<="
    text = f"""
name: lin
state: [x]
parameters: {{v: {velocity!r}, c: {c!r}, x0: {x0!r}}}
modes:
  a: {{flow: {{x: v}}}}
  b: {{flow: {{x: 0}}}}
transitions:
  - {{from: a, to: b, when: x {op} c}}
initial: {{mode: a, state: {{x: x0}}}}
simulation: {{horizon: 300}}
"""
    tr = run(text, method).trace(0)
    t_cross = (c - x0) / velocity
    if t_cross <= 0:
        # The condition already holds at the start (or x0 == c): fires at t = 0.
        holds = x0 >= c if up else x0 <= c
        assert tr.n_jumps == (1 if holds else 0)
        if holds:
            assert tr.jumps[0].t == 0.0
    else:
        assert tr.n_jumps == 1
        assert tr.jumps[0].t == pytest.approx(t_cross, abs=2e-10 + 1e-9 * t_cross)
        assert tr.jumps[0].t >= t_cross - 1e-12  # the state just after the crossing


@settings(max_examples=15, deadline=None)
@given(e=st.floats(0.3, 0.85), h0=st.floats(0.5, 20),
       method=st.sampled_from(sorted(METHODS)))
def test_reset_never_retriggers_the_guard_it_came_through(e, h0, method):
    text = BALL.replace("e: 0.8", f"e: {e!r}").replace("h0: 10.0", f"h0: {h0!r}") \
               .replace("    provided: v < 0\n", "")
    t_zeno = ball_times(h0, 9.81, e, 1)[0] * (1 + 2 * e / (1 - e))
    text = text.replace("horizon: 12", f"horizon: {float(0.8 * t_zeno)!r}")
    tr = run(text, method).trace(0)
    # Without `provided`, a reset that re-triggered its own guard would loop at one
    # instant (zeno_instant); each bounce is a separate instant instead.
    assert tr.status is Status.HORIZON
    assert np.all(np.diff(tr.jump_times) > 0)
    expected = ball_times(h0, 9.81, e, tr.n_jumps)
    np.testing.assert_allclose(tr.jump_times, expected, atol=1e-8)


@settings(max_examples=int(os.environ.get("BATCH_EXAMPLES", 10)), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), method=st.sampled_from(sorted(METHODS)))
def test_a_batch_of_n_equals_n_single_runs(seed, method):
    a = loads(THERMOSTAT)
    c = compile_automaton(replace(a, simulation=replace(a.simulation, method=method)))
    rng = np.random.default_rng(seed)
    x0 = rng.uniform(10, 28, size=(5, 1))
    params = {"a": rng.uniform(0.05, 0.3, size=5)}
    batch = simulate(c, initial_state=x0, parameters=params, horizon=30)
    for i in range(5):
        single = simulate(c, initial_state=x0[i:i + 1],
                          parameters={"a": params["a"][i:i + 1]}, horizon=30)
        a, b = batch.trace(i), single.trace(0)
        assert [j.transition for j in a.jumps] == [j.transition for j in b.jumps]
        # Bit for bit: every operation is elementwise over the batch.
        np.testing.assert_array_equal(a.jump_times, b.jump_times)
        np.testing.assert_array_equal(a.x_final, b.x_final)


def test_horizon_is_reached_exactly_and_trace_is_a_hybrid_time_domain():
    tr = simulate(loads(THERMOSTAT), horizon=40).trace(0)
    assert tr.status is Status.HORIZON and tr.t_final == 40.0
    assert len(tr.segments) == tr.n_jumps + 1
    for seg, jp in zip(tr.segments, tr.jumps):
        assert seg.t[-1] == pytest.approx(jp.t, abs=1e-12)
        np.testing.assert_allclose(seg.x[-1], jp.before, atol=1e-12)
    t, x = tr.segments[0].sample(8)
    assert np.all(np.diff(t) > 0) and x.shape == (len(t), 1)
    # The dense output agrees with the exact solution x0 e^{-a t} between steps.
    np.testing.assert_allclose(x[:, 0], 25 * np.exp(-0.1 * t), rtol=1e-7)


def test_bad_arguments_name_the_argument():
    a = loads(THERMOSTAT)
    with pytest.raises(ValueError, match="record='full'"):
        simulate(a, record="full")
    with pytest.raises(ValueError, match="horizon="):
        simulate(a, horizon=float("nan"))


def test_any_expression_can_be_evaluated_along_a_trace():
    from hybrid import ExpressionError, compile_expression
    a = loads(BALL)
    tr = simulate(a).trace(0)
    energy = compile_expression(a, "v**2/2 + g*h")
    t, E = tr.segments[0].evaluate(energy, tr.parameters)
    np.testing.assert_allclose(E, 9.81 * 10.0, rtol=1e-8)   # conserved while falling
    below = compile_expression(a, "h <= 5")
    t, flag = tr.segments[0].evaluate(below, tr.parameters)
    assert flag.dtype == bool and not flag[0] and flag[-1]
    with pytest.raises(ExpressionError, match="did you mean"):
        compile_expression(a, "hh + 1")


def test_oscillating_guard_is_not_stepped_over():
    # With x' = 1 the integrator would take huge steps; sampled at a few points per
    # step, sin(20 x) aliases.  The guard holds only within 1 ms of t = 4.1626
    # (the first peak of sin(20t) above 1.004 - 0.001 t).
    text = """
name: alias
state: [x]
modes:
  a: {flow: {x: 1}}
  b: {flow: {x: 0}}
transitions:
  - {name: tick, from: a, to: b, when: "sin(20*x) + 0.001*x - 1.004 >= 0"}
initial: {mode: a, state: {x: 0}}
simulation: {horizon: 10}
"""
    tr = simulate(loads(text)).trace(0)
    tt = np.linspace(4.16, 4.1626, 200001)
    first = tt[np.argmax(np.sin(20 * tt) + 0.001 * tt - 1.004 >= 0)]
    assert [j.transition for j in tr.jumps] == ["tick"]
    assert tr.jumps[0].t == pytest.approx(first, abs=1e-7)


def test_guard_on_the_invariant_boundary_fires_instead_of_violating():
    # The natural bouncing ball: invariant h >= 0 and guard h <= 0 share a surface.
    text = BALL.replace("    lyapunov: v**2/2 + g*h\n",
                        "    lyapunov: v**2/2 + g*h\n    invariant: h >= 0\n")
    tr = simulate(loads(text), horizon=9).trace(0)
    assert tr.status is Status.HORIZON
    assert tr.n_jumps == 5
    np.testing.assert_allclose(tr.jump_times, ball_times(10.0, 9.81, 0.8, 5), atol=1e-9)


def test_deeply_nested_lets_compile_as_shared_values():
    # 40 lets, each using the previous one twice: expanded, the flow would be a tree
    # of 2**40 nodes; compiled, each let is computed once.
    lets = "\n".join(f"  a{k}: sin(a{k - 1}) + cos(a{k - 1})" for k in range(1, 40))
    text = f"""
name: chain
state: [x]
let:
  a0: x
{lets}
modes:
  m: {{flow: {{x: -a39}}}}
transitions:
  - {{from: m, to: m, when: a39 >= 2}}
initial: {{mode: m, state: {{x: 0.3}}}}
simulation: {{horizon: 0.5}}
"""
    start = time.perf_counter()
    c = compile_automaton(loads(text))
    assert time.perf_counter() - start < 5
    x = 0.3
    a = x
    for _ in range(39):
        a = math.sin(a) + math.cos(a)
    f = c.flows[0](np.zeros(1), np.array([[x]]), np.zeros((0, 1)), np.zeros((0, 1)))
    assert f[0, 0] == pytest.approx(-a, rel=1e-14)
    assert simulate(c).trace(0).status is Status.HORIZON
