"""Beyond the paper: hard switching against the three-mode architecture, Monte-Carlo.

Both automata (``sims/robot/hard_switching.yaml``, ``sims/robot/three_mode.yaml``) are
run on the *same* random draws: the files' ``scenario`` (initial lateral error and
heading, obstacle offsets ``oy1``, ``oy2``; :func:`hybrid.sample_scenario`) plus
obstacle positions and radii drawn here (:data:`EXTRA`, passed as ``parameters=``
overrides to :func:`hybrid.simulate`; derived parameters such as R_i and P_t follow).
Run ``s`` draws its extra values from ``numpy.random.default_rng([s, EXTRA_STREAM])``.

Per run:

* **chatter** -- some obstacle sees at least :data:`CHATTER_SWITCHES` switches into or
  out of OA (one clean passage has 2); and, independently, the toolkit's
  :func:`verify.zeno.analyze_run` classifies the run as ``chatter``;
* **MLF violation** -- :func:`verify.mlf.check_run` for TT with ``relax = delta`` (the
  paper's relaxed condition: V_TT rising inside TT, or a switch into TT with V_TT above
  max(V_TT at the previous switch-in, delta)); and with ``relax = 0`` (Branicky's
  condition unrelaxed);
* the go-to-goal time T_f of every GG entry (three-mode) against the paper's
  Delta t1 + Delta t2 and the certified bound.

Rates come with exact two-sided Clopper-Pearson intervals
(:func:`verify.stats.clopper_pearson_interval`, scipy's beta quantiles).
"""
from __future__ import annotations

__all__ = ["EXTRA", "EXTRA_STREAM", "CHATTER_SWITCHES", "CONFIDENCE", "RunRecord", "Rate",
           "Study", "draw", "record_run", "run_study", "rates_table", "tf_table",
           "check_mc_chatter", "check_mc_mlf", "check_mc_relaxation", "check_mc_tf"]

import math
import time
from dataclasses import dataclass, field

import numpy as np

import hybrid
from verify import mlf, zeno
from verify.stats import clopper_pearson_interval

from .models import compile_robot
from .outcome import statement, verdict
from .simulations import (GGEntry, Run, certified_total, converge_entries, gg_entries_of,
                          paper_total, path, switch_ins, tt_oa_switches)

#: Extra random parameters: name -> uniform range (same draws for both automata).
EXTRA = {"ox1": (8.5, 11.5), "ox2": (23.5, 26.5), "r1": (0.6, 1.0), "r2": (0.8, 1.2)}
#: Second word of the extra draws' seed sequence (run s uses default_rng([s, this])).
EXTRA_STREAM = 20_240
#: Switches into/out of OA at one obstacle that count as chatter (a passage has 2).
CHATTER_SWITCHES = 4
#: Confidence level of the Clopper-Pearson intervals.
CONFIDENCE = 0.95
#: The two automata compared, in table order.
AUTOMATA = ("hard_switching", "three_mode")


@dataclass(frozen=True)
class RunRecord:
    """What one Monte-Carlo run showed (see the module docstring)."""

    automaton: str
    seed: int
    status: str
    jumps: int
    switches: dict
    chatter: bool
    zeno_kind: str
    mlf_relaxed: bool
    mlf_strict: bool
    strict_decrease: bool
    clearance: float
    strict_reference: float = math.nan


@dataclass(frozen=True)
class Rate:
    """k of n runs, with the two-sided Clopper-Pearson interval [lo, hi]."""

    k: int
    n: int
    lo: float
    hi: float

    @property
    def p(self) -> float:
        return self.k / self.n if self.n else math.nan

    def __str__(self) -> str:
        return f"{self.k}/{self.n} = {self.p:.3f} [{self.lo:.3f}, {self.hi:.3f}]"


@dataclass
class Study:
    """The Monte-Carlo study: records per automaton, rates, T_f of the GG entries."""

    samples: int
    seed: int
    records: dict = field(default_factory=dict)
    rates: dict = field(default_factory=dict)
    tf: list = field(default_factory=list)
    tf_summary: dict = field(default_factory=dict)
    strict_decrease_fraction: tuple = (0, 0)
    seconds: float = 0.0


def draw(seeds: list[int]) -> dict[str, tuple[np.ndarray, dict]]:
    """Initial states and parameter overrides of the runs, per automaton.

    Returns
    -------
    dict name -> (initial_state (n, d), parameters name -> (n,))
    """
    extra = {k: np.empty(len(seeds)) for k in EXTRA}
    for i, s in enumerate(seeds):
        rng = np.random.default_rng([s, EXTRA_STREAM])
        for k, (lo, hi) in EXTRA.items():
            extra[k][i] = rng.uniform(lo, hi)
    out = {}
    for name in AUTOMATA:
        d = hybrid.sample_scenario(compile_robot(name), seeds)
        out[name] = (d.state, {**d.parameters, **extra})
    return out


def _clearance(run: Run) -> float:
    """Smallest distance of the path to an obstacle's surface (negative: collision)."""
    _, x, _ = path(run, 4)
    best = math.inf
    for i in (1, 2):
        ox, oy, r = (run.param(f"{k}{i}") for k in ("ox", "oy", "r"))
        best = min(best, float(np.min(np.hypot(x[:, 0] - ox, x[:, 1] - oy) - r)))
    return best


def record_run(run: Run) -> RunRecord:
    """Analyse one Monte-Carlo run."""
    tr = run.trace
    delta = run.param("delta")
    counts = tt_oa_switches(tr)
    z = zeno.analyze_run(run.compiled, tr, zeno.ZenoOptions(horizon=tr.t_final,
                                                            structural=False))
    opts = dict(modes=("TT",), horizon=tr.t_final)
    relaxed = mlf.check_run(run.compiled, tr, mlf.MLFOptions(relax=delta, **opts))
    strict = mlf.check_run(run.compiled, tr, mlf.MLFOptions(relax=0.0, **opts))
    values = [v for _, _, _, v in switch_ins(run, "TT")]
    decreasing = all(b < a - 1e-6 * (1 + abs(a)) for a, b in zip(values, values[1:]))
    ref = strict.violation.reference if strict.violation is not None else math.nan
    return RunRecord(run.name, int(tr.seed), tr.status.value, tr.n_jumps, counts,
                     any(n >= CHATTER_SWITCHES for n in counts.values()), z.kind,
                     relaxed.violation is not None, strict.violation is not None,
                     decreasing, _clearance(run), ref)


def _rate(flags) -> Rate:
    flags = list(flags)
    k, n = int(sum(flags)), len(flags)
    lo, hi = clopper_pearson_interval(k, n, CONFIDENCE)
    return Rate(k, n, lo, hi)


def run_study(samples: int, seed: int = 0) -> Study:
    """Simulate ``samples`` paired runs of both automata and analyse them.

    Parameters
    ----------
    samples : int
        Runs per automaton (seeds ``seed .. seed + samples - 1``).
    seed : int
        First seed.

    Returns
    -------
    Study
    """
    t0 = time.perf_counter()
    seeds = list(range(seed, seed + samples))
    draws = draw(seeds)
    study = Study(samples, seed)
    entries: list[GGEntry] = []
    for name in AUTOMATA:
        c = compile_robot(name)
        X, params = draws[name]
        res = hybrid.simulate(c, initial_state=X, parameters=params, seeds=seeds,
                              record="dense")
        recs = []
        for i in range(len(seeds)):
            tr = res.trace(i)
            run = Run(name, c, tr)
            recs.append(record_run(run))
            if name == "three_mode":
                entries += gg_entries_of(c, tr)
        study.records[name] = recs
        study.rates[(name, "chatter")] = _rate(r.chatter for r in recs)
        study.rates[(name, "chatter_zeno")] = _rate(r.zeno_kind == "chatter" for r in recs)
        study.rates[(name, "mlf")] = _rate(r.mlf_relaxed for r in recs)
        study.rates[(name, "mlf_strict")] = _rate(r.mlf_strict for r in recs)
        study.rates[(name, "incomplete")] = _rate(r.status != "horizon" for r in recs)
        study.rates[(name, "collision")] = _rate(r.clearance <= 0 for r in recs)
    tm = study.records["three_mode"]
    study.strict_decrease_fraction = (sum(r.strict_decrease for r in tm), len(tm))
    c = compile_robot("three_mode")
    convs = converge_entries(c, entries)
    for e, cv in zip(entries, convs):
        study.tf.append((e, cv, paper_total(c, e, cv), certified_total(c, e, cv)))
    study.tf_summary = _tf_summary(study.tf)
    study.seconds = time.perf_counter() - t0
    return study


def _tf_summary(tf: list) -> dict:
    tfs = np.array([e.t_f for e, _, _, _ in tf])
    conv = np.array([cv.total for _, cv, _, _ in tf])
    paper = np.array([p for _, _, p, _ in tf])
    cert = np.array([c for _, _, _, c in tf])
    ratio = tfs / paper
    return {"entries": len(tf), "finite": int(np.isfinite(tfs).sum()),
            "within_paper": int(np.sum(tfs <= paper)),
            "conv_within_paper": int(np.sum(conv <= paper * (1 + 1e-9))),
            "conv_within_certified": int(np.sum(conv <= cert * (1 + 1e-6))),
            "tf_median": float(np.median(tfs)) if len(tf) else math.nan,
            "tf_max": float(np.max(tfs)) if len(tf) else math.nan,
            "ratio_median": float(np.median(ratio)) if len(tf) else math.nan,
            "ratio_max": float(np.max(ratio)) if len(tf) else math.nan,
            "conv_over_paper_max": float(np.max(conv / paper)) if len(tf) else math.nan,
            "conv_over_cert_max": float(np.max(conv / cert)) if len(tf) else math.nan}


_ROWS = (("chatter", f"chatter (>= {CHATTER_SWITCHES} OA switches at one obstacle)"),
         ("chatter_zeno", "chatter (verify.zeno)"),
         ("mlf", "MLF violated (TT, relaxed by delta)"),
         ("mlf_strict", "Branicky violated (TT, unrelaxed)"),
         ("incomplete", "runs ended before the horizon"),
         ("collision", "collisions (path inside an obstacle)"))


def rates_table(study: Study) -> str:
    """The rates as a Markdown table (k/n = rate [95 % Clopper-Pearson interval])."""
    lines = [f"| {study.samples} paired runs (seeds {study.seed}-{study.seed + study.samples - 1}) "
             "| hard switching (Fig. 3a) | three-mode (Fig. 3b) |", "|---|---|---|"]
    for key, label in _ROWS:
        lines.append(f"| {label} | {study.rates[('hard_switching', key)]} | "
                     f"{study.rates[('three_mode', key)]} |")
    for label, fn in (("jumps per run (min-max)", lambda rs: f"{min(r.jumps for r in rs)}-"
                       f"{max(r.jumps for r in rs)}"),
                      ("OA switches at one obstacle (max)", lambda rs: str(max(
                          max(r.switches.values(), default=0) for r in rs))),
                      ("smallest clearance to an obstacle [m]", lambda rs: f"{min(r.clearance for r in rs):.3f}")):
        lines.append(f"| {label} | {fn(study.records['hard_switching'])} | "
                     f"{fn(study.records['three_mode'])} |")
    return "\n".join(lines)


def tf_table(study: Study) -> str:
    """The go-to-goal times of the three-mode runs as a Markdown table."""
    s = study.tf_summary
    n = s["entries"]
    return "\n".join([
        "| go-to-goal entries (three-mode) | value |", "|---|---|",
        f"| entries | {n} |",
        f"| T_f (entry into GG to the switch into TT) median / max [s] | "
        f"{s['tf_median']:.3f} / {s['tf_max']:.3f} |",
        f"| T_f / (Delta t1 + Delta t2) median / max | {s['ratio_median']:.3f} / "
        f"{s['ratio_max']:.3f} |",
        f"| T_f <= Delta t1 + Delta t2 | {s['within_paper']}/{n} |",
        f"| full convergence (d <= dmin, then theta~ <= 1 deg) <= Delta t1 + Delta t2 | "
        f"{s['conv_within_paper']}/{n} (max ratio {s['conv_over_paper_max']:.4f}) |",
        f"| full convergence <= certified bound | {s['conv_within_certified']}/{n} "
        f"(max ratio {s['conv_over_cert_max']:.4f}) |"])


# ------------------------------------------------------------------ checks
@statement("beyond the paper: chatter",
           "the go-to-goal node removes the oscillatory switching of hard switches "
           "(\"our architecture prevents useless switches\", Section V), over random "
           "obstacles and initial errors")
def check_mc_chatter(ctx):
    """Chatter rates, hard switching against three-mode."""
    st = ctx.montecarlo
    h, t = st.rates[("hard_switching", "chatter")], st.rates[("three_mode", "chatter")]
    hz, tz = (st.rates[("hard_switching", "chatter_zeno")],
              st.rates[("three_mode", "chatter_zeno")])
    ok = t.k == 0 and tz.k == 0 and h.lo > 0.5
    found = (f"chatter rate, >= {CHATTER_SWITCHES} OA switches at one obstacle: hard {h}, "
             f"three-mode {t}; verify.zeno 'chatter': hard {hz}, three-mode {tz} "
             f"({int(CONFIDENCE * 100)} % Clopper-Pearson)")
    return found, verdict(ok)


@statement("beyond the paper: MLF",
           "with the go-to-goal controller the (relaxed) second MLF condition for TT holds; "
           "with hard switches it does not (Sections III-A, IV)")
def check_mc_mlf(ctx):
    """MLF violation rates, hard switching against three-mode."""
    st = ctx.montecarlo
    h, t = st.rates[("hard_switching", "mlf")], st.rates[("three_mode", "mlf")]
    col = [st.rates[(n, "collision")].k for n in AUTOMATA]
    inc = [st.rates[(n, "incomplete")].k for n in AUTOMATA]
    ok = t.k == 0 and h.lo > 0.5 and col == [0, 0] and inc == [0, 0]
    found = (f"runs violating the MLF condition for TT (relaxed by delta): hard {h}, "
             f"three-mode {t}; collisions {dict(zip(AUTOMATA, col))}, runs ended early "
             f"{dict(zip(AUTOMATA, inc))}")
    return found, verdict(ok)


@statement("beyond the paper: relaxation",
           "\"In practice, it is not possible to satisfy the MLF condition all the time ... "
           "we allow the control to switch in trajectory tracking for the k-th time, when "
           "V_TT(t_{k-1}) ~ 0\" (Section III-A)")
def check_mc_relaxation(ctx):
    """The relaxation is needed: Branicky's unrelaxed condition fails in some runs."""
    st = ctx.montecarlo
    strict, relaxed = st.rates[("three_mode", "mlf_strict")], st.rates[("three_mode", "mlf")]
    refs = [r.strict_reference for r in st.records["three_mode"] if r.mlf_strict]
    delta = float(compile_robot("three_mode").automaton.parameter_dict["delta"])
    below = sum(1 for v in refs if v < delta)
    ok = strict.k > 0 and relaxed.k == 0 and below == len(refs)
    found = (f"three-mode runs violating Branicky's unrelaxed switch-in condition "
             f"V_TT(t_k) <= V_TT(t_{{k-1}}): {strict}; with the relaxation "
             f"V_TT(t_k) <= max(V_TT(t_{{k-1}}), delta): {relaxed}. In {below} of the "
             f"{len(refs)} violating runs the previous switch-in value V_TT(t_{{k-1}}) was "
             f"already below delta = {delta:g} (largest {max(refs, default=math.nan):.2e}; "
             "e.g. a start near the line): there the relaxed gate lets TT back in above it, "
             "as the paper intends")
    return found, verdict(ok)


@statement("beyond the paper: T_f",
           "T_f <= Delta t1 + Delta t2 for every go-to-goal step (Section III-C), over "
           "random obstacles and initial errors")
def check_mc_tf(ctx):
    """Distribution of T_f against the bound."""
    st = ctx.montecarlo
    s = st.tf_summary
    ok = s["entries"] > 0 and s["finite"] == s["entries"] and \
        s["within_paper"] == s["entries"] and s["conv_within_certified"] == s["entries"]
    # the paper's own estimate is exceeded now and then (Section III-C check)
    found = (f"{s['entries']} GG entries in {st.samples} three-mode runs: T_f median "
             f"{s['tf_median']:.3f} s, max {s['tf_max']:.3f} s; T_f/(Delta t1 + Delta t2) "
             f"median {s['ratio_median']:.3f}, max {s['ratio_max']:.3f}; full convergence "
             f"within the paper's Delta t1 + Delta t2 in {s['conv_within_paper']}/{s['entries']} "
             f"(max ratio {s['conv_over_paper_max']:.4f}), within the certified bound in "
             f"{s['conv_within_certified']}/{s['entries']} (max ratio "
             f"{s['conv_over_cert_max']:.4f})")
    return found, verdict(ok)
