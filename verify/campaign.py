"""Monte-Carlo campaigns: chunks of runs on the batch simulator, local workers.

A campaign simulates runs ``seed, seed + 1, ..., seed + samples - 1`` of the file's
``scenario`` (run ``s`` draws from ``numpy.random.default_rng(s)``, see
:mod:`hybrid.scenario`; ``verify simulate FILE --seed s`` replays it), in chunks of
:data:`CHUNK_RUNS` runs, each chunk one call of the batch simulator.  After a chunk is
simulated, every *consumer* (an analyzer's per-run check, e.g. the MLF condition)
turns each run's trace into a small picklable record and the traces are dropped, so
memory is bounded by one chunk whatever the number of runs.

Runs are independent of the chunk they are simulated in (the batch simulator keeps
per-run steps), and records are merged in seed order, so results do not depend on
the chunk size or on ``workers``.  A consumer may stop early (sequential testing):
it sees its records in seed order after each chunk and says how many to keep.

Seeds are streamed: chunk starts come from a ``range`` and each chunk's seeds are
made when it is submitted, so a campaign's memory does not grow with ``samples``
(which is at most :data:`hybrid.limits.MAX_SAMPLES`).

"""
from __future__ import annotations

__all__ = ["CHUNK_RUNS", "Consumer", "CampaignResult", "Progress",
           "run_campaign", "simulate_chunk"]

import math
import multiprocessing
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, replace
from typing import Any, Protocol, Sequence


from hybrid import CompiledAutomaton, load, compile_automaton, simulate
from hybrid.limits import MAX_SAMPLES
from hybrid.scenario import simulate_scenario

#: Runs per call of the batch simulator (bounds memory: dense output of one chunk).
CHUNK_RUNS = 1000
#: Chunks in flight per worker (look-ahead; small so that early stopping is cheap).
IN_FLIGHT_PER_WORKER = 2
#: Minimum seconds between two redraws of the progress bar.
PROGRESS_INTERVAL = 0.2


class Consumer(Protocol):
    """A per-run analysis of a campaign (picklable: it is sent to the workers).

    ``samples`` runs (the first of the campaign) are analysed; ``record`` is the
    simulator's record level the analysis needs ("dense", "steps" or "jumps").
    """

    name: str
    samples: int
    record: str

    def analyze(self, compiled: CompiledAutomaton, trace) -> Any: ...

    # Optional: ``analyze_batch(compiled, result, offset, count) -> list`` gives the
    # records of the first ``count`` runs of a chunk at once, the same as ``analyze``
    # on each run's trace; the campaign uses it when a consumer has it.

    def keep(self, records: Sequence[Any]) -> int | None:
        """None to go on; else the number of records (in seed order) to keep and stop."""


_RECORD_ORDER = {"jumps": 0, "steps": 1, "dense": 2}


def simulate_chunk(compiled: CompiledAutomaton, seeds: Sequence[int] | None,
                   horizon: float, record: str):
    """Simulate one chunk: the scenario runs of ``seeds``, or the nominal run (None).

    Returns the :class:`hybrid.BatchResult` (as :func:`hybrid.simulate_scenario`).
    """
    if seeds is None:
        return simulate(compiled, horizon=horizon, record=record)
    return simulate_scenario(compiled, seeds, horizon=horizon, record=record)


# ---------------------------------------------------------------- chunks
def _chunk_task(compiled: CompiledAutomaton, offset: int, seeds: tuple[int, ...] | None,
                horizon: float, record: str, consumers: Sequence[Consumer]
                ) -> tuple[list[list[Any]], float]:
    """Simulate one chunk and apply each consumer to the runs it needs."""
    t0 = time.perf_counter()
    result = simulate_chunk(compiled, seeds, horizon, record)
    out: list[list[Any]] = []
    for consumer in consumers:
        need = max(0, min(len(result), consumer.samples - offset))
        batch = getattr(consumer, "analyze_batch", None)
        if batch is not None:
            # A consumer that works on the whole chunk at once skips the traces.
            out.append(batch(compiled, result, offset, need) if need else [])
            continue
        # Index runs in the whole campaign, not in the chunk.
        out.append([consumer.analyze(compiled, replace(result.trace(i), index=offset + i))
                    for i in range(need)])
    return out, time.perf_counter() - t0


_WORKER: dict[str, Any] = {}


def _worker_init(path: str | None, overrides: tuple, inherit: bool) -> None:
    if inherit and "compiled" in _WORKER:
        return
    automaton = load(path, overrides=dict(overrides) or None)
    _WORKER["compiled"] = compile_automaton(automaton)


def _worker_task(offset, seeds, horizon, record, consumers):
    return _chunk_task(_WORKER["compiled"], offset, seeds, horizon, record, consumers)


# ---------------------------------------------------------------- progress
class Progress:
    """A progress bar on stderr: silent unless stderr is a terminal and not quiet."""

    def __init__(self, total: int, label: str, enabled: bool | None = None,
                 stream=None):
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled and total > 0
        self.total, self.label = total, label
        self.start = time.perf_counter()
        self.last = 0.0
        self.done = 0

    def update(self, done: int) -> None:
        self.done = done
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last < PROGRESS_INTERVAL and done < self.total:
            return
        self.last = now
        width = 30
        fill = int(width * done / self.total)
        elapsed = now - self.start
        rate = done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else math.inf
        eta_text = f", {eta:.0f} s left" if math.isfinite(eta) and done < self.total else ""
        self.stream.write(f"\r{self.label} [{'#' * fill}{'.' * (width - fill)}] "
                          f"{done}/{self.total} runs, {elapsed:.1f} s{eta_text}  ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\r" + " " * 78 + "\r")
            self.stream.flush()


# ---------------------------------------------------------------- campaign
@dataclass(frozen=True)
class CampaignResult:
    """Records per consumer (seed order), runs simulated, wall seconds, workers."""

    records: tuple[tuple[Any, ...], ...]
    runs: int
    seconds: float
    workers: int
    seed: int | None
    horizon: float
    record: str


def run_campaign(compiled: CompiledAutomaton, consumers: Sequence[Consumer], *,
                 seed: int | None, horizon: float, workers: int = 1,
                 chunk: int = CHUNK_RUNS, path: str | None = None,
                 overrides: dict[str, float] | None = None,
                 progress: bool | None = None, label: str = "verify check"
                 ) -> CampaignResult:
    """Simulate the runs the consumers need and collect their per-run records.

    Parameters
    ----------
    compiled : CompiledAutomaton
    consumers : sequence of Consumer
        Each analyses the first ``consumer.samples`` runs (or fewer if it stops).
    seed : int or None
        First run seed; None: the single nominal run (files without a scenario).
    horizon : float
        Simulated time per run [s].
    workers : int
        Local processes (1: in this process).  The result does not depend on it.
    chunk : int
        Runs per simulator call.
    path, overrides : str, dict
        The file and ``--set`` values, for workers that cannot inherit the compiled
        automaton (platforms without ``fork``).
    progress : bool or None
        Draw a progress bar on stderr (None: only when stderr is a terminal).

    Returns
    -------
    CampaignResult
    """
    t_start = time.perf_counter()
    consumers = list(consumers)
    total = 1 if seed is None else max((c.samples for c in consumers), default=0)
    if total > MAX_SAMPLES:
        raise ValueError(f"samples={total}: at most {MAX_SAMPLES} runs per campaign "
                         "(hybrid.limits.MAX_SAMPLES)")
    record = max((c.record for c in consumers), key=_RECORD_ORDER.__getitem__,
                 default="jumps")
    chunk = max(1, int(chunk))
    if workers > 1 and total:
        # Every worker gets work even when the campaign is a single chunk's worth.
        chunk = min(chunk, math.ceil(total / workers))
    starts = range(0, total, chunk)          # lazy: never a list of the chunks
    records: list[list[Any]] = [[] for _ in consumers]
    active = [True] * len(consumers)
    bar = Progress(total, label, progress)

    def seeds_of(start):
        if seed is None:
            return None
        return tuple(range(seed + start, seed + min(total, start + chunk)))

    def absorb(start, parts) -> None:
        for k, (consumer, part) in enumerate(zip(consumers, parts)):
            if not active[k]:
                continue
            records[k].extend(part)
            keep = consumer.keep(records[k]) if hasattr(consumer, "keep") else None
            if keep is not None:
                del records[k][keep:]
                active[k] = False
            elif len(records[k]) >= consumer.samples:
                active[k] = False

    def wanted(start) -> list[Consumer]:
        # Consumers that still need runs of this chunk (others get samples=0 there).
        return [c if active[k] and c.samples > start else _Skip(c)
                for k, c in enumerate(consumers)]

    done_runs = 0
    use_pool = workers > 1 and len(starts) > 1
    try:
        if not use_pool:
            for start in starts:
                if not any(active):
                    break
                parts, _ = _chunk_task(compiled, start, seeds_of(start), horizon, record,
                                       wanted(start))
                done_runs += len(seeds_of(start) or (0,))
                absorb(start, parts)
                bar.update(done_runs)
        else:
            done_runs = _pooled(compiled, starts, seeds_of, horizon, record, wanted,
                                absorb, active, workers, path, overrides, bar)
    finally:
        bar.close()
    return CampaignResult(records=tuple(tuple(r) for r in records), runs=done_runs,
                          seconds=time.perf_counter() - t_start,
                          workers=workers if use_pool else 1, seed=seed,
                          horizon=horizon, record=record)


@dataclass(frozen=True)
class _Skip:
    """A consumer that needs no run of a chunk."""

    inner: Any
    samples: int = 0
    record: str = "jumps"

    def analyze(self, compiled, trace):  # pragma: no cover - never called
        raise AssertionError


def _pooled(compiled, starts, seeds_of, horizon, record, wanted, absorb, active,
            workers, path, overrides, bar) -> int:
    methods = multiprocessing.get_all_start_methods()
    inherit = "fork" in methods
    if not inherit and path is None:
        raise ValueError("workers > 1 need the automaton's file path on this platform")
    ctx = multiprocessing.get_context("fork" if inherit else "spawn")
    if inherit:
        _WORKER["compiled"] = compiled      # children inherit it (no re-load)
    done_runs = 0
    results: dict[int, list] = {}
    pending = {}
    queue = iter(starts)    # chunk starts, made one by one as chunks are submitted
    next_start = 0          # index into starts of the next chunk to absorb
    submitted = 0
    limit = max(1, workers * IN_FLIGHT_PER_WORKER)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                             initializer=_worker_init,
                             initargs=(path, tuple(sorted((overrides or {}).items())),
                                       inherit)) as pool:
        while next_start < len(starts) and any(active):
            while submitted < len(starts) and len(pending) < limit:
                start = next(queue)
                submitted += 1
                fut = pool.submit(_worker_task, start, seeds_of(start), horizon, record,
                                  wanted(start))
                pending[fut] = start
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                start = pending.pop(fut)
                results[start] = fut.result()[0]
                done_runs += len(seeds_of(start) or (0,))
                bar.update(done_runs)
            while next_start < len(starts) and starts[next_start] in results:
                absorb(starts[next_start], results.pop(starts[next_start]))
                next_start += 1
        for fut in pending:
            fut.cancel()
    if inherit:
        _WORKER.pop("compiled", None)
    return done_runs
