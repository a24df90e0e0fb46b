"""The result of the Zeno check: the verdict over all runs, the worst run, and the
explanation (with the regularisations that remove what was found)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .findings import InstantEdge, ZenoRun
from .options import ZenoOptions

#: Ways to remove each kind of finding, as templates filled in with the model's own
#: modes and transitions (:func:`regularisations`).  Each says what to write in the
#: file.
_ADVICE = {
    "zeno": (
        "a rest mode: fire {transition} only while the jump is large enough "
        "(`provided:` on a speed or gap above a threshold) and add a transition to a "
        "mode with zero flow otherwise -- what the physical system does at its "
        "accumulation time",
        "a dwell time: a register t_in set by the reset (t_in: t) and `provided: t - "
        "t_in >= tau` on {transition}, so that jumps are at least tau seconds apart",
        "a horizon below the accumulation time (t_Z above): the model is valid up to "
        "t_Z only",
        "temporal regularisation (Johansson, Egerstedt, Lygeros and Sastry, Systems "
        "& Control Letters 38, 1999): a short intermediate mode of fixed duration "
        "epsilon at each jump",
    ),
    "chatter": (
        "hysteresis: switch {a}->{b} at g <= 0 but back {b}->{a} only at g >= h > 0 "
        "(two surfaces instead of one)",
        "a dwell time: a register t_in set by the reset (t_in: t) and `provided: t - "
        "t_in >= tau` on the way back, so that neither {a} nor {b} is left sooner than "
        "tau seconds",
        "a third mode between {a} and {b}, left only when a condition that cannot "
        "hold again at once is met (e.g. a Lyapunov function has decreased)",
        "temporal regularisation (Johansson et al., 1999): a short intermediate mode "
        "of fixed duration epsilon at each switch",
        "for a sliding surface: a mode with the sliding (Filippov) dynamics on the "
        "surface, entered where both flows push toward it",
    ),
    "zeno_instant": (
        "a reset that lands past the next guard's surface, not inside it: change the "
        "reset of {transition} or the guard of the transition that fires after it",
        "`provided:` on the transition that fires right after {transition}, false "
        "where the reset lands",
        "a dwell time: a register t_in set by the reset (t_in: t) and `provided: t - "
        "t_in >= tau` on the next transition",
    ),
}
#: Advice when only possible instant loops (not proven) were found.
_LOOP_ADVICE = _ADVICE["zeno_instant"]


def regularisations(kind: str, worst: ZenoRun | None = None,
                    cycles: Sequence[Sequence[str]] = ()) -> tuple[str, ...]:
    """Ways to remove a finding of ``kind``, naming the model's own modes and
    transitions (those of the worst run's burst, chatter or loop).

    Parameters
    ----------
    kind : "zeno", "chatter", "zeno_instant" (or another kind: no advice unless
        ``cycles`` lists possible instant loops)
    worst : the run the finding comes from, optional
    cycles : possible instant loops (transition names)

    Returns
    -------
    tuple of str
    """
    names = {"transition": "the transition that jumps", "a": "A", "b": "B"}
    if kind == "chatter" and worst is not None and worst.chatter is not None:
        names.update(a=worst.chatter.modes[0], b=worst.chatter.modes[1],
                     transition=worst.chatter.transitions[0])
    elif kind == "zeno" and worst is not None and worst.accumulation is not None:
        if worst.burst_transitions:
            names["transition"] = worst.burst_transitions[0]
    elif kind == "zeno_instant" and worst is not None and worst.instant is not None:
        names["transition"] = worst.instant.cycle[0]
    elif cycles:
        names["transition"] = cycles[0][0]
        return tuple(t.format(**names) for t in _LOOP_ADVICE)
    return tuple(t.format(**names) for t in _ADVICE.get(kind, ()))


@dataclass(frozen=True)
class ZenoResult:
    """Outcome of the Zeno check."""

    verdict: str
    kind: str
    zeno_time: float | None
    zeno_time_error: float | None
    jumps: int
    samples: int
    horizon: float
    counts: dict
    worst: dict | None
    edges: tuple[InstantEdge, ...] = ()
    cycles: tuple[tuple[str, ...], ...] = ()
    notes: tuple[str, ...] = ()
    regularisations: tuple[str, ...] = ()
    method: str = ""
    explanation: str = ""
    seconds: float = 0.0
    check: str = "zeno"
    sampled: dict | None = None

    def to_dict(self) -> dict:
        return {"check": "zeno", "verdict": self.verdict, "kind": self.kind,
                "zeno_time": self.zeno_time, "zeno_time_error": self.zeno_time_error,
                "jumps": self.jumps, "samples": self.samples, "horizon": self.horizon,
                "sampled": self.sampled,
                "counts": dict(self.counts), "worst": self.worst,
                "instant_edges": [e.to_dict() for e in self.edges],
                "possible_instant_loops": [list(c) for c in self.cycles],
                "notes": list(self.notes),
                "regularisations": list(self.regularisations),
                "method": self.method, "explanation": self.explanation,
                "seconds": self.seconds}

    def summary(self) -> str:
        text = f"zeno: {self.verdict} -- {self.kind}"
        if self.zeno_time is not None:
            text += f" at t_Z = {self.zeno_time:.9g} +- {self.zeno_time_error:.2g} s"
        if self.worst and self.worst.get("chatter") and self.kind == "chatter":
            ch = self.worst["chatter"]
            text += (f" ({ch['jumps']} jumps {'<->'.join(ch['modes'])} in "
                     f"[{ch['t_start']:.4g}, {ch['t_end']:.4g}] s)")
        if self.worst and self.worst.get("instant") and self.kind == "zeno_instant":
            text += f" (cycle {' -> '.join(self.worst['instant']['cycle'])})"
        return text + (f"; {self.samples} run{'s' if self.samples != 1 else ''}, max "
                       f"{self.jumps} jumps")


_SEVERITY = {"zeno_instant": 4, "zeno": 3, "chatter": 2, "undecided": 1, "none": 0}


def _seed_text(seeds: Sequence[int | None]) -> str:
    """"the nominal run", "seed 3", "seeds 0-19", "seeds 0-4, 7, 9" (sorted)."""
    if not seeds:
        return "no run"
    if all(s is None for s in seeds):
        return "the nominal run"
    vals = sorted({int(s) for s in seeds if s is not None})
    parts, i = [], 0
    while i < len(vals):
        j = i
        while j + 1 < len(vals) and vals[j + 1] == vals[j] + 1:
            j += 1
        parts.append(str(vals[i]) if i == j else f"{vals[i]}-{vals[j]}")
        i = j + 1
    return ("seed " if len(vals) == 1 else "seeds ") + ", ".join(parts)


def _sampled(runs: Sequence[ZenoRun], options: ZenoOptions) -> tuple[dict, str]:
    """What was simulated, as a record and as a sentence."""
    raw: dict[tuple, list] = {}
    for r in runs:
        key = (r.source, r.horizon if r.horizon is not None else options.horizon)
        raw.setdefault(key, []).append(r.seed)
    # The check's own runs first, then by campaign name and horizon (not run order).
    groups = {k: raw[k] for k in sorted(raw, key=lambda k: (k[0] != "zeno", k[0], k[1]))}
    record = {"runs": len(runs),
              "groups": [{"source": src, "horizon": h, "runs": len(seeds),
                          "seeds": [s for s in sorted(seeds, key=lambda s: (s is None,
                                                                            s or 0))]}
                         for (src, h), seeds in groups.items()]}
    texts = []
    for (src, h), seeds in groups.items():
        n = len(seeds)
        what = (_seed_text(seeds) if all(s is None for s in seeds)
                else f"{n} scenario run{'s' if n != 1 else ''} ({_seed_text(seeds)})")
        extra = "" if src == "zeno" else (f", re-simulated from the {src} campaign where "
                                          f"they ended with a Zeno-like status")
        texts.append(f"{what} over {h:g} s{extra}")
    return record, "Sampled: " + "; ".join(texts) + "." if texts else "Sampled: no run."


def summarize(runs: Sequence[ZenoRun], options: ZenoOptions, *,
              structural: tuple | None = None, replay=None, seconds: float = 0.0
              ) -> ZenoResult:
    """Aggregate per-run findings (and the structural check) into the result."""
    runs = list(runs)
    counts = {k: 0 for k in _SEVERITY}
    for r in runs:
        counts[r.kind] += 1
    # Worst run: most severe finding, then the earliest t_Z / most jumps, then the
    # smallest seed (reproducible whatever the order of the records).
    def rank(r: ZenoRun):
        tz = r.accumulation.zeno_time if (r.kind == "zeno" and r.accumulation) else 0.0
        return (-_SEVERITY[r.kind], tz, -r.jumps, r.seed is None, r.seed or 0,
                r.source)
    worst_run = min(runs, key=rank, default=None)
    kind = worst_run.kind if worst_run else "none"
    edges, cycles, notes = structural or ((), (), ())
    definite = [c for c in cycles
                if all(_edge(edges, u, v).how == "always" for u, v in zip(c, c[1:]))]
    if kind in ("none", "undecided") and definite:
        kind = "zeno_instant"
    verdict = ("fail" if kind in ("zeno_instant", "zeno", "chatter")
               else "unknown" if kind == "undecided" or not runs else "pass")
    worst = None
    if worst_run is not None:
        worst = worst_run.to_dict()
        if replay is not None and worst_run.seed is not None:
            h = worst_run.horizon
            if h is not None and h != options.horizon:
                try:        # a run re-simulated from another campaign's horizon
                    worst["replay"] = replay(worst_run.seed, h)
                except TypeError:
                    worst["replay"] = replay(worst_run.seed)
            else:
                worst["replay"] = replay(worst_run.seed)
    zt = zerr = None
    if worst_run is not None and worst_run.accumulation is not None and kind == "zeno":
        zt = worst_run.accumulation.zeno_time
        zerr = worst_run.accumulation.zeno_time_error
    sampled, sampled_text = _sampled(runs, options)
    advice = regularisations(kind, worst_run, cycles) if verdict != "pass" or cycles \
        else ()
    text = _explain(runs, worst_run, kind, counts, options, edges, cycles, definite,
                    sampled_text, advice)
    return ZenoResult(
        verdict=verdict, kind=kind, zeno_time=zt, zeno_time_error=zerr,
        jumps=max((r.jumps for r in runs), default=0), samples=len(runs),
        horizon=options.horizon, counts=counts, worst=worst, edges=tuple(edges),
        cycles=tuple(cycles), notes=tuple(notes),
        regularisations=advice,
        method=("trace analysis (geometric fit of inter-jump intervals over every "
                "period up to 64 and every burst, Filippov sliding and shrinking dwell "
                "for chatter, instant loops) and structural check of guards after "
                "resets"),
        explanation=text, seconds=seconds, sampled=sampled)


def _after_zeno(run: ZenoRun) -> str:
    """What a run that reached a Zeno point did after it, as a sentence."""
    cont = run.continuation
    more = (f"; it has {len(run.accumulations)} bursts, the first reached one is "
            f"reported" if len(run.accumulations) > 1 else "")
    if not cont:
        return f"The run ended with status {run.status} at t={run.t_final:.6g} s{more}."
    return (f"No execution passes its Zeno point: the rest of the run, from t_Z to "
            f"t={cont['t_final']:.6g} s (status {cont['status']}, {cont['jumps']} jump"
            f"{'s' if cont['jumps'] != 1 else ''} and {cont['bursts']} burst"
            f"{'s' if cont['bursts'] != 1 else ''} after the accumulation), is a "
            f"numerical continuation of the simulator, not a solution of the automaton, "
            f"and is not analysed as behaviour{more}.")


def _run_name(run: ZenoRun) -> str:
    return "The nominal run" if run.seed is None else f"Run seed {run.seed}"


def _edge(edges, u, v) -> InstantEdge:
    return next(e for e in edges if e.after == u and e.fires == v)


def _explain(runs, worst, kind, counts, options, edges, cycles, definite,
             sampled_text="", advice=()) -> str:
    parts = [f"{len(runs)} run{'s' if len(runs) != 1 else ''}: "
             + ", ".join(f"{v} {k}" for k, v in counts.items() if v) + "."]
    if sampled_text:
        parts.append(sampled_text)
    if worst is not None and worst.kind == "zeno_instant" and worst.instant:
        parts.append(f"{_run_name(worst)}: {worst.instant.jumps} jumps at the "
                     f"instant t={worst.instant.t:.9g} s, cycle "
                     f"{' -> '.join(worst.instant.cycle)} (a reset lands where the next "
                     f"guard already holds).")
    elif worst is not None and worst.kind == "zeno" and worst.accumulation:
        acc = worst.accumulation
        parts.append(
            f"{_run_name(worst)}: {acc.jumps} jump times in [{acc.t_first:.6g}, "
            f"{acc.t_last:.9g}] s contract geometrically (ratio {acc.ratio:.6g} per jump"
            + (f", {acc.period_ratio:.6g} per {acc.period} jumps" if acc.period > 1
               else "") + f", {acc.decades:.1f} decades) and go on to within "
            f"{max(acc.remaining, 0.0):.2g} s of the extrapolated accumulation (Zeno) "
            f"time t_Z = {acc.zeno_time:.10g} +- {acc.zeno_time_error:.2g} s (bar: "
            + ", ".join(f"{n} {v:.1g}" for n, v in acc.error_parts) + "). "
            + _after_zeno(worst))
    elif worst is not None and worst.kind == "chatter" and worst.chatter:
        ch = worst.chatter
        parts.append(
            f"{_run_name(worst)}: {ch.jumps} jumps alternating {ch.modes[0]} <-> "
            f"{ch.modes[1]} ({ch.transitions[0]}, {ch.transitions[1]}) within "
            f"[{ch.t_start:.9g}, {ch.t_end:.9g}] s, mean dwell {ch.mean_dwell:.3g} s "
            f"(min {ch.min_dwell:.3g} s), both directions on one switching surface (no "
            f"hysteresis)"
            + (f"; at {ch.sliding_fraction:.0%} of the switching points the flows on "
               f"both sides push toward the surface: sliding (Filippov)"
               if ch.sliding else "")
            + ("; the dwell times shrink" if ch.shrinking else "") + ".")
    elif worst is not None and worst.kind == "undecided":
        if worst.reason:
            parts.append(f"{_run_name(worst)}: {worst.reason}; nothing is claimed about "
                         f"the rest of the horizon. Raise simulation.max_jumps or the "
                         f"horizon, or fix the run's stop, to decide.")
        else:
            parts.append(f"{_run_name(worst)} stopped at max_jumps ({worst.jumps} jumps) "
                         f"with no geometric accumulation or chatter recognised; raise "
                         f"simulation.max_jumps or the horizon to decide.")
    else:
        stopped = sum(1 for r in runs for a in r.accumulations if a.outcome == "stopped")
        parts.append("No accumulation of jump times reached, no chatter (alternating "
                     f"jumps, >= {options.min_jumps}, on one surface, sliding or with "
                     "shrinking dwell) and no instant loop"
                     + (f"; {stopped} contracting burst{'s' if stopped != 1 else ''} "
                        f"stopped before its accumulation point (the jumps stop: not "
                        f"Zeno)" if stopped else "") + ".")
    if edges:
        parts.append("After a reset, transitions that may already hold: "
                     + "; ".join(f"{e.after} then {e.fires} ({e.how}, {e.method}"
                                 + (f", {e.fraction:.0%} of surface points"
                                    if e.method == "sampled" else "") + ")"
                                 for e in edges) + ".")
    if cycles:
        parts.append("Possible instant loops: "
                     + "; ".join(" -> ".join(c) for c in cycles)
                     + (" (proven to fire at once)" if definite else "") + ".")
    if advice:
        parts.append("To remove it: " + " | ".join(advice) + ".")
    return " ".join(parts)
