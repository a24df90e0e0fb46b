"""The paper's simulated runs (Section IV) and the checks made on them.

Runs come from the project's batch simulator (:func:`hybrid.simulate`) on the robot
automata of ``sims/robot``; the analyses use the toolkit's public analyzers
(:mod:`verify.zeno` for chatter, :mod:`verify.mlf` for Branicky's condition,
:mod:`verify.convergence` for the go-to-goal time bounds) and
:mod:`sims.robot.geometry` for the Frenet errors.

The paper's switching indicator (Figs. 7, 9(c)): 1 trajectory tracking (TT),
2 obstacle avoidance (OA), 0 go-to-goal (GG; the orientation correction GO of eq. (4)
is part of the go-to-goal step and is also 0).
"""
from __future__ import annotations

__all__ = [
    "INDICATOR", "THETA_DELTA", "PER_STEP", "MUCH_SMALLER", "CERT_RTOL", "Run", "GGEntry",
    "Convergence", "simulate_nominal", "path", "lyapunov_segments", "switch_ins",
    "obstacle_passages", "tt_oa_switches", "oa_rotations", "frenet_residual_circle",
    "gg_entries", "gg_entries_of", "converge_entries", "paper_total",
    "certified_total", "Context",
    "check_fig6_chatter", "check_fig7_decrease", "check_fig7_mlf", "check_fig8_no_chatter",
    "check_fig8_directions", "check_fig9a_decrease", "check_fig9b_switch_values",
    "check_fig9c_indicator", "check_fig9de_errors", "check_tt_only", "check_tf_bound",
    "check_tf_paper_estimate", "check_tf_much_smaller", "check_circular",
]

import functools
import math
import re
from dataclasses import dataclass

import numpy as np

import hybrid
from hybrid import CompiledAutomaton, Trace
from sims.robot import geometry
from verify import mlf, zeno
from verify.convergence import go_to_goal_bound, paper_bound

from .models import compile_robot
from .outcome import DOES_NOT_HOLD, FAIL, PASS, statement, verdict

#: The paper's switching indicator per mode.
INDICATOR = {"TT": 1, "OA": 2, "GG": 0, "GO": 0}
#: "theta~ ~ 0" at the end of the go-to-goal step (the paper's theta~_delta): 1 degree.
THETA_DELTA = math.radians(1.0)
#: Dense-output points per integrator step for analyses and plots.
PER_STEP = 8
#: "Much smaller" (T_f << Delta t1 + Delta t2) read as: at most half.
MUCH_SMALLER = 0.5


# ------------------------------------------------------------------ runs
@dataclass(frozen=True)
class Run:
    """One simulated run: the automaton's short name, compiled model and trace."""

    name: str
    compiled: CompiledAutomaton
    trace: Trace

    @property
    def automaton(self) -> hybrid.HybridAutomaton:
        return self.compiled.automaton

    def param(self, key: str) -> float:
        """The run's value of parameter ``key``."""
        return float(self.trace.parameters[self.automaton.parameter_names.index(key)])

    def register(self, registers: np.ndarray, key: str) -> float:
        """Register ``key`` from a register vector of this automaton."""
        return float(registers[self.automaton.registers.index(key)])


def simulate_nominal(name: str, horizon: float | None = None) -> Run:
    """The file's nominal run (its ``initial`` state), recorded with dense output."""
    c = compile_robot(name)
    return Run(name, c, hybrid.simulate(c, horizon=horizon, record="dense").trace(0))


def path(run: Run, per_step: int = PER_STEP) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Times (k,), states (k, d) and the mode of each point, all segments joined."""
    ts, xs, modes = [], [], []
    for seg in run.trace.segments:
        t, x = seg.sample(per_step)
        ts.append(t)
        xs.append(x)
        modes += [seg.mode] * len(t)
    return np.concatenate(ts), np.concatenate(xs), modes


def lyapunov_segments(run: Run, mode: str, per_step: int = PER_STEP
                      ) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """V_mode along every segment: (t, V, active) per segment (active: the segment is
    in ``mode``).  V of an inactive mode uses the segment's registers."""
    fn = run.compiled.lyapunov[run.automaton.mode_index(mode)]
    out = []
    for seg in run.trace.segments:
        t, v = seg.evaluate(fn, run.trace.parameters, per_step)
        out.append((t, v, seg.mode == mode))
    return out


def _value(run: Run, mode: str, t: float, x: np.ndarray, r: np.ndarray) -> float:
    fn = run.compiled.lyapunov[run.automaton.mode_index(mode)]
    return float(fn(np.array([t]), x.reshape(-1, 1), r.reshape(-1, 1),
                    run.trace.parameters.reshape(-1, 1))[0])


def switch_ins(run: Run, mode: str) -> list[tuple[float, np.ndarray, np.ndarray, float]]:
    """(t, state, registers, V_mode) at the start (if the run starts in ``mode``) and
    just after every jump into ``mode``."""
    tr = run.trace
    out = []
    first = tr.segments[0]
    if first.mode == mode:
        out.append((float(first.t[0]), first.x[0], first.registers,
                    _value(run, mode, first.t[0], first.x[0], first.registers)))
    for jp in tr.jumps:
        if jp.target == mode:
            out.append((jp.t, jp.after, jp.registers_after,
                        _value(run, mode, jp.t, jp.after, jp.registers_after)))
    return out


_OBSTACLE = re.compile(r"TT->OA#(\d+)")


def obstacle_passages(trace: Trace) -> dict[int, list]:
    """Jumps grouped by obstacle: each jump belongs to the obstacle of the latest
    ``TT->OA#i`` (jumps before the first one are dropped)."""
    out: dict[int, list] = {}
    current = None
    for jp in trace.jumps:
        m = _OBSTACLE.fullmatch(jp.transition)
        if m:
            current = int(m.group(1))
        if current is not None:
            out.setdefault(current, []).append(jp)
    return out


def tt_oa_switches(trace: Trace) -> dict[int, int]:
    """Per obstacle, the number of switches into or out of OA (TT -> OA, OA -> TT,
    OA -> GG).  One passage of the three-mode automaton gives 2; chatter gives more."""
    return {i: sum(1 for jp in jumps if "OA" in (jp.source, jp.target))
            for i, jumps in obstacle_passages(trace).items()}


def oa_rotations(run: Run) -> list[tuple[int, float, float]]:
    """Per OA segment: (obstacle index, register ``dir``, swept angle about the
    obstacle centre [rad], > 0 counter-clockwise)."""
    a = run.automaton
    out = []
    obstacle = None
    jumps = {jp.j: jp for jp in run.trace.jumps}
    for seg in run.trace.segments:
        jp = jumps.get(seg.j)
        if jp is not None:
            m = _OBSTACLE.fullmatch(jp.transition)
            if m:
                obstacle = int(m.group(1))
        if seg.mode != "OA" or len(seg.t) < 2:
            continue
        _, x = seg.sample(PER_STEP)
        ox, oy = run.register(seg.registers, "ox"), run.register(seg.registers, "oy")
        ang = np.unwrap(np.arctan2(x[:, a.state.index("y")] - oy, x[:, a.state.index("x")] - ox))
        out.append((obstacle, run.register(seg.registers, "dir"), float(ang[-1] - ang[0])))
    return out


def frenet_residual_circle(run: Run) -> dict[str, float]:
    """Eq. (1) along the TT segments of the circular run: max |lhs - rhs| of the three
    rates, the left sides by central differences of the Frenet errors on the dense
    output, the right sides from the TT law (v = K, omega from the flow)."""
    a, c = run.automaton, run.compiled
    rc, k = run.param("Rc"), run.param("K")
    curv = 1.0 / rc
    q = a.mode_index("TT")
    res = {"e": 0.0, "s": 0.0, "th": 0.0, "points": 0}
    for seg in run.trace.segments:
        if seg.mode != "TT" or len(seg.t) < 4:
            continue
        t, x = seg.sample(32)
        s, e, th = geometry.frenet_circle(x[:, 0], x[:, 1], x[:, 2], rc)
        s = np.unwrap(s / rc) * rc
        n = len(t)
        R = np.repeat(seg.registers.reshape(-1, 1), n, axis=1)
        P = np.repeat(run.trace.parameters.reshape(-1, 1), n, axis=1)
        omega = c.flows[q](t, x.T, R, P)[2]
        sdot = k * np.cos(th) / (1 - e * curv)
        h = np.diff(t)
        # interior points with both neighbours distinct in time (second-order
        # three-point derivative on the non-uniform dense-output grid)
        idx = np.flatnonzero((h[:-1] > 1e-9) & (h[1:] > 1e-9)) + 1
        if not len(idx):
            continue
        h1, h2 = h[idx - 1], h[idx]

        def cd(y):
            return (-h2 / (h1 * (h1 + h2)) * y[idx - 1] + (h2 - h1) / (h1 * h2) * y[idx]
                    + h1 / (h2 * (h1 + h2)) * y[idx + 1])
        res["e"] = max(res["e"], float(np.max(np.abs(cd(e) - k * np.sin(th[idx])))))
        res["s"] = max(res["s"], float(np.max(np.abs(cd(s) - sdot[idx]))))
        res["th"] = max(res["th"], float(np.max(np.abs(cd(th) - (omega[idx] - curv * sdot[idx])))))
        res["points"] += len(idx)
    return res


# ------------------------------------------------------------------ go-to-goal times
@dataclass(frozen=True)
class GGEntry:
    """One entry into GG: where, and how long the go-to-goal step lasted in the run.

    t : entry time [s]; x, registers, parameters : there; d0, thr0 : distance to P_t
    and theta~_R at entry; t_f : the paper's T_f, time from the entry to the next switch
    into TT (GG, and GO if it occurred) [s], nan if the run ended first; seed, run.
    """

    t: float
    x: np.ndarray
    registers: np.ndarray
    parameters: np.ndarray
    d0: float
    thr0: float
    t_f: float
    seed: int | None
    run: int


def gg_entries(run: Run) -> list[GGEntry]:
    """Every jump into GG of ``run`` with its in-situ go-to-goal time T_f."""
    return gg_entries_of(run.compiled, run.trace)


def gg_entries_of(compiled: CompiledAutomaton, trace: Trace) -> list[GGEntry]:
    """:func:`gg_entries` for a compiled automaton and one trace."""
    a = compiled.automaton
    ix, iy, ith = (a.state.index(n) for n in ("x", "y", "theta"))
    ixt, iyt = a.registers.index("xt"), a.registers.index("yt")
    out = []
    jumps = trace.jumps
    for k, jp in enumerate(jumps):
        if jp.target != "GG":
            continue
        x, r = jp.after, jp.registers_after
        dx, dy = r[ixt] - x[ix], r[iyt] - x[iy]
        back = next((j.t for j in jumps[k + 1:] if j.target == "TT"), math.nan)
        out.append(GGEntry(jp.t, x, r, trace.parameters, float(math.hypot(dx, dy)),
                           float(geometry.wrap(math.atan2(dy, dx) - x[ith])),
                           back - jp.t, trace.seed, trace.index))
    return out


@dataclass(frozen=True)
class Convergence:
    """The full go-to-goal convergence from one entry, GG held until d <= dmin and then
    GO until |theta~| <= :data:`THETA_DELTA` (re-simulated, MLF gate closed).

    t_d : time to d <= dmin [s]; th_arrival : |theta~| on arrival at P_t [rad]; t_go :
    time of the orientation correction [s]; total : t_d + t_go.
    """

    t_d: float
    th_arrival: float
    t_go: float

    @property
    def total(self) -> float:
        return self.t_d + self.t_go


def converge_entries(compiled: CompiledAutomaton, entries: list[GGEntry],
                     horizon: float = 20.0) -> list[Convergence]:
    """Re-simulate every entry in one batch with the MLF gate closed (``clear`` huge).

    GG then runs until d <= dmin (GG -> GO, eq. (4)) and GO until the horizon; the
    orientation correction time is read on GO's dense output.
    """
    if not entries:
        return []
    a = compiled.automaton
    names = a.parameter_names
    P = np.array([e.parameters for e in entries], float)
    params = {n: P[:, i] for i, n in enumerate(names)}
    params["clear"] = np.full(len(entries), 1e6)
    res = hybrid.simulate(compiled, initial_state=np.array([e.x for e in entries]),
                          parameters=params,
                          initial_registers=np.array([e.registers for e in entries]),
                          initial_mode="GG", horizon=horizon, record="dense")
    go = compiled.lyapunov[a.mode_index("GO")]
    out = []
    for i in range(len(entries)):
        tr = res.trace(i)
        seg = next((s for s in tr.segments if s.mode == "GO"), None)
        if seg is None:
            out.append(Convergence(math.inf, math.nan, math.inf))
            continue
        t, v = seg.evaluate(go, tr.parameters, 16)
        th = np.sqrt(2 * np.maximum(v, 0.0))
        t_d = float(seg.t[0])
        below = np.flatnonzero(th <= THETA_DELTA)
        if not len(below):
            t_go = math.inf
        elif below[0] == 0:
            t_go = 0.0
        else:
            # theta~ decays exponentially near 1 deg: interpolate log(theta~) linearly
            j = below[0]
            la, lb, lt = np.log(th[j - 1]), np.log(max(th[j], 1e-300)), math.log(THETA_DELTA)
            f = (la - lt) / (la - lb)
            t_go = float(t[j - 1] + f * (t[j] - t[j - 1]) - t_d)
        out.append(Convergence(t_d, float(th[0]), t_go))
    return out


def _gains(compiled: CompiledAutomaton, entry: GGEntry) -> tuple[float, float, float, float]:
    names = compiled.automaton.parameter_names
    get = lambda k: float(entry.parameters[names.index(k)])  # noqa: E731
    return get("vmax"), get("k2"), get("k3"), get("dmin")


def paper_total(compiled: CompiledAutomaton, entry: GGEntry, conv: Convergence) -> float:
    """The paper's Delta t1 + Delta t2 for one entry: its estimate for thR (eps1 above
    10 deg, exponential phase to 1 deg) and eq. (8) from d0 to dmin (eps2 =
    1 - cos^2 1 deg) -- :func:`verify.convergence.paper_bound` -- plus delta, the
    orientation correction of eq. (4) "done in the same way" from theta~ on arrival."""
    vmax, k2, k3, dmin = _gains(compiled, entry)
    gg, _ = paper_bound(entry.d0, entry.thr0, dmin, vmax, k2, k3)
    go, _ = paper_bound(dmin, conv.th_arrival, dmin, vmax, k2, k3)
    return gg + go


def certified_total(compiled: CompiledAutomaton, entry: GGEntry, conv: Convergence) -> float:
    """The rigorous form: :func:`verify.convergence.go_to_goal_bound` (exact thR(t), then
    eq. (7) with cos^2 >= cos^2 th*) plus the exact time of GO's
    theta~' = -k2 tanh(k3 theta~) from theta~ on arrival down to 1 degree."""
    vmax, k2, k3, dmin = _gains(compiled, entry)
    gg, _ = go_to_goal_bound(entry.d0, entry.thr0, dmin, vmax, k2, k3)
    a = conv.th_arrival
    go = (math.log(math.sinh(k3 * a) / math.sinh(k3 * THETA_DELTA)) / (k2 * k3)
          if a > THETA_DELTA else 0.0)
    return gg + go


# ------------------------------------------------------------------ context
class Context:
    """Shared, lazily computed material of one ``python -m paper_checks`` run.

    Parameters
    ----------
    quick : bool
        Fewer Monte-Carlo runs.
    samples : int, optional
        Monte-Carlo runs per automaton (default 50 with ``quick``, else 200).
    seed : int
        First seed of the Monte-Carlo study.
    """

    def __init__(self, quick: bool = False, samples: int | None = None, seed: int = 0):
        self.quick = quick
        self.samples = samples if samples is not None else (50 if quick else 200)
        self.seed = seed

    @functools.cached_property
    def three_mode(self) -> Run:
        return simulate_nominal("three_mode")

    @functools.cached_property
    def hard(self) -> Run:
        return simulate_nominal("hard_switching")

    @functools.cached_property
    def circular(self) -> Run:
        return simulate_nominal("circular")

    def run(self, name: str) -> Run:
        return {"three_mode": self.three_mode, "hard_switching": self.hard,
                "circular": self.circular}[name]

    @functools.cached_property
    def frenet_residual(self) -> dict[str, float]:
        return frenet_residual_circle(self.circular)

    @functools.cached_property
    def tt_switch_ins(self) -> list[tuple[float, float, float, float]]:
        """(t, e, theta~, V_TT) at the switches into TT of the nominal three-mode run."""
        run = self.three_mode
        a = run.automaton
        out = []
        for t, x, _, v in switch_ins(run, "TT"):
            _, e, th = geometry.frenet_line(x[a.state.index("x")], x[a.state.index("y")],
                                            x[a.state.index("theta")])
            out.append((t, float(e), float(th), v))
        return out

    @functools.lru_cache(maxsize=None)
    def gg(self, name: str) -> tuple[list[GGEntry], list[Convergence]]:
        """GG entries of a nominal run and their re-simulated convergence."""
        run = self.run(name)
        entries = gg_entries(run)
        return entries, converge_entries(run.compiled, entries)

    @functools.cached_property
    def montecarlo(self):
        from .montecarlo import run_study
        return run_study(self.samples, self.seed)


# ================================================================== the checks
def _mlf(run: Run, modes: tuple[str, ...], relax: float) -> mlf.MLFRun:
    return mlf.check_run(run.compiled, run.trace,
                         mlf.MLFOptions(modes=modes, relax=relax,
                                        horizon=run.trace.t_final))


def _decrease_only(run: Run, mode: str) -> mlf.MLFRun:
    """The MLF check with the switch-in part disabled (relax = inf): decrease only."""
    return _mlf(run, (mode,), math.inf)


def _zeno(run: Run) -> zeno.ZenoRun:
    return zeno.analyze_run(run.compiled, run.trace,
                            zeno.ZenoOptions(horizon=run.trace.t_final, structural=False))


@statement("Fig. 6",
           "\"when the obstacle is passed, the robot switches in trajectory tracking "
           "controller and oscillations are observed. Indeed, the robot ... falls in the "
           "circle of influence again and tries to avoid it\" (hard switches, Fig. 3(a))")
def check_fig6_chatter(ctx):
    """Hard switching chatters: the zeno analyzer and the switch count per obstacle."""
    run = ctx.hard
    z = _zeno(run)
    counts = tt_oa_switches(run.trace)
    ch = z.chatter
    ok = z.kind == "chatter" and max(counts.values()) >= 4
    found = (f"hard_switching.yaml nominal run: {run.trace.n_jumps} jumps; TT/OA switches per "
             f"obstacle {counts}; verify.zeno: kind '{z.kind}'")
    if ch is not None:
        found += (f" ({ch.jumps} alternating jumps {'/'.join(ch.transitions)} in "
                  f"[{ch.t_start:.2f}, {ch.t_end:.2f}] s, mean dwell {ch.mean_dwell * 1e3:.0f} ms, "
                  f"min dwell {ch.min_dwell * 1e3:.1f} ms, one switching surface: "
                  f"{ch.common_surface})")
    return found, verdict(ok)


@statement("Fig. 7 (V_TT)",
           "\"the Lyapunov function V_TT is decreasing every time the controller is active\" "
           "(hard switches)")
def check_fig7_decrease(ctx):
    """V_TT does not rise inside TT segments of the hard-switching run."""
    run = ctx.hard
    r = _decrease_only(run, "TT")
    oa = _decrease_only(run, "OA")
    ok = r.violation is None
    found = (f"verify.mlf decrease test on {r.points} dense-output points of the TT segments: "
             f"{'no rise' if r.violation is None else r.violation}")
    if oa.violation is not None:
        v = oa.violation
        found += (f"; (V_OA does rise while OA is active: {v.reference:.2e} -> {v.value:.2e} at "
                  f"t = {v.t:.3f} s -- hard_switching.yaml uses Kim & Kim's plain heading law, "
                  "ff = 0, see sims/robot/README.md)")
    return found, verdict(ok)


@statement("Fig. 7 (MLF)",
           "\"We can notice that undesirable switches are occurring and MLF condition is not "
           "satisfied\"")
def check_fig7_mlf(ctx):
    """The switch-in values of V_TT rise: Branicky's condition (relaxed by delta) fails."""
    run = ctx.hard
    delta = run.param("delta")
    r = _mlf(run, ("TT",), delta)
    values = [v for _, _, _, v in switch_ins(run, "TT")]
    rises = sum(1 for a, b in zip(values, values[1:]) if b > max(a, delta) + 1e-9)
    ok = r.violation is not None and r.violation.kind == "switch_in"
    found = (f"{len(values)} switches into TT; V_TT there: {values[0]:.3f} (t = 0), then "
             f"{min(values[1:]):.3f} to {max(values[1:]):.3f}; {rises} rise above the previous "
             f"one (relaxed by delta = {delta:g}); verify.mlf: ")
    if r.violation is None:
        found += "no violation"
    else:
        v = r.violation
        found += (f"first violation {v.kind} at t = {v.t:.3f} s (V_TT {v.reference:.3f} at "
                  f"the previous switch-in -> {v.value:.3f})")
    return found, verdict(ok)


@statement("Fig. 8 (no oscillation)",
           "\"The real path followed by the robot is shown in (Fig. 8) where no oscillation "
           "is observed\" (three-mode architecture, Fig. 3(b))")
def check_fig8_no_chatter(ctx):
    """The three-mode run: one TT -> OA -> GG -> TT cycle per obstacle."""
    run = ctx.three_mode
    z = _zeno(run)
    counts = tt_oa_switches(run.trace)
    seq = " -> ".join([run.trace.segments[0].mode] + [jp.target for jp in run.trace.jumps])
    ok = z.kind == "none" and all(n <= 2 for n in counts.values()) and len(counts) == 2
    found = (f"three_mode.yaml nominal run: {run.trace.n_jumps} jumps, modes {seq}; switches "
             f"into/out of OA per obstacle {counts} (2 = one passage); verify.zeno: '{z.kind}'")
    return found, verdict(ok)


@statement("Fig. 8 (directions)",
           "\"It avoids the first counter clockwise while the second is avoided in a clockwise "
           "direction\"")
def check_fig8_directions(ctx):
    """Rotation sense about each obstacle: the register dir and the swept angle."""
    rows = oa_rotations(ctx.three_mode)
    text = [f"obstacle {i}: dir = {int(d):+d}, swept {math.degrees(s):+.0f} deg "
            f"({'ccw' if s > 0 else 'cw'})" for i, d, s in rows]
    ok = [(i, s > 0) for i, _, s in rows] == [(1, True), (2, False)] and \
        all(np.sign(d) == np.sign(s) for _, d, s in rows)
    return "; ".join(text) + " (angle of the robot about the obstacle centre, unwrapped " \
        "along the OA segment)", verdict(ok)


@statement("Fig. 9(a)",
           "\"It can be noticed that the Lyapunov function of each controller is decreasing "
           "when this one is active (first condition of MLF)\"")
def check_fig9a_decrease(ctx):
    """Decrease of every mode's V while the mode is active (three-mode and circle)."""
    parts, ok = [], True
    for run in (ctx.three_mode, ctx.circular):
        for mode in ("TT", "OA", "GG", "GO"):
            if not any(s.mode == mode for s in run.trace.segments):
                continue
            r = _decrease_only(run, mode)
            ok &= r.violation is None
            parts.append(f"{run.name} {mode}: "
                         f"{'decreasing' if r.violation is None else r.violation.kind} "
                         f"({r.points} points)")
    return ("verify.mlf decrease test (rise above the running minimum beyond 1e-6 (1 + |V|) "
            "+ 1e-9): " + "; ".join(parts)), verdict(ok)


@statement("Fig. 9(b)",
           "\"switch occurs at the moments t2 and t1 where V_TT(t2) < V_TT(t1) < V_TT(t0 = 0), "
           "which is due to the second condition of MLF\"")
def check_fig9b_switch_values(ctx):
    """The switch-in values of V_TT in the nominal run; strict versus non-strict."""
    rows = ctx.tt_switch_ins
    (t0, _, _, v0), (t1, _, _, v1), (t2, _, _, v2) = rows[:3]
    tol = 1e-6 * (1 + abs(v1))
    first = v1 < v0 - tol
    equal = abs(v2 - v1) <= tol
    mc = ctx.montecarlo
    strict = mc.strict_decrease_fraction
    parts = []
    run = ctx.three_mode
    for t, x, r, v in switch_ins(run, "TT")[1:3]:
        # the reset stores V_TT(t_k) in VTT_last: the reference is the value before it
        jp = next(j for j in run.trace.jumps if j.t == t and j.target == "TT")
        ref = max(run.register(jp.registers_before, "VTT_last"), run.param("delta"))
        ox, oy, ri = (run.register(r, k) for k in ("ox", "oy", "Ri"))
        dist = math.hypot(x[0] - ox, x[1] - oy)
        parts.append(f"at t = {t:.3f} s V_TT - max(V_TT(t_k-1), delta) = {v - ref:+.1e}, "
                     f"R_i + clear - D = {ri + run.param('clear') - dist:+.1e}")
    found = (f"three_mode.yaml: V_TT(t0 = 0) = {v0:.4f}, V_TT(t1 = {t1:.3f} s) = {v1:.6f}, "
             f"V_TT(t2 = {t2:.3f} s) = {v2:.6f} (V(t2) - V(t1) = {v2 - v1:.1e}). "
             f"V_TT(t1) < V_TT(t0) holds; V_TT(t2) < V_TT(t1) holds only as an equality: the "
             f"MLF gate max(V_TT - max(V_TT(t_k-1), delta), R_i + clear - D) <= 0 fires on the "
             f"crossing of whichever part opens last ({'; '.join(parts)}): at t1 the "
             f"clearance part, leaving a margin, at t2 the V_TT part, leaving none -- the "
             f"second condition of MLF gives <=, not <. Over the Monte-Carlo runs: "
             f"{strict[0]} of {strict[1]} three-mode runs have every switch-in value strictly "
             f"below the previous (by > 1e-6)")
    if first and equal:
        return found, DOES_NOT_HOLD
    return found, (PASS if first and v2 < v1 - tol else FAIL)


@statement("Fig. 9(c)",
           "\"the value 0 of the switching control indicator refers to the added controller "
           "Go-to-goal\" (indicator 1 TT, 2 OA, 0 GG)")
def check_fig9c_indicator(ctx):
    """The indicator sequence of the nominal three-mode run."""
    tr = ctx.three_mode.trace
    seq = [INDICATOR[tr.segments[0].mode]] + [INDICATOR[jp.target] for jp in tr.jumps]
    times = [0.0] + [jp.t for jp in tr.jumps]
    ok = seq == [1, 2, 0, 1, 2, 0, 1]
    found = "indicator " + ", ".join(f"{v} from {t:.3f} s" for v, t in zip(seq, times))
    return found, verdict(ok)


@statement("Fig. 9(d), 9(e)",
           "\"lateral and angular errors are given in (d) and (e) ... due to the MLF "
           "condition, there was no need to maintain Go-to-goal controller until e < e_delta "
           "and theta~ ~ 0\"")
def check_fig9de_errors(ctx):
    """The errors converge; at the switches back into TT they are not yet small."""
    rows = ctx.tt_switch_ins
    run = ctx.three_mode
    a = run.automaton
    x = run.trace.x_final
    _, e_f, th_f = geometry.frenet_line(*(x[a.state.index(n)] for n in ("x", "y", "theta")))
    back = "; ".join(f"t = {t:.3f} s: e = {e:+.3f} m, theta~ = {th:+.3f} rad"
                     for t, e, th, _ in rows[1:])
    ok = abs(float(e_f)) < 1e-3 and abs(float(th_f)) < 1e-3 and \
        all(abs(th) > THETA_DELTA for _, _, th, _ in rows[1:])
    found = (f"at the horizon t = {run.trace.t_final:g} s: e = {float(e_f):.1e} m, theta~ = "
             f"{float(th_f):.1e} rad (TT converges); at the switches back into TT: {back} "
             "(GG handed over long before theta~ ~ 0)")
    return found, verdict(ok)


@statement("Section III-A (TT only)",
           "\"we have to satisfy the second condition of MLF theorem for the trajectory "
           "tracking controller only since it is the only controller which appears two times "
           "in a cycle\"")
def check_tt_only(ctx):
    """Over two obstacles OA and GG are active twice too, and their V rises."""
    run = ctx.three_mode
    parts = []
    rose = False
    for mode in ("OA", "GG"):
        vals = [(t, v) for t, _, _, v in switch_ins(run, mode)]
        parts.append(f"V_{mode} at its switch-ins: " +
                     ", ".join(f"{v:.3f} (t = {t:.2f} s)" for t, v in vals))
        rose |= any(b > a + 1e-6 for (_, a), (_, b) in zip(vals, vals[1:]))
    r = _mlf(run, ("GG",), 0.0)
    found = "; ".join(parts)
    if r.violation is not None:
        found += f"; verify.mlf on GG: {r.violation.kind} violation at t = {r.violation.t:.2f} s"
    found += (". Within one cycle only TT appears twice, but over the run (two obstacles) "
              "OA and GG are switched in twice and their V's at the switch-ins rise, so "
              "Branicky's condition, stated per subsystem, fails for them; it holds if each "
              "obstacle's OA and GG count as separate subsystems (their V's have different "
              "equilibria: the limit cycle and P_t of that obstacle) -- which the paper "
              "does not say")
    return found, (DOES_NOT_HOLD if rose else FAIL)


def _tf_rows(ctx, name: str):
    run = ctx.run(name)
    entries, convs = ctx.gg(name)
    rows = []
    for e, cv in zip(entries, convs):
        rows.append((e, cv, paper_total(run.compiled, e, cv),
                     certified_total(run.compiled, e, cv)))
    return rows


#: Relative slack of "observed <= certified" (event location, interpolation).
CERT_RTOL = 1e-6


@statement("Section III-C (T_f bound)",
           "\"if time of convergence of the Go-to-goal controller is noted T_f ... It can be "
           "concluded that T_f <= (Delta t1 + Delta t2)\"")
def check_tf_bound(ctx):
    """T_f against Delta t1 + Delta t2 computed rigorously (the argument of III-C)."""
    parts, ok = [], True
    for name in ("three_mode", "circular"):
        for e, cv, paper, cert in _tf_rows(ctx, name):
            ok &= math.isfinite(e.t_f) and e.t_f <= cert and cv.total <= cert * (1 + CERT_RTOL)
            parts.append(f"{name} GG entry at t = {e.t:.2f} s (d0 = {e.d0:.3f} m, thR0 = "
                         f"{e.thr0:+.4f} rad): T_f in the run {e.t_f:.3f} s, full convergence "
                         f"{cv.total:.6f} s <= Delta t1 + Delta t2 = {cert:.6f} s")
    s = ctx.montecarlo.tf_summary
    ok &= s["conv_within_certified"] == s["entries"] == s["finite"]
    found = ("Delta t1 + Delta t2 made rigorous: Delta t1 from the exact solution of eq. (6) "
             "(verify.convergence.go_to_goal_bound, minimised over the angle th* below which "
             "eq. (7) is used with cos^2 >= cos^2 th*) plus the exact time of eq. (4)'s "
             "theta~' = -k2 tanh(k3 theta~) down to 1 deg; 'full convergence' = the entry "
             "re-simulated with the MLF gate closed until d <= dmin and then |theta~| <= 1 deg. "
             + "; ".join(parts)
             + f". Monte-Carlo: full convergence <= bound in {s['conv_within_certified']}/"
             f"{s['entries']} GG entries (max ratio {s['conv_over_cert_max']:.6f})")
    return found, verdict(ok)


@statement("Section III-C (the paper's Delta t1 + Delta t2)",
           "Delta t1 = delta t1 + delta with theta~_R' ~ -k2 (1 - eps1) above 10 deg and "
           "tanh(k3 theta_R) = k3 theta_R below, Delta t2 from eq. (8) with cos^2 = 1 - eps2: "
           "\"T_f < Delta t1 + Delta t2\"")
def check_tf_paper_estimate(ctx):
    """The paper's approximate Delta t1 + Delta t2 is an estimate, not a bound."""
    parts, over = [], []
    for name in ("three_mode", "circular"):
        for e, cv, paper, cert in _tf_rows(ctx, name):
            parts.append(f"{name} t = {e.t:.2f} s: full convergence {cv.total:.4f} s vs "
                         f"{paper:.4f} s (T_f in the run {e.t_f:.3f} s)")
            if cv.total > paper * (1 + CERT_RTOL):
                over.append(f"{name} GG entry at t = {e.t:.2f} s: {cv.total:.4f} s > "
                            f"{paper:.4f} s (+{100 * (cv.total / paper - 1):.3f} %; theta~ on "
                            f"arrival {math.degrees(cv.th_arrival):.1f} deg)")
    s = ctx.montecarlo.tf_summary
    found = ("the paper's estimate (eps1 = 1 - tanh(k3 10 deg), exponential phase to 1 deg, "
             "eq. (8) with eps2 = 1 - cos^2 1 deg, and delta for eq. (4) 'in the same way'; "
             "verify.convergence.paper_bound): " + "; ".join(parts)
             + f". The in-situ T_f is below it in every entry (Monte-Carlo "
             f"{s['within_paper']}/{s['entries']}), but the full convergence exceeds it in "
             f"{'; '.join(over) if over else 'no nominal entry'} and in "
             f"{s['entries'] - s['conv_within_paper']}/{s['entries']} Monte-Carlo entries (max "
             f"+{100 * (s['conv_over_paper_max'] - 1):.3f} %): the exponential phase "
             "(tanh(u) ~ u) underestimates the orientation-correction time (see the "
             "exponential-phase check), so the estimate is not a bound; the rigorous form "
             "holds (previous check)")
    return found, (DOES_NOT_HOLD if over else PASS)


@statement("Section IV (T_f << bound)",
           "\"It is shown that T_f << Delta t1 + Delta t2\" (Fig. 9(d), (e))")
def check_tf_much_smaller(ctx):
    """The in-situ go-to-goal time against the paper's bound, per entry and worst case."""
    parts, ok = [], True
    run = ctx.three_mode
    vmax, k2, k3 = run.param("vmax"), run.param("k2"), run.param("k3")
    dmin = run.param("dmin")
    for e, cv, paper, _ in _tf_rows(ctx, "three_mode"):
        worst, _ = paper_bound(e.d0, math.pi, dmin, vmax, k2, k3)
        worst += paper_bound(dmin, math.pi, dmin, vmax, k2, k3)[0]
        ratio = e.t_f / paper
        ok &= ratio <= MUCH_SMALLER
        parts.append(f"entry t = {e.t:.2f} s: T_f = {e.t_f:.3f} s = {ratio:.2f} x the "
                     f"per-entry Delta t1 + Delta t2 ({paper:.3f} s) and {e.t_f / worst:.2f} x "
                     f"the worst case over theta~_R, theta~ in [-pi, pi] ({worst:.3f} s)")
    mc = ctx.montecarlo
    found = ("; ".join(parts) + f"; '<<' read as at most {MUCH_SMALLER:g} x. Monte-Carlo: "
             f"T_f/(Delta t1 + Delta t2) median {mc.tf_summary['ratio_median']:.2f}, max "
             f"{mc.tf_summary['ratio_max']:.2f}. T_f is well below the bound because the MLF "
             "gate hands over to TT long before P_t is reached")
    return found, verdict(ok)


@statement("Section II-B / V (circle)",
           "\"provided that the robot is not on the singular point e = 1/c(s)\"; the third "
           "controller \"overcomes different constraints (... singularities of trajectory "
           "tracking controller)\"")
def check_circular(ctx):
    """The circular reference: curvature term, singular set kept away, same behaviour."""
    run = ctx.circular
    rc = run.param("Rc")
    z = _zeno(run)
    r = _mlf(run, ("TT",), run.param("delta"))
    t, x, modes = path(run)
    tt = np.array([m == "TT" for m in modes])
    _, e, _ = geometry.frenet_circle(x[:, 0], x[:, 1], x[:, 2], rc)
    margin = float(np.min(1 - e[tt] / rc))
    rot = oa_rotations(run)
    ok = run.trace.status.value == "horizon" and z.kind == "none" and r.violation is None \
        and margin > run.param("sing_margin") and [s > 0 for _, _, s in rot] == [True, False]
    found = (f"circular.yaml (Rc = {rc:g} m): status {run.trace.status.value}, "
             f"{run.trace.n_jumps} jumps ({', '.join(jp.transition for jp in run.trace.jumps)}), "
             f"verify.zeno '{z.kind}', MLF for TT (relaxed by delta): "
             f"{'holds' if r.violation is None else 'violated'}; min 1 - e c in TT = "
             f"{margin:.3f} (singular set at 0; invariant > {run.param('sing_margin'):g}); "
             f"obstacle 1 {'ccw' if rot[0][2] > 0 else 'cw'}, obstacle 2 "
             f"{'ccw' if rot[1][2] > 0 else 'cw'}")
    return found, verdict(ok)
