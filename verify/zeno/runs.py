"""Per run: what one run shows (instant loop, Zeno accumulation, chatter, undecided
or none), the runs of other campaigns re-analysed, and the campaign consumer."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from hybrid import CompiledAutomaton, Status, Trace

from .accumulation import find_accumulations
from .chatter import find_chatter
from .findings import Accumulation, InstantLoop, ZenoRun
from .guards import jump_resolution
from .instant import instant_loop
from .options import ZenoOptions
from .tuning import EVIDENCE_RUNS, POINTS_PER_RUN, TIME_NOISE, ZENO_LIKE_STATUSES


def _visited_points(compiled: CompiledAutomaton, trace: Trace, per_run: int) -> tuple:
    """Up to ``per_run`` (state, registers) points per mode along the run."""
    out = []
    by_mode: dict[str, list] = {}
    for seg in trace.segments:
        by_mode.setdefault(seg.mode, []).append(seg)
    for mode, segs in by_mode.items():
        xs = np.concatenate([s.x for s in segs])
        rs = np.concatenate([np.repeat(s.registers.reshape(1, -1), len(s.x), axis=0)
                             for s in segs])
        pick = np.unique(np.linspace(0, len(xs) - 1, min(per_run, len(xs))).astype(int))
        out.append((mode, xs[pick].copy(), rs[pick].copy(),
                    np.asarray(trace.parameters, float).copy()))
    return tuple(out)


def analyze_run(compiled: CompiledAutomaton, trace: Trace, options: ZenoOptions, *,
                horizon: float | None = None, source: str = "zeno") -> ZenoRun:
    """Classify one run: instant loop, Zeno accumulation, chatter, undecided or none.

    ``horizon`` is the horizon the run was simulated over (default
    ``options.horizon``); ``source`` names the campaign it came from.  Every burst of
    the run is found (:func:`~verify.zeno.accumulation.find_accumulations`, with the
    time resolution of each jump from its state); the earliest reached one is the
    finding, and what the run did after its t_Z is recorded as the run's
    ``continuation`` (numerical, not behaviour of the automaton).
    """
    sim = compiled.automaton.simulation
    instant = instant_loop(trace)
    ended = trace.status != Status.HORIZON
    accs = (find_accumulations([jp.t for jp in trace.jumps], time_rtol=sim.rtol,
                               time_noise=max(TIME_NOISE, 10 * sim.event_tol),
                               event_tol=sim.event_tol, t_end=float(trace.t_final),
                               ended=ended,
                               labels=[jp.transition for jp in trace.jumps],
                               resolution=jump_resolution(compiled, trace))
            if trace.n_jumps else [])
    reached = [a for a in accs if a.outcome == "reached"]
    cut = [a for a in accs if a.outcome == "cut"]
    acc = reached[0] if reached else (cut[0] if cut else None)
    chat = find_chatter(compiled, trace, window=options.window,
                        min_jumps=options.min_jumps)
    reason = ""
    # The earliest reached burst ends the execution: an instant loop at or after its
    # t_Z (the simulator stopping there, or looping in its continuation) is not
    # another finding.
    if instant is not None and not any(_at_accumulation(instant, a)
                                       or instant.t >= a.zeno_time for a in reached):
        kind = "zeno_instant"
    elif reached:
        kind = "zeno"
    elif chat is not None:
        kind = "chatter"
    elif ended:
        kind = "undecided"
        reason = (f"the run stopped with status {trace.status.value} at "
                  f"t={float(trace.t_final):.6g} s, before the horizon, with no "
                  f"accumulation, chatter or instant loop recognised"
                  + (f" (its jumps were contracting toward t_Z = {cut[0].zeno_time:.6g}"
                     f" s)" if cut else ""))
    elif cut:
        kind = "undecided"
        reason = (f"jump times contract geometrically toward t_Z = "
                  f"{cut[0].zeno_time:.6g} s, which the run did not reach (it ended at "
                  f"t={float(trace.t_final):.6g} s)")
    else:
        kind = "none"
    points = _visited_points(compiled, trace, POINTS_PER_RUN) if options.structural else ()
    return ZenoRun(seed=trace.seed, run=trace.index, status=trace.status.value,
                   message=trace.message, jumps=trace.n_jumps,
                   t_final=float(trace.t_final), kind=kind, accumulation=acc,
                   chatter=chat, instant=instant, points=points, reason=reason,
                   accumulations=tuple(accs),
                   horizon=float(options.horizon if horizon is None else horizon),
                   source=source,
                   continuation=(_continuation(trace, reached[0], accs)
                                 if kind == "zeno" else None),
                   burst_transitions=(_burst_transitions(trace, reached[0])
                                      if kind == "zeno" else ()))


def _burst_transitions(trace: Trace, acc: Accumulation) -> tuple[str, ...]:
    """The transitions that jump in a burst, most frequent first (ties by name)."""
    counts: dict[str, int] = {}
    for jp in trace.jumps:
        if acc.t_first <= jp.t <= acc.t_last:
            counts[jp.transition] = counts.get(jp.transition, 0) + 1
    return tuple(sorted(counts, key=lambda n: (-counts[n], n)))


def _continuation(trace: Trace, acc: Accumulation, accs: Sequence[Accumulation]
                  ) -> dict | None:
    """What the run did past the Zeno point of ``acc`` (None when it stopped there).

    No execution of the automaton passes its Zeno point: whatever the simulator did
    after it (a leak through the surface, a second burst, a rest mode, an instant
    loop, an error) is a numerical continuation, reported as such and never as
    behaviour of the system.
    """
    t_final = float(trace.t_final)
    if not t_final > acc.zeno_time + acc.zeno_time_error:
        return None
    times = np.array([jp.t for jp in trace.jumps], float)
    later = [a for a in accs if a is not acc and a.zeno_time > acc.zeno_time]
    return {"t_zeno": acc.zeno_time, "t_final": t_final,
            "jumps": int(np.count_nonzero(times > acc.t_burst_end)),
            "bursts": len(later), "status": trace.status.value}


def _at_accumulation(instant: InstantLoop, acc: Accumulation) -> bool:
    """Whether an instant loop is the numerical end of an accumulation (at t_Z)."""
    slack = max(1e-6 * (1 + abs(acc.zeno_time)), 100 * acc.zeno_time_error)
    return abs(instant.t - acc.zeno_time) <= slack


@dataclass(frozen=True)
class ZenoConsumer:
    """The per-run Zeno analysis as a campaign consumer."""

    options: ZenoOptions
    name: str = "zeno"
    record: str = "steps"

    @property
    def samples(self) -> int:
        return self.options.samples

    def analyze(self, compiled: CompiledAutomaton, trace: Trace) -> ZenoRun:
        return analyze_run(compiled, trace, self.options)

    def keep(self, records) -> int | None:
        return None


def campaign_evidence(compiled: CompiledAutomaton, records: Sequence, runs:
                      Sequence[ZenoRun], options: ZenoOptions, *, horizon: float,
                      source: str, limit: int = EVIDENCE_RUNS) -> list[ZenoRun]:
    """Zeno records of another campaign's runs that ended with a Zeno-like status.

    ``records`` are that campaign's per-run records (anything with ``seed`` and
    ``status``, e.g. :class:`verify.mlf.MLFRun`), simulated over ``horizon``.  Runs
    with a status in :data:`ZENO_LIKE_STATUSES` that the zeno check did not analyse
    itself (same seed and horizon) are simulated again -- the same seed and horizon
    give the same run -- and analysed, at most ``limit`` of them, in seed order.  So
    the zeno verdict of a report never ignores an instant loop or a max_jumps stop
    seen by another check of the same report.
    """
    from ..campaign import simulate_chunk     # noqa: PLC0415 - avoids an import cycle
    seen = {(r.seed, r.horizon) for r in runs}
    picks: list = []
    for rec in records:
        status = getattr(rec, "status", None)
        status = getattr(status, "value", status)
        seed = getattr(rec, "seed", None)
        if status not in ZENO_LIKE_STATUSES or (seed, float(horizon)) in seen \
                or seed in picks:
            continue
        picks.append(seed)
        if len(picks) >= limit:
            break
    if not picks:
        return []
    out = []
    if picks == [None]:
        traces = simulate_chunk(compiled, None, horizon, "steps").traces()
    else:
        seeds = tuple(s for s in picks if s is not None)
        traces = simulate_chunk(compiled, seeds, horizon, "steps").traces()
    for tr in traces:
        out.append(analyze_run(compiled, tr, options, horizon=horizon, source=source))
    return out
