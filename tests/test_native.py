"""The numba backend against the numpy reference: same statuses, messages, jumps,
records and campaign counts.

The kernel performs the reference's floating-point operations in the reference's
order and calls numpy's own elementary functions (hybrid.native.parity calibrates
which implementation numpy uses on this machine), so on a machine where every
function the automaton uses was matched the results are bit for bit equal, and the
tests assert that.  Where some function had no exact match (``parity.report()``),
results agree to the integration's accuracy only: jump times within
``JUMP_TIME_TOL`` s (the lead's requirement) and final states within
``STATE_TOL`` (relative to the state's size: 100 x rtol of the robot's 1e-9 covers
an ulp difference propagated through a 40 s run and an event located one
``event_tol`` later, 1e-10 s at speed <= 1).

All kernels are compiled once into a per-session cache directory (cold), and shared
by the tests of this module.
"""
from __future__ import annotations

import dataclasses
import importlib
import os

import numpy as np
import pytest
from hypothesis import given, settings as hsettings, strategies as st

import hybrid
from hybrid import ModelError, Status, compile_automaton, load, loads, simulate
from hybrid.scenario import simulate_scenario

numba = pytest.importorskip("numba")

from hybrid.native import cache, choose_backend, decline_reason, parity  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOT = os.path.join(ROOT, "sims", "robot", "three_mode.yaml")
#: Jump times of the two backends agree to this [s] (exactly where parity holds).
JUMP_TIME_TOL = 1e-9
#: Final states agree to this, relative to max(1, |x|) (exactly where parity holds).
STATE_TOL = 1e-7


@pytest.fixture(scope="module", autouse=True)
def kernel_cache(tmp_path_factory):
    """A fresh kernel cache for this session: every kernel here compiles cold."""
    folder = tmp_path_factory.mktemp("hybrid-verify-cache")
    old = os.environ.get(cache.CACHE_ENV)
    os.environ[cache.CACHE_ENV] = str(folder)
    # the rest of the suite pins the reference backend (tests/conftest.py); here
    # "auto" is what is tested
    from hybrid.native import BACKEND_ENV
    pinned = os.environ.pop(BACKEND_ENV, None)
    yield folder
    if pinned is not None:
        os.environ[BACKEND_ENV] = pinned
    if old is None:
        os.environ.pop(cache.CACHE_ENV, None)
    else:
        os.environ[cache.CACHE_ENV] = old


_COMPILED: dict[str, hybrid.CompiledAutomaton] = {}


def compiled(path: str) -> hybrid.CompiledAutomaton:
    """Each file compiled once for the module."""
    if path not in _COMPILED:
        _COMPILED[path] = compile_automaton(load(path))
    return _COMPILED[path]


def exact() -> bool:
    """Whether calibration matched numpy's every elementary function here."""
    return not parity.report()


def assert_same(native, reference) -> None:
    """The two BatchResults describe the same runs (bit for bit where parity holds)."""
    assert native.backend == "numba" and reference.backend == "numpy"
    assert native.status == reference.status
    assert native.messages == reference.messages or not exact()
    assert np.array_equal(native.n_jumps, reference.n_jumps)
    assert native.mode == reference.mode
    for i in range(len(native)):
        a, b = native.trace(i), reference.trace(i)
        assert [j.transition for j in a.jumps] == [j.transition for j in b.jumps], i
        if a.jumps:
            assert np.max(np.abs(a.jump_times - b.jump_times)) <= JUMP_TIME_TOL, i
    scale = np.maximum(1.0, np.abs(reference.x))
    close = np.abs(native.x - reference.x) <= STATE_TOL * scale
    assert np.all(close | (np.isnan(native.x) & np.isnan(reference.x)))
    if exact():
        assert np.array_equal(native.t, reference.t)
        assert np.array_equal(native.x, reference.x, equal_nan=True)
        assert np.array_equal(native.registers, reference.registers, equal_nan=True)


def assert_same_tables(native, reference) -> None:
    """The flat tables are the same arrays (steps, segments, dense output)."""
    a, b = native.tables(), reference.tables()
    for name in ("step_run", "step_segment", "segment_offset", "segment_mode"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    if not exact():
        return
    for name in ("t0", "h", "theta", "segment_t", "segment_x", "segment_registers",
                 "parameters"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert np.array_equal(a.y0[a.rows], b.y0[b.rows])
    assert np.array_equal(a.y1[a.rows], b.y1[b.rows])
    assert (a.Q is None) == (b.Q is None)
    if a.Q is not None:
        assert np.array_equal(a.Q[a.rows], b.Q[b.rows])


def both(c, seeds, **options):
    """The numba and numpy results of the scenario runs ``seeds``."""
    return (simulate_scenario(c, seeds, backend="numba", **options),
            simulate_scenario(c, seeds, backend="numpy", **options))


# ------------------------------------------------------------------ test automata
@pytest.mark.parametrize("path, record, seeds", [
    ("tests/data/bouncing_ball.yaml", "dense", range(12)),
    ("sims/gallery/egerstedt_stable.yaml", "steps", range(8)),  # crossed either way
])
def test_backends_agree_on_test_automata(path, record, seeds):
    c = compiled(os.path.join(ROOT, path))
    native, reference = both(c, seeds, record=record,
                             horizon=min(30.0, c.automaton.simulation.horizon))
    assert_same(native, reference)
    assert_same_tables(native, reference)
    if record != "jumps":
        assert native.trace(1).segments[0].x.shape == reference.trace(1).segments[0].x.shape


def test_backends_agree_on_the_robot():
    c = compiled(ROBOT)
    native, reference = both(c, range(50), record="dense")
    assert_same(native, reference)
    assert_same_tables(native, reference)
    a, b = native.trace(7), reference.trace(7)
    assert a.to_dict() == b.to_dict()
    assert np.array_equal(a.segments[2].dense[4], b.segments[2].dense[4]) or not exact()


# ------------------------------------------------------------------ every status
ZOO = """
name: zoo
state: [x, v]
parameters: {e: 0.5}
registers: {n: 0}
modes:
  ball:
    flow: {x: v, v: -9.81}
    invariant: x >= -1e-9
  loop_a: {flow: {x: -1, v: 0}}
  loop_b: {flow: {x: -1, v: 0}}
  blowup: {flow: {x: x**2, v: 0}}
  chatter: {flow: {x: -sign(x), v: 0}}
  leave:
    flow: {x: 1, v: 0}
    invariant: x <= 1
  pole: {flow: {x: 1/x, v: 0}}
  badreset: {flow: {x: -1, v: 0}}
transitions:
  - {name: bounce, from: ball, to: ball, when: x <= 0, provided: v < 0,
     reset: {v: -e*v, n: n + 1}}
  - {name: a-b, from: loop_a, to: loop_b, when: x <= 0}
  - {name: b-a, from: loop_b, to: loop_a, when: x <= 0}
  - {name: nan, from: badreset, to: badreset, when: x <= 0, reset: {x: sqrt(x - 1)}}
initial: {mode: ball, state: {x: 1, v: 0}}
simulation: {horizon: 5, max_jumps: 40, max_jumps_per_instant: 20}
"""

#: (initial mode, initial x values, statuses expected among the runs)
ZOO_RUNS = [
    ("ball", [1.0, 2.0, 0.0, -1.0], {Status.HORIZON, Status.MAX_JUMPS,
                                     Status.INVARIANT_VIOLATED}),
    ("loop_a", [-1.0, 0.5], {Status.ZENO_INSTANT}),
    ("blowup", [1.0, 0.5], {Status.NON_FINITE, Status.STEP_UNDERFLOW}),
    ("chatter", [0.3], {Status.STEP_UNDERFLOW}),
    ("leave", [0.5, 2.0], {Status.INVARIANT_VIOLATED}),
    ("pole", [0.0], {Status.NON_FINITE}),
    ("badreset", [0.5], {Status.NON_FINITE}),
]


@pytest.fixture(scope="module")
def zoo():
    return compile_automaton(loads(ZOO, "zoo.yaml"))


@pytest.mark.parametrize("mode, xs, expected", ZOO_RUNS)
def test_every_status_and_message_is_the_references(zoo, mode, xs, expected):
    x0 = np.array([[x, 0.0] for x in xs])
    runs = [simulate(zoo, initial_state=x0, initial_mode=mode, record="dense",
                     backend=b) for b in ("numba", "numpy")]
    assert_same(*runs)
    assert_same_tables(*runs)
    assert runs[0].messages == runs[1].messages
    assert set(runs[1].status) <= expected and set(runs[1].status) & expected


def test_the_work_budget_is_the_references(zoo, monkeypatch):
    sim = importlib.import_module("hybrid.simulate")   # the package exports a function
    monkeypatch.setattr(sim, "MAX_RUN_STEPS", 30)
    runs = [simulate(zoo, n=2, record="jumps", backend=b) for b in ("numba", "numpy")]
    assert runs[0].status == runs[1].status == (Status.MAX_STEPS,) * 2
    assert runs[0].messages == runs[1].messages
    assert "30 steps plus jumps" in runs[0].messages[0]
    assert_same(*runs)
    assert_same_tables(*runs)      # record level "jumps": segments, no steps


def test_records_grow_past_their_first_capacity(zoo, monkeypatch):
    """Runs whose steps and jumps do not fit the first record arrays are simulated
    again into grown arrays: the same records."""
    from hybrid.native import backend

    for name in ("STEPS_PER_RUN", "JUMPS_PER_RUN", "MIN_STEPS", "MIN_JUMPS"):
        monkeypatch.setattr(backend, name, 1)
    x0 = [[1.0, 0.0], [1.5, 0.0], [2.0, 0.0]]
    runs = [simulate(zoo, initial_state=x0, record="dense", backend=b)
            for b in ("numba", "numpy")]
    assert runs[0].n_jumps.sum() > 8
    assert_same(*runs)
    assert_same_tables(*runs)


# ------------------------------------------------------------------ campaigns
def test_campaign_counts_are_the_references():
    from verify.campaign import run_campaign
    from verify.mlf import MLFConsumer, MLFOptions

    a = load(ROBOT)
    options = MLFOptions(modes=("TT",), samples=64, horizon=40.0, relax=0.01)
    records = {}
    for backend in ("numba", "numpy"):
        c = compile_automaton(dataclasses.replace(
            a, simulation=dataclasses.replace(a.simulation, backend=backend)))
        res = run_campaign(c, [MLFConsumer(options)], seed=0, horizon=40.0,
                           progress=False)
        records[backend] = res.records[0]
    mine, ref = records["numba"], records["numpy"]
    assert [r.status for r in mine] == [r.status for r in ref]
    assert [r.violation is None for r in mine] == [r.violation is None for r in ref]
    assert [r.switch_ins for r in mine] == [r.switch_ins for r in ref]
    assert [r.points for r in mine] == [r.points for r in ref]
    if exact():
        assert mine == ref


# ------------------------------------------------------------------ a property
LINE = """
name: line
state: [x]
parameters: {v: 1.0, w: 1.0, c: 0.5, s: 1.0}
modes:
  a: {flow: {x: v*cos(w*t)}}
  b: {flow: {x: -v}}
transitions:
  - {name: cross, from: a, to: b, when: s*(x - c) >= 0}
  - {name: back, from: b, to: a, when: x <= c - 1}
initial: {mode: a, state: {x: 0}}
simulation: {horizon: 6, max_jumps: 50}
"""


@hsettings(max_examples=12, deadline=None, derandomize=True)
@given(x0=st.floats(-2, 2), v=st.floats(0.1, 3), w=st.floats(0, 6),
       c=st.floats(-2, 2), s=st.sampled_from([-1.0, 1.0]),
       method=st.sampled_from(["dopri5", "dop853"]))
def test_random_1d_guards_agree(x0, v, w, c, s, method):
    """Oscillating 1-D flows crossing a level either way (dips and peaks between
    samples included): same jumps and statuses."""
    if "line" not in _COMPILED:
        _COMPILED["line"] = compile_automaton(loads(LINE, "line.yaml"))
    c_ = _COMPILED["line"]
    settings = dataclasses.replace(c_.automaton.simulation, method=method)
    params = {"v": [v, 2 * v], "w": [w, w], "c": [c, c], "s": [s, s]}
    runs = [simulate(c_, initial_state=[[x0], [x0]], parameters=params,
                     settings=settings, record="steps", backend=b)
            for b in ("numba", "numpy")]
    assert_same(*runs)
    assert_same_tables(*runs)


# ------------------------------------------------------------------ choice, declines
SWITCHED = os.path.join(ROOT, "tests", "data", "switching", "slow_switch.yaml")


def test_switching_transitions_decline_and_auto_falls_back():
    c = compiled(SWITCHED)
    why = decline_reason(c)
    assert why and "switching" in why
    r = simulate_scenario(c, range(100), record="jumps", horizon=1.0)
    assert r.backend == "numpy" and "switching" in r.backend_note
    with pytest.raises(ValueError, match="switching"):
        simulate(c, record="jumps", backend="numba")


def test_auto_compiles_only_when_it_pays(zoo):
    c = compiled(os.path.join(ROOT, "tests", "data", "bouncing_ball.yaml"))
    assert choose_backend(c, c.automaton.simulation, None, 1000) == ("numba", "")
    # Compiled by the tests above, but a small batch still runs numpy: the choice
    # depends on the batch, not on the process's history.
    assert simulate(c, n=1, horizon=1.0).backend == "numpy"
    fresh = compile_automaton(loads(ZOO, "zoo.yaml"))
    small = simulate(fresh, n=1, horizon=0.1)
    assert small.backend == "numpy" and "numba not used" in small.backend_note
    assert simulate(fresh, n=1, horizon=0.1, backend="numpy").backend_note == ""
    with pytest.raises(ValueError, match="backend"):
        simulate(fresh, n=1, backend="fortran")


def test_the_environment_chooses_where_the_file_says_auto(monkeypatch):
    from hybrid.native import BACKEND_ENV

    c = compiled(os.path.join(ROOT, "tests", "data", "bouncing_ball.yaml"))
    monkeypatch.setenv(BACKEND_ENV, "numpy")
    assert simulate(c, n=200, horizon=0.1, record="jumps").backend == "numpy"
    assert simulate(c, n=2, horizon=0.1, backend="numba").backend == "numba"


def test_simulation_backend_is_read_from_the_file():
    base = ZOO.replace("simulation: {", "simulation: {backend: numpy, ")
    a = loads(base, "zoo.yaml")
    assert a.simulation.backend == "numpy"
    assert simulate(a, n=200, horizon=0.1, record="jumps").backend == "numpy"
    assert loads(ZOO, "zoo.yaml").simulation.backend == "auto"
    with pytest.raises(ModelError) as err:
        loads(ZOO.replace("simulation: {", "simulation: {backend: numab, "), "zoo.yaml")
    text = str(err.value)
    assert "zoo.yaml:" in text and "simulation.backend" in text and "numba" in text


# ------------------------------------------------------------------ the disk cache
def test_kernels_are_cached_on_disk_by_content(kernel_cache):
    folder = kernel_cache / "kernels"
    modules = sorted(folder.glob("hv_*.py"))
    assert modules, "the tests above compiled kernels into the session's cache"
    index = list((folder / "__pycache__").glob("*run_batch*.nbi"))
    assert index, "numba keeps the compiled kernel next to its module"
    source = cache.kernel_source(parity.choices(folder))
    assert cache.load_module(source) is cache.load_module(source)


def test_an_unwritable_cache_falls_back_to_memory(tmp_path, monkeypatch):
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("")
    monkeypatch.setenv(cache.CACHE_ENV, str(blocker / "cache"))
    assert cache.cache_directory() is None
    source = ('"""t"""\nimport math\n\ndef f(a):\n    return a + 1.0\n\n'
              "JIT_NAMES = ('f',)\nCFUNC_KINDS = {}\nSIGNATURES = {}\n"
              "ENTRY_POINTS = ('f',)\nINLINE = ()\n")
    loaded = cache.load_module(source)
    assert loaded.path is None and loaded.module.f(1.0) == 2.0
