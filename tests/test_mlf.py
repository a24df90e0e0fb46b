"""verify.mlf and verify.campaign: Branicky's MLF condition by Monte-Carlo."""
import functools
import json
import math
import os
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import compile_automaton, load, loads, simulate, simulate_scenario
from verify import cli
from verify.campaign import run_campaign
from verify.mlf import MLFConsumer, MLFOptions, MLFRun, Violation, check_run, summarize
from verify.stats import SPRT, clopper_pearson_upper

DATA = os.path.join(os.path.dirname(__file__), "data")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STABLE = os.path.join(DATA, "checks_linear_mlf.yaml")
UNSTABLE = os.path.join(DATA, "checks_linear_unstable.yaml")
THREE_MODE = os.path.join(ROOT, "sims", "robot", "three_mode.yaml")
HARD = os.path.join(ROOT, "sims", "robot", "hard_switching.yaml")


@functools.lru_cache(maxsize=None)
def compiled_of(path):
    return compile_automaton(load(path))


def campaign(path, options, **kw):
    compiled = compiled_of(path)
    res = run_campaign(compiled, [MLFConsumer(options)], seed=options.seed,
                       horizon=options.horizon, path=path, progress=False, **kw)
    return compiled, res, summarize(res.records[0], options)


def test_stable_switched_linear_system_passes_with_the_exact_bound():
    opts = MLFOptions(modes=("q1", "q2"), samples=100, horizon=20)
    _, res, r = campaign(STABLE, opts)
    assert r.verdict == "pass" and r.violations == 0 and r.incomplete == 0
    assert r.samples == 100 and res.runs == 100
    assert r.violation_probability_upper == pytest.approx(1 - 0.05 ** (1 / 100))
    assert r.switch_ins > 100 * 5        # ~9 switches per run: the condition was used
    assert r.first_violation is None


def test_sign_switched_system_fails_and_the_seed_replays_the_failure(capsys):
    opts = MLFOptions(modes=("q1", "q2"), samples=20, horizon=20, seed=100)
    compiled, res, r = campaign(UNSTABLE, opts)
    assert r.verdict == "fail" and r.violations == 20
    fv = r.first_violation
    assert fv["seed"] == 100 and fv["kind"] == "switch_in" and fv["value"] > fv["limit"]
    assert r.violation_probability_upper == 1.0
    # Replay the run from its seed alone, as `verify simulate FILE --seed S` does.
    again = check_run(compiled, simulate_scenario(compiled, [fv["seed"]],
                                                  horizon=20).trace(0), opts)
    assert again.violation.t == fv["t"] and again.violation.value == fv["value"]
    # ... and through the command line: the same jumps.
    assert cli.main(["simulate", UNSTABLE, "--seed", str(fv["seed"]), "--horizon",
                     "20"]) == 0
    replay = json.loads(capsys.readouterr().out)
    t_switch = [j["t"] for j in replay["jumps"] if j["to"] == fv["mode"]]
    assert fv["t"] in t_switch
    assert replay["seed"] == fv["seed"]


def test_results_do_not_depend_on_chunks_or_workers():
    opts = MLFOptions(modes=("q1", "q2"), samples=24, horizon=20, seed=3)
    _, a, ra = campaign(UNSTABLE, opts)
    _, b, rb = campaign(UNSTABLE, opts, chunk=5, workers=2)
    assert a.records == b.records and b.workers == 2
    assert ra.to_dict() | {"seconds": 0} == rb.to_dict() | {"seconds": 0}


GROWING = """
name: growing
state: [x]
modes:
  up:
    flow: {x: 0.1*x}
    lyapunov: x**2
initial: {mode: up, state: {x: 1}}
simulation: {horizon: 1}
"""


def test_decrease_violation_reports_time_and_values():
    c = compile_automaton(loads(GROWING))
    trace = simulate(c).trace(0)
    # On V alone: the first rise above the running minimum beyond the tolerance.
    run = check_run(c, trace, MLFOptions(modes=("up",), horizon=1, vdot=False))
    v = run.violation
    assert v.kind == "decrease" and v.reference == pytest.approx(1.0) and v.rate is None
    assert 0 < v.t < 0.1 and v.value > v.limit
    # With V-dot: V' = 2x * 0.1x = 0.2 at the start already, certified.
    run = check_run(c, trace, MLFOptions(modes=("up",), horizon=1))
    v = run.violation
    assert v.kind == "decrease" and v.t == 0.0 and v.value == 1.0
    assert v.rate == pytest.approx(0.2, rel=1e-12) and "interval" in v.certified_by
    assert run.vdot_points == run.points > 0
    assert v.to_dict()["vdot"] == v.rate and v.to_dict()["test"] == "vdot"


def test_small_rises_within_tolerance_are_violations_only_on_vdot():
    # V = x^2 under x' = 1e-9 x: V rises by 2e-9 over 1 s, within the tolerance of the
    # test on V; V-dot = 2e-9 x^2 > 0 beyond rounding: V is not non-increasing.
    c = compile_automaton(loads(GROWING.replace("0.1*x", "1e-9*x")))
    trace = simulate(c).trace(0)
    run = check_run(c, trace, MLFOptions(modes=("up",), horizon=1, vdot=False))
    assert run.violation is None
    run = check_run(c, trace, MLFOptions(modes=("up",), horizon=1))
    assert run.violation.rate == pytest.approx(2e-9, rel=1e-9)


# V-dot is 0 exactly (sin^2 + cos^2 = 1 is not simplified away): its float values are
# rounding noise of both signs, which must never count.
NOISE = """
name: noise
state: [x, y]
modes:
  q:
    flow: {x: y*(sin(x)**2 + cos(x)**2), y: -x*(sin(y)**2 + cos(y)**2)}
    lyapunov: x**2 + y**2
initial: {mode: q, state: {x: 1, y: 0.3}}
scenario:
  state:
    x: uniform(-2, 2)
    y: uniform(-2, 2)
simulation: {horizon: 5}
"""


def test_vdot_rounding_noise_is_not_a_violation():
    from verify.mlf import check_batch, rate_functions
    c = compile_automaton(loads(NOISE))
    result = simulate_scenario(c, range(20), horizon=5)
    batch = check_batch(c, result, MLFOptions(modes=("q",), samples=20, horizon=5,
                                              atol=1e-6))
    assert all(r.violation is None for r in batch)
    assert all(r.vdot_points == r.points for r in batch)
    # ... although the float V-dot is > 0 at many of the points.
    tb = result.tables()
    t, X, seg = tb.sample(4)
    rf = rate_functions(c, "q")
    vd = rf.numeric(t, X.T, tb.segment_registers[seg].T, tb.parameters[seg * 0].T)
    assert (vd > 0).sum() > 10 and np.abs(vd).max() < 1e-12


M1 = os.path.join(DATA, "redteam", "m1.yaml")


def test_m1_v_rising_between_samples_is_found_on_vdot():
    """m1: V = x^2 (1 + 0.0005 sin(20000 x)) under x' = -x.  V oscillates with a period
    of about 2e-4 s in t, far below the sample spacing: on V alone every run passes
    (aliasing); V-dot = -2x^2 (1 + ...) - 10 x^3 cos(20000 x) > 0 at most samples."""
    opts = MLFOptions(modes=("q",), samples=200, horizon=3)
    blind = campaign(M1, replace(opts, vdot=False))[2]
    assert blind.verdict == "pass" and blind.violations == 0
    assert blind.violation_probability_upper == pytest.approx(1 - 0.05 ** (1 / 200))
    _, _, r = campaign(M1, opts)
    assert r.verdict == "fail" and r.violations == 200 and r.samples == 200
    assert r.violation_probability_upper == 1.0
    fv = r.first_violation
    assert fv["seed"] == 0 and fv["kind"] == "decrease" and fv["vdot"] > 0
    # The values reported are V and V-dot at the point, recomputed independently.
    c = compiled_of(M1)
    seg = simulate_scenario(c, [0], horizon=3).trace(0).segments[0]
    i = int(np.flatnonzero(seg.sample(4)[0] == fv["t"])[0])
    x = float(seg.sample(4)[1][i, 0])
    assert fv["value"] == pytest.approx(x**2 * (1 + 0.0005 * math.sin(20000 * x)),
                                        rel=1e-12)
    vdot = -x * (2 * x * (1 + 0.0005 * math.sin(20000 * x))
                 + 10 * x**2 * math.cos(20000 * x))
    assert vdot > 0 and fv["vdot"] == pytest.approx(vdot, rel=1e-9)
    assert r.tolerances["vdot"] is True and r.tolerances["vdot_points"] == \
        r.tolerances["points"] > 200
    assert "V-dot" in r.explanation


def test_relaxation_decides_the_paper_robot_switch_ins():
    """The robot's GG -> TT gate opens at V_TT <= max(V_TT(t_k-1), delta): with relax 0
    a run whose V_TT started below delta violates Branicky's condition; with relax =
    delta (the file's) it does not."""
    strict = MLFOptions(modes=("TT",), samples=10, horizon=40, seed=0, relax=0.0)
    _, _, r0 = campaign(THREE_MODE, strict)
    assert r0.verdict == "fail" and r0.first_violation["seed"] == 5
    assert r0.first_violation["value"] == pytest.approx(0.01, rel=1e-6)
    relaxed = MLFOptions(modes=("TT",), samples=10, horizon=40, seed=0, relax=0.01)
    _, _, r1 = campaign(THREE_MODE, relaxed)
    assert r1.verdict == "pass"


@pytest.mark.slow
def test_robot_three_mode_passes_and_hard_switching_fails():
    _, _, ok = campaign(THREE_MODE, MLFOptions(modes=("TT",), samples=100, horizon=40,
                                               relax=0.01))
    assert ok.verdict == "pass" and ok.violations == 0
    _, _, bad = campaign(HARD, MLFOptions(modes=("TT",), samples=20, horizon=40,
                                          relax=0.01))
    assert bad.verdict == "fail" and bad.violations == 20
    assert bad.first_violation["kind"] == "switch_in"


def test_sequential_test_stops_early_and_reproducibly():
    sprt = SPRT(target=0.05)
    opts = MLFOptions(modes=("q1", "q2"), samples=500, horizon=20, sprt=sprt)
    low, _ = sprt.bounds
    predicted = math.ceil(low / math.log((1 - sprt.p1) / (1 - sprt.p0)))
    _, res, r = campaign(STABLE, opts, chunk=20)
    assert r.verdict == "pass" and r.samples == predicted < 500
    assert r.sprt["decision"] == "below_target" and r.sprt["runs"] == predicted
    assert res.runs < 500                  # the campaign itself stopped
    _, res2, r2 = campaign(STABLE, opts, chunk=25, workers=2)
    assert r2.samples == predicted and res2.records == res.records


def _run(seed, violation=False, status="horizon"):
    v = Violation(seed, seed, "q", "switch_in", 1.0, 2.0, 0.0, 1.0, 1.0) if violation \
        else None
    return MLFRun(seed, seed, status, "", 1.0, v, 2, 10)


def test_incomplete_runs_leave_the_verdict_unknown():
    opts = MLFOptions(modes=("q",), samples=10)
    runs = [_run(s) for s in range(8)] + [_run(8, status="zeno_instant"),
                                          _run(9, status="non_finite")]
    r = summarize(runs, opts)
    assert r.verdict == "unknown" and r.violations == 0 and r.incomplete == 2
    assert r.incomplete_statuses == {"zeno_instant": 1, "non_finite": 1}
    assert r.first_incomplete["seed"] == 8
    assert r.violation_probability_upper == pytest.approx(clopper_pearson_upper(0, 10))
    assert r.incomplete_or_violation_upper == pytest.approx(clopper_pearson_upper(2, 10))
    runs[3] = _run(3, violation=True)
    r = summarize(runs, opts, replay=lambda s: {"simulate": f"sim {s}", "plot": f"p {s}"})
    assert r.verdict == "fail" and r.first_violation["seed"] == 3
    assert r.first_violation["replay"]["simulate"] == "sim 3"


@pytest.mark.parametrize("path, modes", [
    (os.path.join(ROOT, "sims", "robot", "hard_switching.yaml"), ("TT", "OA")),
    (os.path.join(ROOT, "sims", "robot", "three_mode.yaml"), ("TT", "GG")),
])
def test_batch_check_gives_the_records_of_the_per_trace_check(path, modes):
    from verify.mlf import MLFOptions, check_batch, check_run
    c = compile_automaton(load(path))
    opts = MLFOptions(modes=modes, samples=12, horizon=30, relax=0.01)
    result = simulate_scenario(c, range(12), horizon=30)
    batch = check_batch(c, result, opts)
    singles = [check_run(c, result.trace(i), opts) for i in range(12)]
    assert batch == singles
    if "hard" in path:
        assert all(r.violation is not None for r in batch)


@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_the_screen_never_clears_a_run_the_exact_test_fails(data):
    # Runs the screen (verify.mlf._suspects) clears skip the exact per-run test, so a
    # cleared run must have no violation: random values near the tolerances, and
    # V-dot values around 0 with any answer of the certification (the exact test
    # asks it only about points whose float V-dot is > 0).
    from verify.mlf import MLFOptions, _first_violation, _suspects
    opts = MLFOptions(modes=("q",), relax=data.draw(st.sampled_from([0.0, 0.01])))
    with_vdot = data.draw(st.booleans())
    n = data.draw(st.integers(1, 4))
    t, V, vd, seg, run = [], [], [], [], []
    g = 0
    for i in range(n):
        for _ in range(data.draw(st.integers(1, 3))):
            k = data.draw(st.integers(1, 6))
            base = data.draw(st.sampled_from([0.0, 1e-9, 0.5, 3.0]))
            steps = data.draw(st.lists(st.sampled_from(
                [-1e-3, -1e-9, 0.0, 4e-10, 6e-10, 1e-9, 2e-6, np.nan]), min_size=k,
                max_size=k))
            vals = base + np.cumsum(steps)
            t += list(np.arange(k) + 10.0 * g)
            V += list(vals)
            vd += data.draw(st.lists(st.sampled_from(
                [-1.0, -5e-324, 0.0, -0.0, 5e-324, 1e-300, 1.0, np.inf, -np.inf, np.nan]),
                min_size=k, max_size=k))
            seg += [g] * k
            run += [i] * k
            g += 1
    t, V, vd, seg, run = map(np.asarray, (t, V, vd, seg, run))
    certified = data.draw(st.lists(st.booleans(), min_size=len(t), max_size=len(t)))
    certified = np.asarray(certified, bool)
    starts = np.flatnonzero(np.r_[True, seg[1:] != seg[:-1]])
    flag = _suspects(V, seg, run, starts, n, opts, vd if with_vdot else None)
    for i in range(n):
        sel = np.flatnonzero(run == i)

        def certify(idx, sel=sel):
            assert np.all(vd[sel][idx] > 0)   # asked only about float V-dot > 0
            return certified[sel][idx], ["test"] * len(idx)
        found, _, _ = _first_violation(t[sel], V[sel], seg[sel], "q", None, i, opts,
                                       vd[sel] if with_vdot else None, certify)
        if found is not None:
            assert flag[i], (found, V[sel], vd[sel])
        if with_vdot and found is not None and found.rate is not None:
            assert found.rate > 0 and np.isfinite(found.rate)
