"""Property-based tests of the paper's robot (sims/robot/three_mode.yaml).

The example module of docs/testing.md: hypothesis draws states of a mode from its
lyapunov domain, and runs from the file's scenario; the assertions of verify.testing
say what failed, where, and the command that replays it.
"""
import math
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from verify.testing import (assert_converges, assert_lyapunov_decrease, assert_mlf,
                            assert_no_zeno, runs, seeded_scenarios, simulation_settings,
                            states)

ROBOT = Path(__file__).resolve().parent.parent / "sims" / "robot" / "three_mode.yaml"


# ---------------------------------------------------------------- one mode, one state
@settings(max_examples=50, deadline=None)
@given(states(ROBOT, "TT"))
def test_tracking_never_increases_V_TT(state):
    # V_TT = k1 e^2/2 + th^2/2 is only semidefinite along TT (V-dot = -K k2 th^2):
    # non-strict decrease.  strict=True fails at e.g. {y: 1, theta: 0}.
    assert_lyapunov_decrease(ROBOT, "TT", state)


@pytest.mark.parametrize("mode", ["OA", "GO"])
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_avoidance_and_orientation_decrease_strictly(mode, data):
    # OA's domain fixes the active obstacle (registers ox, oy, Ri, dir): the drawn
    # state carries them, as the lyapunov check assumes.
    state = data.draw(states(ROBOT, mode), label="state")
    assert_lyapunov_decrease(ROBOT, mode, state, strict=True)


@settings(max_examples=30, deadline=None)
@given(states(ROBOT, "GG"))
def test_go_to_goal_decreases_strictly_away_from_the_goal(state):
    # d = 0 is the goal P_t, where the heading atan2(0, 0) is not differentiable.
    assume(math.hypot(state["x"] - state["xt"], state["y"] - state["yt"]) > 1e-6)
    assert_lyapunov_decrease(ROBOT, "GG", state, strict=True)


# ---------------------------------------------------------------- whole runs
@simulation_settings(max_examples=6)
@given(runs(ROBOT, horizon=30, scenario=seeded_scenarios(ROBOT)))
def test_runs_satisfy_the_relaxed_mlf_condition(run):
    # modes [TT] and relax = delta from the file's checks.mlf; a failure names the
    # seed: `verify simulate sims/robot/three_mode.yaml --seed S --horizon 30`.
    assert_mlf(run)


@simulation_settings(max_examples=6)
@given(runs(ROBOT, horizon=30))
def test_runs_do_not_chatter_and_reach_every_goal_quickly(run):
    # Scenario values drawn by hypothesis: a failure shrinks to round numbers and is
    # replayed with `verify simulate ... --set oy1=0.5 --set y0=0.0 ...`.
    assert_no_zeno(run)
    times = assert_converges(run, "GG", "d <= dmin", bound=5.0)
    assert times, "every run of the scenario meets the first obstacle"
    assert run.status.value == "horizon"
