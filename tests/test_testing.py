"""verify.testing: hypothesis strategies and assertion helpers for automata.

Also the project's own properties written with the helpers (the MLF pair of
test_mlf.py, the Zeno examples of test_zeno.py, the decay time of test_convergence.py)
as property-based tests over the files' scenarios.
"""
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import find, given, settings
from hypothesis import strategies as st

import hybrid
from hybrid import ModelError, compile_automaton, load, loads, sample_scenario, simulate
from verify import cli
from verify.testing import (DEFAULT_HALF_WIDTH, NamedValues, Run, ScenarioValues,
                            assert_converges, assert_lyapunov_decrease, assert_mlf,
                            assert_no_zeno, compile_cached, load_automaton,
                            lyapunov_rate, replay_commands, runs, scenarios,
                            seeded_scenarios, simulate_run, simulation_settings,
                            state_domain, states)

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parent.parent
ROBOT = str(ROOT / "sims" / "robot" / "three_mode.yaml")
PASS = str(DATA / "plugin_pass.yaml")       # x' = -x + y, y' = -x - y, V = x^2 + y^2
FAIL = str(DATA / "plugin_fail.yaml")       # x' = -x + 4y, y' = -y, same wrong V
STABLE = str(DATA / "checks_linear_mlf.yaml")
UNSTABLE = str(DATA / "checks_linear_unstable.yaml")
BALL = str(DATA / "checks_bouncing_ball.yaml")
RELAY = str(DATA / "checks_relay.yaml")
THERMOSTAT = str(DATA / "checks_thermostat.yaml")
DECAY = str(DATA / "checks_decay.yaml")

EXACT = settings(database=None, derandomize=True, max_examples=200, deadline=None)

DISTRIBUTIONS = """
name: distributions
state: [x, y, z]
parameters: {a: 1.0, s: 0.5, b: 2.0, c: a + b}
modes:
  q:
    flow: {x: -x, y: -y, z: -z}
    lyapunov: x**2 + y**2 + z**2
initial:
  mode: q
  state: {x: c, y: 0, z: 1}
scenario:
  parameters:
    a: uniform(1, 3)
    b: choice(-1, 5, 7)
  state:
    y: normal(a, s)
    z: uniform(-2*s, 2*s)
checks:
  lyapunov:
    domain: {x: [1.5, 4]}
    equilibrium: {y: 2}
"""


def dist_automaton():
    return loads(DISTRIBUTIONS, "distributions.yaml")


# ============================================================ states
def test_states_come_from_the_lyapunov_domain_with_the_analyzers_default_box():
    a = dist_automaton()
    box = state_domain(a, "q")
    assert box == {"x": (1.5, 4.0), "y": (2 - DEFAULT_HALF_WIDTH, 2 + DEFAULT_HALF_WIDTH),
                   "z": (-DEFAULT_HALF_WIDTH, DEFAULT_HALF_WIDTH)}
    assert state_domain(a, "q", {"z": (0, 0.5)})["z"] == (0.0, 0.5)
    with pytest.raises(ValueError, match="not a state variable"):
        state_domain(a, "q", {"w": (0, 1)})
    with pytest.raises(ModelError, match="no mode named 'r'"):
        state_domain(a, "r")

    @EXACT
    @given(states(a, "q"))
    def inside(s):
        assert list(s) == ["x", "y", "z"]
        assert all(box[k][0] <= v <= box[k][1] for k, v in s.items())
    inside()


def test_robot_states_carry_the_registers_the_domain_fixes():
    box = state_domain(ROBOT, "OA")
    assert box["ox"] == (10.0, 10.0) and box["Ri"] == (1.3, 1.3)
    s = find(states(ROBOT, "OA"), lambda s: True, settings=EXACT)
    assert s["ox"] == 10.0 and s["dir"] == 1.0 and s["oy"] == 0.4
    assert set(s) == {"x", "y", "theta", "ox", "oy", "Ri", "dir"}


def simple(v, denominator=4):
    """A round number: a multiple of 1/denominator."""
    return float(v * denominator).is_integer()


def test_states_shrink_to_simple_numbers():
    s = find(states(ROBOT, "TT"), lambda s: s["y"] > 0.3 and s["theta"] < -1,
             settings=EXACT)
    assert s["x"] == 0.0 and s["y"] > 0.3 and s["theta"] < -1      # e.g. y 1, theta -2
    assert simple(s["y"]) and simple(s["theta"])
    s = find(states(dist_automaton(), "q"), lambda s: s["x"] > 2.2, settings=EXACT)
    assert simple(s["x"]) and simple(s["y"]) and s["z"] == 0.0


def test_states_respect_the_mode_invariant():
    a = loads("name: inv\nstate: [x]\nmodes:\n  q:\n    flow: {x: -1}\n"
              "    invariant: x >= 0.5\ninitial: {mode: q, state: {x: 1}}\n")

    @EXACT
    @given(states(a, "q"))
    def inside(s):
        assert 0.5 <= s["x"] <= 1
    inside()
    assert find(states(a, "q", invariant=False), lambda s: s["x"] < 0,
                settings=EXACT)["x"] == -1.0


# ============================================================ scenarios
def test_scenarios_follow_the_distributions_and_simulate_as_they_are():
    a = dist_automaton()
    c = compile_cached(a)

    @EXACT
    @given(scenarios(a))
    def draws(s):
        assert isinstance(s, ScenarioValues) and s.seed is None
        p = s.parameters
        assert list(p) == ["a", "b"] and 1 <= p["a"] <= 3 and p["b"] in (-1, 5, 7)
        assert 1 - 4 * 0.5 <= s.state["y"] <= 3 + 4 * 0.5     # normal(a, s): mu = 1
        assert -1 <= s.state["z"] <= 1
        assert s.state["x"] == pytest.approx(p["a"] + p["b"])  # c = a + b follows
        r = simulate(c, initial_state=s.state, parameters=s.parameters, horizon=0.5)
        assert r.trace(0).segments[0].x[0].tolist() == list(s.state.values())
        assert dict(zip(r.trace(0).parameter_names, r.trace(0).parameters))["c"] == \
            pytest.approx(p["a"] + p["b"])
    draws()


def test_scenarios_shrink_to_simple_values_and_seeded_ones_match_verify_check():
    s = find(scenarios(ROBOT), lambda s: s.state["y"] > 0.25, settings=EXACT)
    assert s.state["x"] == 0.0 and s.state["theta"] == 0.0 and simple(s.state["y"])
    assert list(s.parameters) == ["oy1", "oy2"]                  # e.g. 0.5 and -0.5
    assert all(simple(v, 10) for v in s.parameters.values())
    s = find(seeded_scenarios(ROBOT), lambda s: s.seed >= 3, settings=EXACT)
    assert s.seed == 3
    draw = sample_scenario(compile_cached(ROBOT), [3])
    assert list(s.state.values()) == draw.state[0].tolist()
    assert s.parameters == {k: v[0] for k, v in draw.parameters.items()}


def test_a_file_without_scenario_draws_its_nominal_run():
    s = find(scenarios(BALL), lambda s: True, settings=EXACT)
    assert s.state == {"h": 10.0, "v": 0.0} and not s.parameters


def test_named_values_are_a_read_only_mapping_and_a_numpy_row():
    v = NamedValues({"x": 1, "y": 2.5})
    assert dict(v) == {"x": 1.0, "y": 2.5} and v["y"] == 2.5 and len(v) == 2
    assert np.asarray(v).shape == (1, 2) and hash(v) == hash(NamedValues(v))
    with pytest.raises(KeyError):
        v["z"]
    with pytest.raises(AttributeError):
        v.extra = 1


# ============================================================ runs
def test_runs_are_traces_with_their_scenario_and_horizon():
    @settings(database=None, derandomize=True, max_examples=3, deadline=None)
    @given(runs(STABLE, horizon=4))
    def one(run):
        assert isinstance(run, Run) and run.horizon == 4.0
        assert run.status.value == "horizon" and run.t_final == 4.0   # trace attributes
        assert run.trace.segments[0].x[0].tolist() == list(run.scenario.state.values())
        assert run.automaton.name == "checks-linear-mlf"
    one()


# ============================================================ lyapunov decrease
def test_lyapunov_rate_is_grad_V_dot_f():
    V, vdot = lyapunov_rate(PASS, "q", {"x": 0.5, "y": -0.25})
    assert V == 0.3125 and vdot == pytest.approx(-2 * 0.3125)
    # the robot's GG in the paper's closed form (docs/lyapunov.md)
    s = {"x": 10.0, "y": 1.0, "theta": 0.5, "xt": 12.265, "yt": 0.0}
    _, vdot = lyapunov_rate(ROBOT, "GG", s)
    d = math.hypot(12.265 - 10, -1)
    th = math.atan2(-1, 2.265) - 0.5
    closed = -(1.5 * d**2 * math.cos(th)**2
               + 1.5 * (1 + d) * th * math.tanh(5 * th)) / (1 + d)
    assert vdot == pytest.approx(closed, rel=1e-12)


@EXACT
@given(states(PASS, "q"))
def test_a_correct_candidate_decreases_strictly(state):
    assert assert_lyapunov_decrease(PASS, "q", state, strict=True) <= 0


def test_a_wrong_candidate_shrinks_to_a_simple_counterexample():
    @EXACT
    @given(states(FAIL, "q"))
    def decreases(state):
        assert_lyapunov_decrease(FAIL, "q", state)
    with pytest.raises(AssertionError) as info:
        decreases()
    text = str(info.value)
    assert "Lyapunov decrease fails in mode q of" in text and "plugin_fail.yaml" in text
    # V-dot = -2x^2 + 8xy - 2y^2 > 0: a simple violating point (e.g. x = y = 1)
    point = re.search(r"at x = (\S+), y = (\S+)\n", text)
    x, y = float(point[1]), float(point[2])
    assert simple(x) and simple(y) and -2 * x * x + 8 * x * y - 2 * y * y > 0
    vdot = float(re.search(r"V-dot = (\S+) \(required", text)[1])
    assert vdot == -2 * x * x + 8 * x * y - 2 * y * y
    assert f"verify check {FAIL} --only lyapunov" in text


def test_semidefinite_decrease_passes_but_not_strictly():
    assert assert_lyapunov_decrease(ROBOT, "TT", {"x": 3, "y": 1, "theta": 0}) == 0
    assert_lyapunov_decrease(ROBOT, "TT", {"x": 0, "y": 0, "theta": 0}, strict=True)
    with pytest.raises(AssertionError, match="V-dot < 0 away from the equilibrium"):
        assert_lyapunov_decrease(ROBOT, "TT", {"x": 3, "y": 1, "theta": 0}, strict=True)
    with pytest.raises(ValueError, match="missing theta"):
        assert_lyapunov_decrease(ROBOT, "TT", {"x": 3, "y": 1})
    with pytest.raises(ValueError, match="no lyapunov candidate"):
        assert_lyapunov_decrease(DECAY, "done", {"x": 1})


# ============================================================ MLF
@simulation_settings(max_examples=5, database=None, derandomize=True)
@given(runs(STABLE, horizon=20, scenario=seeded_scenarios(STABLE)))
def test_stable_switched_system_satisfies_mlf_on_every_run(run):
    r = assert_mlf(run)
    assert r.violation is None and r.switch_ins > 3


def test_unstable_switching_fails_with_the_seed_that_replays_it(capsys):
    @simulation_settings(max_examples=5, database=None, derandomize=True)
    @given(runs(UNSTABLE, horizon=20, scenario=seeded_scenarios(UNSTABLE)))
    def mlf(run):
        assert_mlf(run)
    with pytest.raises(AssertionError) as info:
        mlf()
    text = str(info.value)
    assert "MLF condition violated" in text and "(seed 0)" in text
    assert "switch_in" in text and "V_q1 at the switch into q1" in text
    assert f"verify simulate {UNSTABLE} --seed 0 --horizon 20.0" in text
    assert f"verify plot {UNSTABLE} --seed 0 --horizon 20.0" in text
    # the command replays the run: the same jumps
    zero = find(seeded_scenarios(UNSTABLE, seeds=st.just(0)), lambda s: True,
                settings=EXACT)
    run = simulate_run(UNSTABLE, zero, horizon=20)
    assert cli.main(["simulate", UNSTABLE, "--seed", "0", "--horizon", "20.0"]) == 0
    replay = json.loads(capsys.readouterr().out)
    assert [j["t"] for j in replay["jumps"]] == [j.t for j in run.jumps]


def test_mlf_options_come_from_the_file_and_can_be_overridden():
    # On the reference (V_TT = 0 at the start) the paper needs its delta: the robot
    # rejoins TT with V_TT <= max(V_TT(t_k-1), delta), delta = relax = 0.01.
    start = find(scenarios(ROBOT), lambda s: True, settings=EXACT)
    assert start.state == {"x": 0, "y": 0, "theta": 0}
    run = simulate_run(ROBOT, start, horizon=30)
    assert assert_mlf(run).violation is None             # modes [TT], relax 0.01
    with pytest.raises(AssertionError, match=r"(?s)drawn values, no seed.*relax 0,"):
        assert_mlf(run, relax=0.0)
    # A Trace with its automaton; other modes: V_GG is not an MLF across obstacles
    # (each obstacle has its own goal P_t), which is why the file lists only TT.
    with pytest.raises(AssertionError, match="V_GG at the switch into GG at t="):
        assert_mlf(run.trace, ROBOT, modes=["GG"])
    with pytest.raises(TypeError, match="needs its automaton"):
        assert_mlf(run.trace)


def test_drawn_runs_replay_from_the_command_line(capsys):
    s = find(scenarios(ROBOT), lambda s: s.state["y"] > 0.25, settings=EXACT)
    run = simulate_run(ROBOT, s, horizon=30)
    cmds = replay_commands(run)
    # the drawn obstacles where they differ from the file's (0.4, -0.5), and y through
    # the parameter of its initial state (y: y0)
    nominal = {"oy1": 0.4, "oy2": -0.5}
    sets = "".join(f" --set {k}={v!r}" for k, v in s.parameters.items() if v != nominal[k])
    assert cmds[0] == f"verify simulate {ROBOT} --horizon 30.0{sets} --set y0={s.state['y']!r}"
    assert cli.main(cmds[0].split()[1:]) == 0
    replay = json.loads(capsys.readouterr().out)
    assert [j["t"] for j in replay["jumps"]] == [j.t for j in run.jumps]
    assert list(replay["final"]["state"].values()) == run.x_final.tolist()
    # no parameter sets this initial state: the Python call, which replays it too
    s = find(scenarios(UNSTABLE), lambda s: True, settings=EXACT)
    run = simulate_run(UNSTABLE, s, horizon=5)
    (call,) = replay_commands(run)
    assert call.startswith("hybrid.simulate(hybrid.load(")
    again = eval(call, {"hybrid": hybrid})          # noqa: S307 - our own text
    assert again.x_final.tolist() == run.x_final.tolist()


# ============================================================ Zeno
def test_zeno_chatter_and_clean_runs():
    with pytest.raises(AssertionError) as info:
        assert_no_zeno(simulate_run(BALL))
    text = str(info.value)
    assert text.startswith("zeno in ") and "accumulation at t_Z = 12.85" in text
    assert f"verify check {BALL} --only zeno" in text
    with pytest.raises(AssertionError, match=r"(?s)chatter in .*the nominal run.*pos <-> neg"):
        assert_no_zeno(simulate_run(RELAY))
    assert assert_no_zeno(simulate_run(THERMOSTAT, horizon=100)).kind == "none"
    clock = simulate_run(DATA / "plugin_unknown.yaml")
    with pytest.raises(AssertionError, match="undecided"):
        assert_no_zeno(clock)
    assert assert_no_zeno(clock, allow_undecided=True).kind == "undecided"


@simulation_settings(max_examples=5, database=None, derandomize=True)
@given(runs(STABLE, horizon=20))
def test_switched_linear_runs_are_not_zeno(run):
    assert assert_no_zeno(run).kind == "none"


# ============================================================ convergence
@simulation_settings(max_examples=10, database=None, derandomize=True)
@given(runs(DECAY, horizon=20))
def test_decay_reaches_xf_in_its_closed_form_time(run):
    k, x0 = run.scenario.parameters["k"], run.scenario.state["x"]
    exact = math.log(x0 / 0.1) / k
    (t,) = assert_converges(run, "decay", "x <= xf", bound=exact + 1e-6)
    assert t == pytest.approx(exact, rel=1e-6)
    with pytest.raises(AssertionError, match="the target holds only"):
        assert_converges(run, "decay", "x <= xf", bound=exact - 1e-3)


def test_entries_that_leave_the_mode_are_decided_only_when_held():
    a = loads("name: leave\nstate: [x]\nmodes:\n  a: {flow: {x: -x}}\n"
              "  b: {flow: {x: 0}}\ntransitions:\n  - {from: a, to: b, when: t >= 0.5}\n"
              "initial: {mode: a, state: {x: 1}}\nsimulation: {horizon: 5}\n")
    run = simulate_run(a)
    assert assert_converges(run, "a", "x <= 0.1", bound=1) == [None]
    with pytest.raises(AssertionError, match="with a held from the entry"):
        assert_converges(run, "a", "x <= 0.1", bound=1, hold=True)
    (t,) = assert_converges(run, "a", "x <= 0.1", bound=3, hold=True)
    assert t == pytest.approx(math.log(10), rel=1e-8)
    with pytest.raises(AssertionError, match="stayed 4.5 s in b"):
        assert_converges(run, "b", "x <= 0.1", bound=2)


# ============================================================ caches
def test_files_are_compiled_once_per_content(tmp_path):
    path = tmp_path / "a.yaml"
    path.write_text(open(PASS).read())
    c1 = compile_cached(str(path))
    assert compile_cached(str(path)) is c1 and load_automaton(str(path)) is c1.automaton
    a = load(PASS)
    assert compile_cached(a) is compile_cached(a)
    c = compile_automaton(a)
    assert compile_cached(c) is c and load_automaton(c) is a
    path.write_text(open(PASS).read().replace("x: -x + y", "x: -2*x + y"))
    assert compile_cached(str(path)) is not c1          # new content, new compile
    fast = load_automaton(ROBOT, {"K": 2.0})
    assert fast is load_automaton(ROBOT, {"K": 2.0}) and fast is not load_automaton(ROBOT)
    assert fast.parameter_dict["K"] == 2.0
    with pytest.raises(TypeError, match="only accepted with a path"):
        load_automaton(a, {"K": 2.0})
    with pytest.raises(TypeError, match="expected a path"):
        compile_cached(42)


# ============================================================ docs
def test_the_documented_example_module_is_the_robot_test_module():
    doc = (ROOT / "docs" / "testing.md").read_text(encoding="utf-8")
    section = doc.split("## A complete example: the robot", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert code == (ROOT / "tests" / "test_robot_properties.py").read_text(encoding="utf-8")
