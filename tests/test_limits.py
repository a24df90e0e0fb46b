"""Bounded time and memory on any file: the documented limits (docs/FORMAT.md, Limits).

Each file of tests/data/redteam/ handled here is asserted with its truth: refused with
exit status 2 naming the field and file:line, or a bounded run that ends with a
status, in a few seconds.
"""
from __future__ import annotations

import dataclasses
import importlib
import os
import time
import tracemalloc

import pytest

import hybrid
from hybrid import limits, loads
from hybrid.errors import ExpressionError, ModelError
from hybrid.expr import MAX_EXPONENT, parse_expression
from hybrid.model import symbol
from hybrid.scenario import sample_scenario
from verify.cli import main

DATA = os.path.join(os.path.dirname(__file__), "data", "redteam")
#: Wall-clock bound of one refusal or bounded run (generous: the machine is shared).
SECONDS = 30.0


def redteam(name: str) -> str:
    return os.path.join(DATA, name)


def run_cli(argv, capsys):
    t0 = time.perf_counter()
    code = main(argv)
    seconds = time.perf_counter() - t0
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return code, captured.out, captured.err, seconds


# ------------------------------------------------------------------ the redteam files
@pytest.mark.parametrize("command, name, fragments", [
    ("check", "y13_samples.yaml",
     ["y13_samples.yaml:10:", "checks.mlf.samples", "10,000,000"]),
    ("simulate", "y04_maxjumps.yaml",
     ["y04_maxjumps.yaml:8:", "simulation.max_jumps", "1,000,000"]),
    ("simulate", "y22_instantloop.yaml",
     ["y22_instantloop.yaml:10:", "simulation.max_jumps"]),
    ("simulate", "y11_maxstep.yaml",
     ["y11_maxstep.yaml:6:", "simulation.max_step", "expected max_step >="]),
    ("check", "e05_xpow.yaml",
     ["e05_xpow.yaml:1:", "modes.m.flow.x", "x**(10**10)", str(MAX_EXPONENT)]),
    ("check", "y23b_letbomb.yaml",
     ["y23b_letbomb.yaml:14:", "let.l11", "polynomial degree", "1,000"]),
    ("check", "y23c_letbomb_lyap.yaml",
     ["y23c_letbomb_lyap.yaml:14:", "let.l11", "polynomial degree"]),
])
def test_redteam_files_are_refused_quickly(command, name, fragments, capsys):
    argv = [command, redteam(name)] + (["--quiet"] if command == "check" else [])
    code, _, err, seconds = run_cli(argv, capsys)
    assert code == 2, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)
    assert seconds < SECONDS


@pytest.mark.parametrize("name", ["p1.yaml", "p3.yaml"])
def test_redteam_plots_come_out_with_text_shown_literally(name, tmp_path, capsys):
    out = tmp_path / "fig.png"
    code, stdout, err, seconds = run_cli(["plot", redteam(name), "--out", str(out)],
                                         capsys)
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out) in stdout
    assert seconds < SECONDS


def test_plot_text_is_escaped():
    from hybrid.plot import literal
    assert literal("robot $x^$") == r"robot \$x^\$"
    assert literal("_hidden").endswith("_hidden") and not literal("_hidden").startswith("_")
    assert literal("plain") == "plain"


def test_check_samples_on_the_command_line_is_bounded(capsys):
    code, _, err, _ = run_cli(["check", redteam("y13_samples.yaml"), "--samples",
                               str(limits.MAX_SAMPLES + 1), "--quiet"], capsys)
    assert code == 2 and "--samples" in err and "10,000,000" in err


# ------------------------------------------------------------------ simulation maxima
BASE = """\
name: s
state: [x]
modes:
  a: {flow: {x: 1}}
transitions:
  - {from: a, to: a, when: x >= 1, reset: {x: 0}}
initial: {mode: a, state: {x: 0}}
"""


@pytest.mark.parametrize("simulation, field", [
    ("{max_jumps: 1000001}", "simulation.max_jumps"),
    ("{max_jumps: 1e12}", "simulation.max_jumps"),
    ("{max_jumps_per_instant: 10001}", "simulation.max_jumps_per_instant"),
    ("{max_jumps_per_instant: 1000000000000}", "simulation.max_jumps_per_instant"),
    ("{horizon: 1e6, max_step: 1e-300}", "simulation.max_step"),
    ("{horizon: 100, max_step: 1e-5}", "simulation.max_step"),
    ("{horizon: 1e300, max_step: 1}", "simulation.max_step"),
])
def test_simulation_settings_above_the_maxima_are_refused(simulation, field):
    with pytest.raises(ModelError) as info:
        loads(BASE + f"simulation: {simulation}\n", "f.yaml")
    assert info.value.field == field
    assert str(info.value).startswith("f.yaml:8:")
    assert "docs/FORMAT.md" in str(info.value)


@pytest.mark.parametrize("simulation", [
    "{max_jumps: 1000000}", "{max_jumps_per_instant: 10000}",
    "{horizon: 100, max_step: 1e-4}", "{horizon: 1e9}", "{max_step: .inf}",
])
def test_simulation_settings_at_the_maxima_load(simulation):
    loads(BASE + f"simulation: {simulation}\n", "f.yaml")


def test_a_long_horizon_with_a_jump_per_second_ends_with_max_steps(monkeypatch):
    """horizon 1e9 with a jump every second: the work budget ends the run (a status,
    not an exception), quickly."""
    sim = importlib.import_module("hybrid.simulate")   # hybrid.simulate is also a function
    monkeypatch.setattr(sim, "MAX_RUN_STEPS", 300)
    a = loads(BASE + "simulation: {horizon: 1e9, max_jumps: 1000000}\n", "f.yaml")
    t0 = time.perf_counter()
    r = hybrid.simulate(a)
    assert time.perf_counter() - t0 < SECONDS
    assert r.status[0] == hybrid.Status.MAX_STEPS
    assert "MAX_RUN_STEPS" in r.messages[0] and "300" in r.messages[0]
    assert r.status[0].advice
    trace = r.trace(0)
    assert trace.to_dict()["status"] == "max_steps"


def test_the_budget_blames_max_step_when_it_cannot_reach_the_horizon(monkeypatch):
    sim = importlib.import_module("hybrid.simulate")   # hybrid.simulate is also a function
    monkeypatch.setattr(sim, "MAX_RUN_STEPS", 200)
    a = loads("name: s\nstate: [x]\nmodes:\n  m: {flow: {x: -x}}\n"
              "initial: {mode: m, state: {x: 1}}\nsimulation: {max_step: 0.01}\n")
    r = hybrid.simulate(a, horizon=100)       # 10^4 steps needed, 200 allowed
    assert r.status[0] == hybrid.Status.MAX_STEPS
    assert "simulation.max_step" in r.messages[0]


def test_a_tiny_max_step_given_through_the_api_is_blamed_in_the_status():
    a = loads("name: s\nstate: [x]\nmodes:\n  m: {flow: {x: -x}}\n"
              "initial: {mode: m, state: {x: 1}}\n")
    settings = dataclasses.replace(a.simulation, max_step=1e-300)
    t0 = time.perf_counter()
    r = hybrid.simulate(a, horizon=1e6, settings=settings)
    assert time.perf_counter() - t0 < SECONDS
    assert r.status[0] in (hybrid.Status.STEP_UNDERFLOW, hybrid.Status.MAX_STEPS)
    assert "max_step" in r.messages[0]


def test_the_budget_does_not_touch_ordinary_runs():
    a = hybrid.load(os.path.join(os.path.dirname(DATA), "bouncing_ball.yaml"))
    r = hybrid.simulate(a, horizon=3)
    assert r.status[0] == hybrid.Status.HORIZON


# ------------------------------------------------------------------ expressions
NAMES = {"x": symbol("x"), "k": symbol("k")}


@pytest.mark.parametrize("text, fragment", [
    ("x**(10**10)", "x**(10**10)"),
    ("x**1001", "1000"),
    ("x**-1001", "1000"),
    ("(x + 1)**(2**10)", "(x + 1)**(2**10)"),
    ("x**1e10", "1000"),
    ("10**10**10", "too large"),
    ("9**9**9", "too large"),
    ("2**2**2**2**2", "too large"),
    ("sin(10**10**4)", "too large"),
    ("1.0000001**(10**10)", "range of floating point"),
    ("1" * 5000, "syntax error"),
])
def test_huge_powers_are_refused_in_milliseconds(text, fragment):
    t0 = time.perf_counter()
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, NAMES)
    assert time.perf_counter() - t0 < 2.0
    assert fragment in str(info.value)


@pytest.mark.parametrize("text", ["x**1000", "x**-1000", "x**(1/3)", "x**2.5", "x**k",
                                  "2**1000", "(1 + 1e-9)**10**10", "exp(10**10)"])
def test_ordinary_powers_are_accepted(text):
    parse_expression(text, NAMES)


@pytest.mark.parametrize("text, char, column", [
    ("ſin(x)", "ſ", 1),            # Python would read sin(x)
    ("𝑥 + 1", "𝑥", 1),             # Python would read x + 1
    ("x +\u00a01", "\u00a0", 4),   # a no-break space
    ("2*x·x", "·", 4),
    ("x + ｋ", "ｋ", 5),            # fullwidth k, folded to k
])
def test_non_ascii_characters_are_refused_with_their_column(text, char, column):
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, NAMES)
    message = str(info.value)
    assert repr(char) in message and f"column {column}" in message
    assert info.value.column == column - 1


def test_non_ascii_in_a_file_names_file_line_and_field():
    text = ("name: s\nstate: [x]\nmodes:\n  m:\n    flow:\n      x: -ſin(x)\n"
            "initial: {mode: m, state: {x: 1}}\n")
    with pytest.raises(ModelError) as info:
        loads(text, "f.yaml")
    assert str(info.value).startswith("f.yaml:6:")
    assert info.value.field == "modes.m.flow.x"


# ------------------------------------------------------------------ lets
def let_chain(levels: int, step: str, use: str = "flow") -> str:
    lines = ["name: s", "state: [x]", "let:", "  l1: x"]
    for k in range(2, levels + 1):
        lines.append(f"  l{k}: " + step.format(p=f"l{k - 1}"))
    last = f"l{levels}"
    if use == "flow":
        lines += ["modes:", f"  m: {{flow: {{x: -x + 1e-300*{last}}}}}"]
    else:
        lines += ["modes:", f"  m: {{flow: {{x: -x}}, lyapunov: x**2 + 1e-300*{last}}}"]
    lines.append("initial: {mode: m, state: {x: 0.5}}")
    return "\n".join(lines) + "\n"


def test_a_let_chain_below_the_degree_limit_loads():
    loads(let_chain(10, "{p}*({p} + 1)"))          # degree 512


@pytest.mark.parametrize("use", ["flow", "lyapunov"])
def test_a_let_chain_above_the_degree_limit_is_refused_quickly(use):
    t0 = time.perf_counter()
    with pytest.raises(ModelError) as info:
        loads(let_chain(40, "{p}*({p} + 1)", use), "f.yaml")
    assert time.perf_counter() - t0 < 5.0
    assert info.value.field == "let.l11"             # degree 1024 > 1000
    assert "1,000" in str(info.value)


def test_a_let_chain_that_only_grows_in_size_still_loads_and_compiles():
    # Each let is computed once by the compiler: 2**40 nodes expanded, but cheap.
    t0 = time.perf_counter()
    hybrid.compile_automaton(loads(let_chain(40, "sin({p}) + cos({p})"), "f.yaml"))
    assert time.perf_counter() - t0 < SECONDS


def test_a_parameter_in_an_exponent_counts_with_its_value():
    text = ("name: s\nstate: [x]\nparameters: {k: 1e10}\nmodes:\n"
            "  m: {flow: {x: -x**k}}\ninitial: {mode: m, state: {x: 0.5}}\n")
    with pytest.raises(ModelError) as info:
        loads(text, "f.yaml")
    assert info.value.field == "modes.m.flow.x"


# ------------------------------------------------------------------ campaigns
def test_scenario_refuses_more_seeds_than_the_maximum_at_once():
    a = hybrid.load(redteam("y13_samples.yaml"))
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="MAX_SAMPLES"):
        sample_scenario(a, range(10**12))
    assert time.perf_counter() - t0 < 5.0
    draw = sample_scenario(a, range(5, 8))
    assert draw.seeds == (5, 6, 7)


class _StopAfter:
    """A consumer that asks for many runs and stops after the first chunk."""

    name = "stop"
    record = "jumps"

    def __init__(self, samples: int, keep: int):
        self.samples, self.n = samples, keep

    def analyze(self, compiled, trace):
        return trace.seed

    def keep(self, records):
        return self.n if len(records) >= self.n else None


def test_campaign_seeds_are_streamed_not_materialised():
    from verify.campaign import run_campaign
    c = hybrid.compile_automaton(hybrid.load(redteam("y13_samples.yaml")))
    tracemalloc.start()
    try:
        res = run_campaign(c, [_StopAfter(limits.MAX_SAMPLES, 3)], seed=0, horizon=0.1,
                           chunk=3, progress=False)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert res.records[0] == (0, 1, 2)
    # A list of the 3.3 million chunk starts alone would take > 100 MB.
    assert peak < 20e6


def test_campaign_refuses_more_than_the_maximum_samples():
    from verify.campaign import run_campaign
    c = hybrid.compile_automaton(hybrid.load(redteam("y13_samples.yaml")))
    with pytest.raises(ValueError, match="MAX_SAMPLES"):
        run_campaign(c, [_StopAfter(limits.MAX_SAMPLES + 1, 1)], seed=0, horizon=0.1,
                     progress=False)


def test_no_list_of_seeds_in_campaign_and_scenario():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for path in ("verify/campaign.py", "hybrid/scenario.py"):
        with open(os.path.join(root, path), encoding="utf-8") as handle:
            source = handle.read()
        assert "list(range(" not in source and "list(starts)" not in source, path
