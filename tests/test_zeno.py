"""verify.zeno: accumulation of jump times, chatter, instant loops, structure."""
import math
import os
import time

import numpy as np
import pytest

from hybrid import compile_automaton, load, simulate
from verify.zeno import (ZenoOptions, analyze_run, fit_accumulation,
                         structural_check, summarize)

DATA = os.path.join(os.path.dirname(__file__), "data")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def nominal(name, **overrides):
    path = name if os.path.isabs(name) else os.path.join(DATA, name)
    c = compile_automaton(load(path, overrides=overrides or None))
    return c, simulate(c).trace(0)


def zeno_of(name, **overrides):
    c, tr = nominal(name, **overrides)
    opts = ZenoOptions(horizon=c.automaton.simulation.horizon)
    run = analyze_run(c, tr, opts)
    return c, tr, run, summarize([run], opts, structural=structural_check(c, [run]))


# --------------------------------------------------------------- closed forms
def ball_times(h0, g, e, n):
    """t_1 = sqrt(2 h0/g), t_{k+1} = t_k + 2 e^k v1/g, v1 = sqrt(2 g h0)."""
    v1 = math.sqrt(2 * g * h0)
    t = [math.sqrt(2 * h0 / g)]
    for k in range(1, n):
        t.append(t[-1] + 2 * e ** k * v1 / g)
    return np.array(t)


def ball_zeno_time(h0, g, e):
    v1 = math.sqrt(2 * g * h0)
    return math.sqrt(2 * h0 / g) + 2 * e * v1 / (g * (1 - e))


def tank_zeno_time(x10, x20, r1, r2, w, v1, v2):
    """Both modes drain the total x1 + x2 at v1 + v2 - w; the switches accumulate
    when x1 = r1 and x2 = r2 together, i.e. when the total reaches r1 + r2."""
    return (x10 + x20 - r1 - r2) / (v1 + v2 - w)


def tank_times(x10, x20, r1, r2, w, v1, v2, n):
    """Jump times of the two-tank automaton started in q1 (x2 drains first)."""
    t, x1, x2, mode, out = 0.0, x10, x20, 1, []
    for _ in range(n):
        if mode == 1:               # x2 falls at v2 to r2, x1 rises at w - v1
            dt = (x2 - r2) / v2
            x1, x2 = x1 + (w - v1) * dt, r2
        else:                       # x1 falls at v1 to r1, x2 rises at w - v2
            dt = (x1 - r1) / v1
            x1, x2 = r1, x2 + (w - v2) * dt
        t += dt
        out.append(t)
        mode = 3 - mode
    return np.array(out)


@pytest.mark.parametrize("e,h0", [(0.8, 10.0), (0.5, 2.0), (0.9, 5.0)])
def test_bouncing_ball_zeno_time_matches_the_closed_form(e, h0):
    c, tr, run, res = zeno_of("checks_bouncing_ball.yaml", e=e, h0=h0)
    tz = ball_zeno_time(h0, 9.81, e)
    assert res.verdict == "fail" and res.kind == "zeno"
    assert res.zeno_time == pytest.approx(tz, rel=1e-6)
    assert abs(res.zeno_time - tz) <= 3 * res.zeno_time_error + 1e-12
    assert run.accumulation.ratio == pytest.approx(e, rel=1e-5)
    # The simulator's jumps before t_Z follow the closed form too.
    n = min(10, tr.n_jumps)
    assert np.allclose(tr.jump_times[:n], ball_times(h0, 9.81, e, n), rtol=1e-7)
    # The ball leaks through the floor after t_Z: no jump after it.
    assert tr.jump_times[-1] <= tz + 1e-6
    # Advice for a bouncing ball names its bounce, and nothing of switching modes.
    transition = tr.jumps[0].transition
    assert run.burst_transitions == (transition,)
    assert res.regularisations[0].startswith(f"a rest mode: fire {transition} ")
    assert not any("hysteresis" in r or "obstacle" in r for r in res.regularisations)


def test_ball_with_an_invariant_stops_and_is_still_zeno():
    c = compile_automaton(load(os.path.join(DATA, "bouncing_ball.yaml")))
    tr = simulate(c, horizon=20).trace(0)                  # invariant h >= -1e-9
    opts = ZenoOptions(horizon=20)
    res = summarize([analyze_run(c, tr, opts)], opts)
    assert res.kind == "zeno" and tr.status.value != "horizon"
    assert res.zeno_time == pytest.approx(ball_zeno_time(10.0, 9.81, 0.8), rel=1e-6)


@pytest.mark.parametrize("w,v1,v2", [(0.75, 0.5, 0.6), (0.75, 0.5, 0.5),
                                     (1.0, 0.6, 0.7)])
def test_two_tank_zeno_time_matches_the_closed_form(w, v1, v2):
    c, tr, run, res = zeno_of("checks_two_tank.yaml", w=w, v1=v1, v2=v2)
    tz = tank_zeno_time(1.0, 1.0, 0.0, 0.0, w, v1, v2)
    assert res.kind == "zeno" and res.verdict == "fail"
    assert res.zeno_time == pytest.approx(tz, rel=1e-6)
    n = 8
    assert np.allclose(tr.jump_times[:n], tank_times(1, 1, 0, 0, w, v1, v2, n),
                       rtol=1e-8)
    # Two ratios alternate unless v1 = v2: the pattern has period 2.
    assert run.accumulation.period == (1 if v1 == v2 else 2)
    assert run.accumulation.period_ratio == pytest.approx(
        ((w - v1) / v1 * (w - v2) / v2) ** (run.accumulation.period / 2), rel=1e-5)


def test_relay_is_flagged_in_bounded_time():
    t0 = time.perf_counter()
    c, tr, run, res = zeno_of("checks_relay.yaml")
    assert time.perf_counter() - t0 < 5
    # Each jump state lies just past x = 0, so the relay switches every ~1e-10 s.
    assert res.verdict == "fail" and res.kind == "chatter"
    assert run.chatter.t_start == pytest.approx(1.0, abs=1e-6)   # 0 reached at |x0|
    # advice that names the relay's own modes, none about other models
    a, b = run.chatter.modes
    assert res.regularisations[0].startswith(f"hysteresis: switch {a}->{b} at g <= 0")
    assert not any("obstacle" in r or "paper" in r for r in res.regularisations)


def test_instant_loop_is_flagged_with_its_cycle_named():
    c, tr, run, res = zeno_of("checks_instant_loop.yaml")
    assert res.verdict == "fail" and res.kind == "zeno_instant"
    assert tr.t_final == 0.0
    assert set(run.instant.cycle) == {"a->b", "b->a"}
    assert "a->b" in tr.message and "cycle" in tr.message
    assert ("a->b", "b->a", "a->b") in res.cycles or ("b->a", "a->b", "b->a") in res.cycles


def test_strict_relay_chatters_and_slides():
    c, tr, run, res = zeno_of("checks_relay_strict.yaml")
    assert res.kind == "chatter" and res.verdict == "fail"
    ch = run.chatter
    assert ch.common_surface and ch.sliding and ch.jumps >= 100
    assert ch.t_start == pytest.approx(1.0, abs=1e-6)


def test_thermostat_with_hysteresis_passes():
    c = compile_automaton(load(os.path.join(DATA, "checks_thermostat.yaml")))
    from hybrid import simulate_scenario
    opts = ZenoOptions(samples=4, horizon=100)
    runs = [analyze_run(c, t, opts) for t in simulate_scenario(c, range(4),
                                                               horizon=100).traces()]
    res = summarize(runs, opts, structural=structural_check(c, runs))
    assert res.verdict == "pass" and res.kind == "none"
    assert all(r.jumps > 20 for r in runs)          # it switches, but with hysteresis
    assert res.cycles == () and res.regularisations == ()


def test_hard_switching_robot_chatters_and_the_regularised_one_does_not():
    c, tr, run, res = zeno_of(os.path.join(ROOT, "sims/robot/hard_switching.yaml"))
    assert res.kind == "chatter" and res.verdict == "fail"
    assert set(run.chatter.modes) == {"TT", "OA"} and run.chatter.common_surface
    assert "third mode" in res.explanation
    c, tr, run, res = zeno_of(os.path.join(ROOT, "sims/robot/three_mode.yaml"))
    assert res.kind == "none" and res.verdict == "pass"


def test_fit_accumulation_on_synthetic_sequences():
    t = np.cumsum(0.7 ** np.arange(60))
    fit = fit_accumulation(t)
    assert fit.ratio == pytest.approx(0.7) and fit.period == 1
    assert fit.zeno_time == pytest.approx(1 / 0.3, rel=1e-9)
    # Harmonic intervals (the sum diverges), constant intervals: not Zeno.
    assert fit_accumulation(np.cumsum(1.0 / np.arange(1, 400))) is None
    assert fit_accumulation(np.arange(100.0)) is None
    # A contraction that stops well before its limit (7.5e-5 s left: resolvable) with
    # jumps going on long after: not Zeno (the burst "stopped").
    stop = np.concatenate([t[:30], t[29] + 1 + np.arange(20.0)])
    assert fit_accumulation(stop) is None
    # (Changed: this sequence was asserted "not Zeno".)  Jumps that go on to within the
    # time resolution of their limit are Zeno whatever comes after (a simulator leaking
    # past t_Z and starting again): every accumulation of a run counts.
    leak = np.concatenate([t, t[-1] + 1 + np.arange(20.0)])
    assert fit_accumulation(leak).zeno_time == pytest.approx(1 / 0.3, rel=1e-9)
    assert fit_accumulation(t[:5]) is None


def test_structural_check_of_the_ball_respects_provided():
    c, tr, run, res = zeno_of("checks_bouncing_ball.yaml")
    assert res.edges == ()                          # after a bounce v > 0: v < 0 fails
