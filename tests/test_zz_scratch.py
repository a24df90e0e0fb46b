from pathlib import Path
from hypothesis import given, settings
from verify.testing import *
ROBOT = "sims/robot/three_mode.yaml"
@settings(max_examples=50, deadline=None, database=None)
@given(states(ROBOT, "TT"))
def test_strict(state):
    assert_lyapunov_decrease(ROBOT, "TT", state, strict=True)

@simulation_settings(max_examples=10, database=None)
@given(runs("tests/data/checks_linear_unstable.yaml"))
def test_mlf_unstable(run):
    assert_mlf(run)

@simulation_settings(max_examples=10, database=None)
@given(runs("tests/data/checks_linear_unstable.yaml", scenario=seeded_scenarios("tests/data/checks_linear_unstable.yaml")))
def test_mlf_unstable_seeded(run):
    assert_mlf(run)

@simulation_settings(max_examples=10, database=None)
@given(runs("sims/robot/three_mode.yaml", horizon=30))
def test_conv(run):
    assert_converges(run, "GG", "d <= dmin", bound=2.0)
