"""verify.zeno against files written from outside (tests/data/redteam/z*.yaml) and
closed forms: every burst counts, jumps that stop are not Zeno, chatter means sliding
(Filippov) or shrinking dwell, error bars cover the exact accumulation time, runs cut
short are undecided, and the zeno verdict agrees with the other campaigns."""
import math
import os
import random

import numpy as np
import pytest

from hybrid import compile_automaton, load, loads, simulate
from verify import check
from verify.zeno import (SCENARIO_SAMPLES, ZenoOptions, analyze_run, find_accumulations,
                         fit_accumulation, structural_check, summarize)

DATA = os.path.join(os.path.dirname(__file__), "data")
RED = os.path.join(DATA, "redteam")
G = 9.81


def run_file(path_or_text, horizon=None, **overrides):
    """(compiled, trace, ZenoRun, ZenoResult) of the nominal run."""
    if os.path.exists(path_or_text):
        a = load(path_or_text, overrides=overrides or None)
    else:
        a = loads(path_or_text, overrides=overrides or None)
    c = compile_automaton(a)
    h = horizon if horizon is not None else a.simulation.horizon
    tr = simulate(c, horizon=h, record="steps").trace(0)
    opts = ZenoOptions(horizon=h)
    run = analyze_run(c, tr, opts)
    return c, tr, run, summarize([run], opts, structural=structural_check(c, [run]))


# --------------------------------------------------------------- closed forms
def ball_zeno_time(h0, g, e):
    """HyEQ ball: t_Z = t1 + 2 v1 e / (g (1 - e)), t1 = sqrt(2 h0/g), v1 = g t1."""
    t1 = math.sqrt(2 * h0 / g)
    return t1 + 2 * g * t1 * e / (g * (1 - e))


def cycle_ball_zeno_time(h0, g, restitutions):
    """A ball whose k-th bounce has restitution e[k mod p]: t_Z = t1 + (2/g) sum v_k,
    v_k = v1 prod_{i<=k} e_i, summed as a geometric series over whole cycles."""
    t1 = math.sqrt(2 * h0 / g)
    v1 = g * t1
    partial, prod = [], 1.0
    for e in restitutions:
        prod *= e
        partial.append(prod)
    return t1 + 2 * v1 / g * sum(partial) / (1 - prod)


HYEQ = """
name: hyeq-ball
state: [h, v]
parameters: {g: 9.81, e: 0.8, h0: 1.0}
modes:
  fall: {flow: {h: v, v: -g}}
transitions:
  - {name: bounce, from: fall, to: fall, when: h <= 0, provided: v < 0, reset: {v: -e*v}}
initial: {mode: fall, state: {h: h0, v: 0}}
simulation: {horizon: 10, max_jumps: 2000}
"""

#: Zhang et al.'s ball (Acumen's 22_set_at_zeno: t_Z = 3 sqrt(0.4)) with a second
#: floor: the simulator leaks through the first accumulation point and the ball
#: starts a second burst on the floor below (t_Z2 = t_Z + sqrt(0.2) + 2 sqrt(20)/10).
TWO_FLOORS = """
name: set-at-zeno-two-floors
state: [x, v]
parameters: {g: 10, e: 0.5}
modes:
  fall: {flow: {x: v, v: -g}}
transitions:
  - {name: floor, from: fall, to: fall, when: x <= 0, provided: v < 0, reset: {v: -e*v}}
  - {name: cellar, from: fall, to: fall, when: x <= -1, provided: v < 0,
     reset: {v: -e*v}}
initial: {mode: fall, state: {x: 2, v: 0}}
simulation: {horizon: 13}
"""
TZ_ZHANG = 3 * math.sqrt(0.4)


# --------------------------------------------------------------- redteam files
def test_z1_period_five_ball_is_zeno_at_the_closed_form_time():
    c, tr, run, res = run_file(os.path.join(RED, "z1.yaml"))
    tz = cycle_ball_zeno_time(5.0, G, (0.9, 0.5, 0.8, 0.6, 0.7))
    assert tz == pytest.approx(5.951247, abs=1e-6)
    assert res.verdict == "fail" and res.kind == "zeno"
    assert run.accumulation.period == 5
    assert run.accumulation.period_ratio == pytest.approx(0.9 * 0.5 * 0.8 * 0.6 * 0.7,
                                                          rel=1e-6)
    assert abs(res.zeno_time - tz) <= res.zeno_time_error
    assert res.zeno_time_error < 1e-6


@pytest.mark.slow
def test_z1_detection_does_not_depend_on_a_fixed_period():
    # The same ball with 7 and 11 restitutions per cycle (periods 7 and 11).
    for es in [(0.9, 0.5, 0.8, 0.6, 0.7, 0.85, 0.55),
               (0.7, 0.8, 0.9, 0.6, 0.75, 0.85, 0.65, 0.9, 0.8, 0.7, 0.6)]:
        n = len(es)
        modes = "\n".join(f"  b{i}: {{flow: {{h: v, v: -g}}}}" for i in range(n))
        trans = "\n".join(f"  - {{from: b{i}, to: b{(i + 1) % n}, when: h <= 0, "
                          f"provided: v < 0, reset: {{v: -{e}*v}}}}"
                          for i, e in enumerate(es))
        text = (f"name: cycle{n}\nstate: [h, v]\nparameters: {{g: 9.81}}\nmodes:\n"
                f"{modes}\ntransitions:\n{trans}\ninitial: {{mode: b0, state: "
                f"{{h: 2, v: 0}}}}\nsimulation: {{horizon: 12, max_jumps: 3000}}\n")
        tz = cycle_ball_zeno_time(2.0, G, es)
        c, tr, run, res = run_file(text, horizon=min(12.0, tz + 1))
        assert res.kind == "zeno", (n, res.explanation)
        assert run.accumulation.period == n
        assert abs(res.zeno_time - tz) <= res.zeno_time_error


def test_z2_transversal_oscillator_is_not_chatter_short_horizon():
    # 100 s instead of the file's 1000 s (the quick version; see the slow test).
    c, tr, run, res = run_file(os.path.join(RED, "z2.yaml"), horizon=100)
    assert tr.n_jumps == 31
    assert np.allclose(np.diff(tr.jump_times), math.pi, rtol=1e-6)
    assert run.chatter is None and run.accumulations == ()
    assert res.verdict == "pass" and res.kind == "none"


@pytest.mark.slow
def test_z2_file_as_written_passes():
    a = load(os.path.join(RED, "z2.yaml"))
    report = check.run_checks(a, check.plan_checks(a), path=os.path.join(RED, "z2.yaml"),
                              progress=False)
    z = next(r for r in report.results if r.check == "zeno")
    assert z.verdict == "pass" and z.kind == "none"
    assert z.jumps == 318                       # 1000 / pi crossings, dwell pi


def test_z2_the_same_flows_on_a_sliding_surface_chatter():
    # The flows point into y = 0 from both sides (y' = -1 above, +1 below): sliding.
    text = open(os.path.join(RED, "z2.yaml")).read().replace(
        "upper:\n    flow: {x: -w*y, y: w*x}", "upper:\n    flow: {x: -w*y, y: -1}"
    ).replace("lower:\n    flow: {x: -w*y, y: w*x}", "lower:\n    flow: {x: -w*y, y: 1}"
              ).replace("horizon: 1000", "horizon: 2, max_jumps: 300")
    assert "y: -1" in text and "y: 1}" in text
    c, tr, run, res = run_file(text)
    assert res.kind == "chatter" and res.verdict == "fail"
    assert run.chatter.sliding and run.chatter.common_surface


def test_z3_ball_that_comes_to_rest_is_not_zeno():
    c, tr, run, res = run_file(os.path.join(RED, "z3.yaml"))
    assert tr.n_jumps == 13 and tr.jumps[-1].transition == "stop"
    assert res.verdict == "pass" and res.kind == "none"
    # The contraction was seen and refuted: the run flowed on with no further jump.
    assert [a.outcome for a in run.accumulations] == ["stopped"]
    assert run.accumulations[0].zeno_time == pytest.approx(
        ball_zeno_time(5.0, G, 0.5), rel=1e-6)


def test_z3_with_a_rest_threshold_near_the_time_resolution_is_still_not_zeno():
    # vmin = 1e-7: 28 bounces, the last intervals ~2e-8 s, within the time resolution
    # of t_Z; the `stop` transition that ends the burst (taken nowhere else in it) and
    # the flow on in `rest` tell the jumps stop.
    c, tr, run, res = run_file(os.path.join(RED, "z3.yaml"), vmin=1e-7)
    assert tr.n_jumps == 28 and tr.jumps[-1].transition == "stop"
    assert res.kind == "none" and res.verdict == "pass"
    assert [a.outcome for a in run.accumulations] == ["stopped"]


def test_z3_cut_right_after_the_last_bounce_is_unknown_not_zeno():
    # The horizon ends 2e-4 s after the stop, before the next bounce would be due.
    c, tr, run, res = run_file(os.path.join(RED, "z3.yaml"), horizon=3.0286)
    assert res.verdict == "unknown" and res.kind == "undecided"


def test_ball_bouncing_forever_without_the_rest_mode_is_zeno():
    text = open(os.path.join(RED, "z3.yaml")).read().replace(
        "provided: v < -vmin, ", "provided: v < 0, ").replace(
        "provided: v >= -vmin and v < 0", "provided: v < -1e9")
    c, tr, run, res = run_file(text)
    assert res.kind == "zeno"
    assert abs(res.zeno_time - ball_zeno_time(5.0, G, 0.5)) <= res.zeno_time_error


def test_ball_whose_bounces_stop_and_that_falls_through_is_not_zeno():
    # Without a rest mode: the 14th impact is too slow for `provided`, the ball falls
    # through the floor; the jumps stop at a resolvable distance from t_Z.
    text = open(os.path.join(RED, "z3.yaml")).read().replace(
        "provided: v >= -vmin and v < 0", "provided: v < -1e9")
    c, tr, run, res = run_file(text)
    assert tr.n_jumps == 12 and res.kind == "none"


# --------------------------------------------------------------- error bars
@pytest.mark.parametrize("e,h0", [(0.8, 1.0), (0.3, 0.5), (0.5, 5.0),
                                  pytest.param(0.9, 2.0, marks=pytest.mark.slow)])
def test_hyeq_ball_error_bar_covers_the_closed_form(e, h0):
    tz = ball_zeno_time(h0, G, e)
    c, tr, run, res = run_file(HYEQ, horizon=tz + 0.5, e=e, h0=h0)
    assert res.kind == "zeno"
    assert abs(res.zeno_time - tz) <= res.zeno_time_error
    assert res.zeno_time_error < 1e-6 * (1 + tz)          # and the bar is informative


@pytest.mark.slow
def test_hyeq_ball_error_bar_property():
    hypothesis = pytest.importorskip("hypothesis")
    st = hypothesis.strategies

    @hypothesis.settings(max_examples=12, deadline=None, derandomize=True)
    @hypothesis.given(e=st.floats(0.3, 0.9), h0=st.floats(0.5, 5.0))
    def prop(e, h0):
        tz = ball_zeno_time(h0, G, e)
        c, tr, run, res = run_file(HYEQ, horizon=tz + 0.5, e=e, h0=h0)
        assert res.kind == "zeno"
        assert abs(res.zeno_time - tz) <= res.zeno_time_error

    prop()


def test_lee_seshia_two_tanks_zeno_at_four_seconds():
    path = os.path.join(os.path.dirname(__file__), "data", "literature",
                        "leeseshia_two_tanks.yaml")
    c, tr, run, res = run_file(path)
    assert res.kind == "zeno" and res.verdict == "fail"
    assert abs(res.zeno_time - 4.0) <= res.zeno_time_error < 1e-6


# --------------------------------------------------------------- every burst counts
@pytest.mark.parametrize("horizon", [2.5, 5.0, 11.0])
def test_zeno_is_found_at_every_horizon_past_t_z(horizon):
    c, tr, run, res = run_file(TWO_FLOORS, horizon=horizon)
    assert res.kind == "zeno" and res.verdict == "fail"
    assert abs(res.zeno_time - TZ_ZHANG) <= res.zeno_time_error < 1e-6
    reached = [a for a in run.accumulations if a.outcome == "reached"]
    if horizon > 4:
        # The second burst, on the floor below, is found too.
        tz2 = TZ_ZHANG + math.sqrt(0.2) + 2 * math.sqrt(20) * 0.5 / (10 * 0.5)
        assert len(reached) == 2
        assert abs(reached[1].zeno_time - tz2) <= reached[1].zeno_time_error


def test_synthetic_bursts_each_counted_and_stops_refuted():
    rng = random.Random(0)
    base = np.cumsum(0.6 ** np.arange(45))                  # reaches 1/0.4 = 2.5
    second = 10 + np.cumsum(0.5 ** np.arange(40))           # reaches 12
    accs = find_accumulations(np.concatenate([base, second]))
    assert [a.outcome for a in accs] == ["reached", "reached"]
    assert accs[0].zeno_time == pytest.approx(2.5) and accs[1].zeno_time == \
        pytest.approx(12.0)
    # A burst that stops 1e-3 s short of its limit, then steady jumps: refuted.
    stopped = np.concatenate([base[:12], base[11] + 1 + np.arange(30.0)])
    assert [a.outcome for a in find_accumulations(stopped)] == ["stopped"]
    assert fit_accumulation(stopped) is None
    # Order of the input does not matter (times are sorted), nor does jitter below
    # the time resolution.
    jitter = np.array([x + rng.uniform(-1e-12, 1e-12) for x in base])
    assert fit_accumulation(jitter).zeno_time == pytest.approx(2.5, abs=1e-8)


# --------------------------------------------------------------- runs cut short
def test_run_that_blows_up_is_unknown_not_none():
    text = """
name: blow-up
state: [x]
modes:
  m: {flow: {x: x**2}}
initial: {mode: m, state: {x: 1}}
simulation: {horizon: 3}
"""
    c, tr, run, res = run_file(text)
    assert tr.status.value != "horizon"
    assert res.kind == "undecided" and res.verdict == "unknown"
    assert tr.status.value in res.explanation


def test_ball_cut_by_max_jumps_before_t_z_is_unknown():
    text = HYEQ.replace("max_jumps: 2000", "max_jumps: 15")
    c, tr, run, res = run_file(text, e=0.8, h0=1.0)
    assert tr.status.value == "max_jumps"
    assert res.verdict == "unknown" and res.kind == "undecided"


def test_ball_whose_t_z_is_past_the_horizon_is_unknown():
    tz = ball_zeno_time(1.0, G, 0.9)                        # 8.58 s
    # ~30 bounces, contracting by 1.4 decades, then the horizon: not "none".
    c, tr, run, res = run_file(HYEQ, horizon=tz - 0.3, e=0.9, h0=1.0)
    assert tr.n_jumps > 20
    assert res.verdict == "unknown" and res.kind == "undecided"
    assert "did not reach" in res.explanation


# --------------------------------------------------------------- campaigns
LOOP = """
name: sometimes-instant
state: [x]
parameters: {c: 0.5}
modes:
  a: {flow: {x: -1}, lyapunov: x**2}
  b: {flow: {x: 1}, lyapunov: x**2}
transitions:
  - {name: down, from: a, to: b, when: x <= 0}
  - {name: up, from: b, to: a, when: x >= c}
initial: {mode: a, state: {x: 1}}
scenario:
  parameters:
    c: uniform(-1, 1)
simulation: {horizon: 3, max_jumps_per_instant: 20}
"""


def test_defaults_sample_the_scenario_and_say_so():
    a = loads(LOOP)
    plan = check.plan_checks(a, only="zeno")
    assert plan.zeno.samples == SCENARIO_SAMPLES
    report = check.run_checks(a, plan, progress=False)
    z = report.results[0]
    assert z.samples == SCENARIO_SAMPLES
    assert f"{SCENARIO_SAMPLES} scenario runs (seeds 0-{SCENARIO_SAMPLES - 1}) over 3 s" \
        in z.explanation
    # Some draws have c <= 0: after `down` at x = 0, `up` holds at once: instant loop.
    assert z.kind == "zeno_instant" and z.verdict == "fail"


def test_zeno_verdict_never_contradicts_the_mlf_campaign():
    text = LOOP + "checks:\n  mlf: {samples: 20}\n  zeno: {samples: 1}\n"
    a = loads(text)
    from hybrid.scenario import sample_scenario
    c = compile_automaton(a)
    cs = sample_scenario(c, range(20)).parameters["c"]
    assert cs[0] > 0 and (cs <= 0).any()          # seed 0 alone shows nothing
    report = check.run_checks(a, check.plan_checks(a), progress=False)
    mlf = next(r for r in report.results if r.check == "mlf")
    z = next(r for r in report.results if r.check == "zeno")
    assert mlf.incomplete_statuses.get("zeno_instant", 0) == int((cs <= 0).sum())
    assert z.kind == "zeno_instant" and z.verdict == "fail"
    assert "re-simulated from the mlf campaign" in z.explanation


def test_summary_is_reproducible_whatever_the_order_of_runs():
    from hybrid import simulate_scenario
    c = compile_automaton(loads(LOOP))
    opts = ZenoOptions(samples=8, horizon=3)
    runs = [analyze_run(c, t, opts) for t in simulate_scenario(
        c, range(8), horizon=3, record="steps").traces()]
    assert len({r.kind for r in runs}) == 2                 # instant loops and none
    a = summarize(runs, opts, structural=structural_check(c, runs))
    b = summarize(runs[::-1], opts, structural=structural_check(c, runs[::-1]))
    assert a.explanation == b.explanation and a.worst == b.worst
    assert a.kind == "zeno_instant" and a.worst["seed"] == min(
        r.seed for r in runs if r.kind == "zeno_instant")
