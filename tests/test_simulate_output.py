"""``verify simulate`` output: uniform samples on the dense output (--dt), the jumps
before and after, the CSV header and the JSON's initial state and trajectory."""
from __future__ import annotations

import csv
import io
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hybrid import load, simulate
from hybrid.samples import sample_trace
from verify.cli import main

BALL = "sims/gallery/bouncing_ball.yaml"


def ball_trace(horizon: float = 2.0):
    return simulate(load(BALL), horizon=horizon).trace(0)


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_csv_samples_match_the_parabola_and_the_jumps_come_in_pairs(capsys):
    code, out, _ = run_cli(capsys, "simulate", BALL, "--format", "csv", "--dt", "0.1",
                           "--horizon", "2")
    assert code == 0
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[0] == ["t", "j", "mode", "point", "x1", "x2"]
    body = rows[1:]
    a = load(BALL)
    g = dict(zip(a.parameter_names, a.parameter_values))["gamma"]
    trace = ball_trace()
    t_bounce = trace.jumps[0].t
    assert t_bounce == pytest.approx(math.sqrt(2 / g), abs=1e-9)
    samples = [r for r in body if r[3] == "sample" and float(r[0]) < t_bounce]
    # 0.1, ..., 0.4 before the first bounce at 0.4515 s, at the decimal grid times
    assert [r[0] for r in samples] == ["0.1", "0.2", "0.3", "0.4"]
    for r in samples:
        t = float(r[0])
        assert float(r[4]) == pytest.approx(1 - g * t * t / 2, abs=1e-12)
        assert float(r[5]) == pytest.approx(-g * t, abs=1e-12)
    # every jump: a before_jump row then an after_jump row at the jump's exact time
    pairs = [(body[k], body[k + 1]) for k in range(len(body) - 1)
             if body[k][3] == "before_jump"]
    assert len(pairs) == trace.n_jumps
    for (before, after), jump in zip(pairs, trace.jumps):
        assert after[3] == "after_jump"
        assert float(before[0]) == float(after[0]) == jump.t
        assert int(after[1]) == int(before[1]) + 1 == jump.j
        assert [float(v) for v in before[4:]] == list(jump.before)
        assert [float(v) for v in after[4:]] == list(jump.after)
    assert body[0][3] == "initial" and body[-1][3] == "final"
    assert float(body[-1][0]) == 2.0


def test_json_has_the_initial_state_and_the_trajectory(capsys):
    code, out, _ = run_cli(capsys, "simulate", BALL, "--dt", "0.25", "--horizon", "1")
    assert code == 0
    data = json.loads(out)
    assert data["initial"] == {"t": 0.0, "mode": "fly", "state": {"x1": 1.0, "x2": 0.0},
                               "registers": {}}
    traj = data["trajectory"]
    assert traj["columns"] == ["t", "j", "mode", "point", "x1", "x2"]
    assert traj["point"][0] == "initial" and traj["point"][-1] == "final"
    inner = [t for t, p in zip(traj["t"], traj["point"]) if p == "sample"]
    assert inner == [0.25, 0.5, 0.75]
    assert len(traj["x1"]) == len(traj["t"]) == len(traj["mode"])


def test_without_dt_the_points_are_the_step_ends(capsys):
    trace = ball_trace(1.0)
    code, out, _ = run_cli(capsys, "simulate", BALL, "--format", "csv", "--horizon", "1")
    assert code == 0
    rows = list(csv.reader(io.StringIO(out)))[1:]
    steps = sum(len(seg.t) for seg in trace.segments)
    assert len(rows) == steps
    assert {r[3] for r in rows} <= {"initial", "step", "before_jump", "after_jump",
                                    "final"}


@pytest.mark.parametrize("argv, message", [
    (["--dt", "0"], "--dt"),
    (["--dt", "-1"], "--dt"),
    (["--dt", "nan"], "--dt"),
    (["--dt", "1e-12"], "more than the 10,000,000"),
    (["--dt", "1e-310"], "more than the 10,000,000"),    # t / dt overflows
    (["--dt", "5e-324"], "more than the 10,000,000"),
])
def test_bad_steps_are_refused_with_exit_2_and_nothing_written(capsys, tmp_path, argv,
                                                                message):
    out = tmp_path / "run.csv"
    code, _, err = run_cli(capsys, "simulate", BALL, "--format", "csv",
                           "--out", str(out), *argv)
    assert code == 2
    assert message in err
    assert not out.exists()


@settings(max_examples=15, deadline=None, derandomize=True)
@given(dt=st.floats(0.003, 0.7), horizon=st.floats(0.2, 3.0))
def test_samples_lie_on_the_grid_inside_their_segments(dt, horizon):
    trace = ball_trace(horizon)
    pts = sample_trace(trace, dt)
    inner = np.array([p == "sample" for p in pts.point])
    k = pts.t[inner] / dt
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # inside (strictly) the segment of their jump count, and in time order
    for seg in trace.segments:
        mine = inner & (pts.j == seg.j)
        assert np.all((pts.t[mine] > seg.t[0]) & (pts.t[mine] < seg.t[-1]))
        expected = sum(1 for m in range(int(seg.t[0] / dt) - 1, int(seg.t[-1] / dt) + 2)
                       if seg.t[0] < round(m * dt, 12) < seg.t[-1])
        assert mine.sum() == pytest.approx(expected, abs=1)
    assert np.all(np.diff(pts.t) >= 0)
    # the parabola between bounces: x1 = x1(t_k) + v(t_k)(t - t_k) - g (t - t_k)^2 / 2
    g = 9.81 if "gamma" not in trace.parameter_names else \
        float(trace.parameters[list(trace.parameter_names).index("gamma")])
    for seg in trace.segments:
        mine = inner & (pts.j == seg.j)
        s = pts.t[mine] - seg.t[0]
        x0, v0 = seg.x[0]
        np.testing.assert_allclose(pts.x[mine, 0], x0 + v0 * s - g * s * s / 2,
                                   atol=1e-9)


@pytest.mark.parametrize("dt", ["0.00001", "2.5e-05", "0.00003", "0.1", "0.007"])
def test_grid_times_are_the_decimals_as_written(dt):
    from decimal import Decimal
    pts = sample_trace(ball_trace(0.05 if float(dt) < 1e-3 else 2.0), float(dt))
    times = [t for t, p in zip(pts.t, pts.point) if p == "sample"]
    assert times
    for t in times:
        k = round(t / float(dt))
        assert t == float(Decimal(k) * Decimal(dt))


def test_non_finite_values_are_null_in_the_json(capsys, tmp_path):
    path = tmp_path / "nan_reset.yaml"
    path.write_text("""
name: nan-reset
state: [x]
modes:
  a: {flow: {x: -1}}
transitions:
  - {from: a, to: a, when: x <= 0.5, reset: {x: log(x - 1)}}
initial: {mode: a, state: {x: 1}}
simulation: {horizon: 2}
""")
    code, out, _ = run_cli(capsys, "simulate", str(path), "--dt", "0.25")
    assert code == 0
    data = json.loads(out)          # valid JSON: no bare NaN or Infinity
    assert data["status"] == "non_finite"
    assert data["jumps"][0]["t"] == pytest.approx(0.5, abs=1e-9)
    assert data["jumps"][0]["after"]["x"] is None       # log(-0.5)
    assert data["trajectory"]["x"][-1] is None
