"""Registers in Lyapunov proofs: a register is a number only when it has that number
along every run (its initial value, never reset); otherwise no verdict but unknown."""
from __future__ import annotations

import numpy as np
import pytest

from hybrid import loads, simulate
from verify import check

ONE_MODE = """
name: reg
state: [x]
registers: {{r: {default}}}
modes:
  a:
    flow: {{x: r*x}}
    lyapunov: x**2
transitions:
{transitions}
initial: {{mode: a, state: {{x: 0.5}}, registers: {{r: {start}}}}}
simulation: {{horizon: 1}}
checks:
  lyapunov: {{domain: {{x: [-1, 1]}}}}
"""


def lyapunov_verdicts(text: str) -> dict:
    report = check(loads(text), only="lyapunov")
    return {c["mode"]: c for c in report.to_dict()["checks"]}


@pytest.mark.parametrize("default, start, verdict", [
    (-1, 1, "falsified"),      # the run grows like exp(t): r is 1, not its default -1
    (1, -1, "proved"),         # r is -1 along every run
    (-1, -1, "proved"),
])
def test_a_register_never_reset_is_its_initial_value(default, start, verdict):
    text = ONE_MODE.format(default=default, start=start, transitions="  []")
    got = lyapunov_verdicts(text)["a"]
    assert got["verdict"] == verdict
    # the run agrees: x(1) = 0.5 e^r
    x1 = simulate(loads(text)).trace(0).x_final[0]
    assert x1 == pytest.approx(0.5 * np.exp(start), rel=1e-6)
    if verdict == "falsified":
        assert got["vdot_at_counterexample"] > 0


def test_a_register_a_reset_changes_gives_unknown_with_the_reason():
    text = ONE_MODE.format(default=-1, start=-1,
                           transitions="  - {from: a, to: a, when: x <= 0.1, "
                                       "reset: {r: -r}}")
    got = lyapunov_verdicts(text)["a"]
    assert got["verdict"] == "unknown"
    assert any("register r is reset by a->a#1" in o for o in got["obstacles"])


def test_a_register_given_a_domain_is_proved_for_every_value_in_it():
    text = ONE_MODE.format(default=-1, start=-1,
                           transitions="  - {from: a, to: a, when: x <= 0.1, "
                                       "reset: {r: -2}}")
    text = text.replace("domain: {x: [-1, 1]}", "domain: {x: [-1, 1], r: [-2, -0.5]}")
    assert lyapunov_verdicts(text)["a"]["verdict"] == "proved"


SWITCHED = """
name: eg-registers
state: [x1, x2]
registers: {a: 0, b: 1}
modes:
  m1:
    flow: {x1: -0.1*x1 - x2, x2: 2*x1 - 0.1*x2}
    lyapunov: 2*x1**2 + x2**2
  m2:
    flow: {x1: -0.1*x1 - 2*x2, x2: x1 - 0.1*x2}
    lyapunov: x1**2 + 2*x2**2
transitions:
  - {from: m1, to: m2, when: a*x1 + b*x2 == 0}
  - {from: m2, to: m1, when: x2 == 0%s}
initial: {mode: m1, state: {x1: 1, x2: 0.1}, registers: %s}
simulation: {horizon: 20}
checks:
  lyapunov:
    switched: multiple
    synthesize: auto
    domain: {x1: [-1, 1], x2: [-1, 1]}
"""


@pytest.mark.parametrize("reset, registers", [
    ("", "{a: 1, b: 0}"),                       # started away from the defaults
    (", reset: {a: 1, b: 0}", "{a: 0, b: 1}"),  # changed by a reset
])
def test_switching_on_a_register_surface_of_an_unstable_system_is_not_proved(reset,
                                                                             registers):
    text = SWITCHED % (reset, registers)
    grows = np.linalg.norm(simulate(loads(text)).trace(0).x_final)
    assert grows > 10          # unstable: the runs spiral out
    got = lyapunov_verdicts(text)["multiple(m1,m2)"]
    assert got["verdict"] != "proved"
