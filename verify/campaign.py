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

**Faults** (docs/checks.md, Long campaigns).  Chunks run in a
:class:`ChunkExecutor` (:class:`LocalPool`: local processes; another executor, e.g.
a Dask cluster's, :class:`verify.cluster.DaskExecutor`, implements the same few
methods).  A worker process that dies
(``kill -9``, the out-of-memory killer) breaks the pool: a new pool is made and the
chunks that were in flight in the broken one are run again, one at a time (so that a
chunk that kills its worker is told apart from the others), and listed in
:attr:`CampaignResult.retried`; runs depend only on their seeds, so the records are
the same.  A chunk whose worker dies :data:`MAX_CHUNK_RETRIES` + 1 times stops the
campaign with :class:`ChunkFailed`.  Completed chunks go to a
:class:`verify.checkpoint.Checkpoint` when one is given, and a campaign resumed from
it simulates only the others.  SIGINT and SIGTERM (:func:`stop_on_signals`, installed
by the command line) stop the workers and raise :class:`CampaignInterrupted` with the
runs done; workers ignore SIGINT (a terminal sends it to the whole process group:
the main process stops them).
"""
from __future__ import annotations

__all__ = ["CHUNK_RUNS", "MAX_CHUNK_RETRIES", "Consumer", "CampaignResult", "Progress",
           "run_campaign", "simulate_chunk", "ChunkTask", "ChunkExecutor", "LocalPool",
           "WorkerLost", "ChunkFailed", "Interrupted", "CampaignInterrupted",
           "stop_on_signals", "signals_blocked", "quiet_worker_signals"]

import bisect
import math
import multiprocessing
import signal
import sys
import threading
import time
from concurrent.futures import ALL_COMPLETED, FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, Protocol, Sequence


from hybrid import CompiledAutomaton, load, compile_automaton, simulate
from hybrid.limits import MAX_SAMPLES
from hybrid.scenario import simulate_scenario

if TYPE_CHECKING:                       # (verify.checkpoint does not import this module)
    from .checkpoint import CampaignLog, Checkpoint

#: Runs per call of the batch simulator (bounds memory: dense output of one chunk).
CHUNK_RUNS = 1000
#: Chunks in flight per worker (look-ahead; small so that early stopping is cheap).
IN_FLIGHT_PER_WORKER = 2
#: Minimum seconds between two redraws of the progress bar.
PROGRESS_INTERVAL = 0.2
#: Times a chunk is run again after its worker process died; one more death stops
#: the campaign (ChunkFailed: an internal error, exit status 4).
MAX_CHUNK_RETRIES = 2
#: Seconds to wait for a killed worker process to be reaped.
KILL_JOIN_SECONDS = 2.0
#: The signals that interrupt a campaign (exit status 128 + the signal: 130, 143).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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
    quiet_worker_signals()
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


# ---------------------------------------------------------------- faults
class WorkerLost(Exception):
    """The process that ran (or was to run) a chunk died: killed, out of memory.

    ``attempts``: the runs of the chunk that this loss ends (1; more when the executor
    already ran the chunk again on its own, as Dask does before giving up on it)."""

    def __init__(self, message: str = "", attempts: int = 1):
        super().__init__(message)
        self.attempts = max(1, int(attempts))


class ChunkFailed(RuntimeError):
    """A chunk whose worker process died more than :data:`MAX_CHUNK_RETRIES` times
    (an internal error: exit status 4 on the command line).

    Attributes: ``seeds`` (first, last) of the chunk (None for the nominal run),
    ``attempts``, ``checks`` (the campaign's consumers), ``checkpoint`` (its path or
    None).
    """

    def __init__(self, seeds: tuple[int, int] | None, attempts: int,
                 checks: Sequence[str], checkpoint: str | None):
        self.seeds, self.attempts = seeds, attempts
        self.checks, self.checkpoint = tuple(checks), checkpoint
        runs = f"seeds {seeds[0]}..{seeds[1]}" if seeds else "the nominal run"
        saved = (f"; the chunks completed are in the checkpoint {checkpoint}"
                 if checkpoint else "")
        super().__init__(
            f"the chunk of runs with {runs} ({'+'.join(self.checks)}) was attempted "
            f"{attempts} times and its worker process died each time (killed by a "
            f"signal, or out of memory?){saved}. Replay one of its runs with `verify "
            f"simulate FILE --seed {seeds[0] if seeds else 0}`, or run the campaign "
            "with --workers 1, in the command's own process")


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM while :func:`stop_on_signals` is in force (``signum``)."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signum)
        self.signum = int(signum)


class CampaignInterrupted(Interrupted):
    """A campaign stopped by SIGINT/SIGTERM (or Ctrl-C): ``done`` of ``total`` runs
    were completed (and, with a checkpoint, saved in ``checkpoint``)."""

    def __init__(self, signum: int, *, checks: Sequence[str], done: int, total: int,
                 checkpoint: str | None):
        super().__init__(signum)
        self.checks, self.done, self.total = tuple(checks), done, total
        self.checkpoint = checkpoint

    def __str__(self) -> str:
        head = (f"interrupted after {self.done} of {self.total} runs of "
                f"{'+'.join(self.checks)}")
        if self.checkpoint:
            return f"{head}; resume with the same command (checkpoint: {self.checkpoint})"
        return (f"{head}; nothing was saved: with --checkpoint FILE an interrupted "
                "campaign resumes where it stopped")


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise :class:`Interrupted` in the main
    thread (a campaign turns it into :class:`CampaignInterrupted` once its workers are
    stopped and its checkpoint written).  After the first signal both are ignored until
    the block ends, so that a second Ctrl-C does not cut the clean-up short.  Outside
    the main thread (where handlers cannot be installed) it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in STOP_SIGNALS}

    def handler(signum, frame):
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)
        raise Interrupted(signum)

    for s in STOP_SIGNALS:
        signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, signal.SIG_DFL if h is None else h)


@contextmanager
def signals_blocked() -> Iterator[None]:
    """SIGINT and SIGTERM blocked in this thread: a process forked within the block
    starts with them blocked (until :func:`quiet_worker_signals`), so it never runs
    the parent's handlers.  Signals that arrive meanwhile are handled at the end."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def quiet_worker_signals() -> None:
    """In a worker process: ignore SIGINT (a terminal's Ctrl-C reaches the whole
    process group; the main process stops the workers), let SIGTERM end it at once,
    and unblock both (see :func:`signals_blocked`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


# ---------------------------------------------------------------- executors
@dataclass(frozen=True)
class ChunkTask:
    """One chunk to simulate and analyse: runs ``start`` (offset in the campaign) to
    ``start + len(seeds) - 1``; ``seeds`` None is the nominal run."""

    start: int
    seeds: tuple[int, ...] | None
    horizon: float
    record: str
    consumers: tuple


class ChunkExecutor(Protocol):
    """Where the chunks of a pooled campaign run (:class:`LocalPool`).

    A handle from :meth:`submit` is waited for with :meth:`wait` and read with
    :meth:`result`, which raises :class:`WorkerLost` when the process running the
    chunk died (so does :meth:`submit` when the executor is already broken).  When
    :attr:`broken` is true every chunk still in flight is lost as well, and
    :meth:`replace` gives fresh workers.  It is used as a context manager: leaving
    the block closes it (killing the workers when the block ends with an exception).

    Optional: ``scheduler`` (the address of the cluster it sends chunks to, named in
    the report's campaign), and ``rerun(handle) -> bool``: whether the executor itself
    ran a completed chunk again after a worker died (executors that reschedule on
    their own, e.g. :class:`verify.cluster.DaskExecutor`); such chunks are listed in
    :attr:`CampaignResult.retried` like the ones the campaign ran again.
    """

    workers: int

    def __enter__(self) -> "ChunkExecutor": ...

    def __exit__(self, kind, exc, tb) -> None: ...

    @property
    def broken(self) -> bool: ...

    def submit(self, task: ChunkTask) -> Any: ...

    def wait(self, handles: Iterable[Any], every: bool = False) -> set: ...

    def result(self, handle: Any) -> list[list[Any]]: ...

    def replace(self) -> None: ...

    def close(self, kill: bool = False) -> None: ...


class LocalPool:
    """Chunks in ``workers`` local processes (a :class:`ProcessPoolExecutor`, made on
    first use and again after a worker died).  Workers are forked and inherit the
    compiled automaton; where ``fork`` is not available they load ``path``."""

    def __init__(self, compiled: CompiledAutomaton, workers: int, path: str | None,
                 overrides: dict[str, float] | None):
        inherit = "fork" in multiprocessing.get_all_start_methods()
        if not inherit and path is None:
            raise ValueError("workers > 1 need the automaton's file path on this platform")
        self.workers, self.inherit = workers, inherit
        self.context = multiprocessing.get_context("fork" if inherit else "spawn")
        self.initargs = (path, tuple(sorted((overrides or {}).items())), inherit)
        if inherit:
            _WORKER["compiled"] = compiled      # children inherit it (no re-load)
        self._pool: ProcessPoolExecutor | None = None
        self._broken = False

    def __enter__(self) -> "LocalPool":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        # After an error or an interrupt, running chunks are of no use: kill them.
        self.close(kill=kind is not None)
        if self.inherit:
            _WORKER.pop("compiled", None)

    @property
    def broken(self) -> bool:
        return self._broken

    def submit(self, task: ChunkTask) -> Any:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers,
                                             mp_context=self.context,
                                             initializer=_worker_init,
                                             initargs=self.initargs)
        try:
            with signals_blocked():            # the workers are forked in here
                return self._pool.submit(_worker_task, task.start, task.seeds,
                                         task.horizon, task.record, task.consumers)
        except BrokenProcessPool as exc:
            self._broken = True
            raise WorkerLost(str(exc)) from None

    def wait(self, handles: Iterable[Any], every: bool = False) -> set:
        done, _ = wait(list(handles), return_when=ALL_COMPLETED if every
                       else FIRST_COMPLETED)
        return done

    def result(self, handle: Any) -> list[list[Any]]:
        try:
            return handle.result()[0]
        except BrokenProcessPool as exc:
            self._broken = True
            raise WorkerLost(str(exc)) from None

    def replace(self) -> None:
        self.close(kill=True)
        self._broken = False

    def close(self, kill: bool = False) -> None:
        """Shut the pool down: wait for the chunks running (none are queued any
        more), or kill the workers at once."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        processes = list((getattr(pool, "_processes", None) or {}).values())
        if not kill:
            try:
                pool.shutdown(wait=True, cancel_futures=True)
                return
            except BaseException:
                # Interrupted while waiting for the last chunks: stop the workers.
                _kill(pool, processes)
                raise
        _kill(pool, processes)


def _kill(pool: ProcessPoolExecutor, processes: list) -> None:
    """Kill a pool's worker processes and reap them."""
    for proc in processes:
        proc.kill()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        proc.join(KILL_JOIN_SECONDS)


# ---------------------------------------------------------------- campaign
@dataclass(frozen=True)
class CampaignResult:
    """Records per consumer (seed order), runs simulated, wall seconds, workers;
    ``retried``: first seeds of the chunks run again after a worker process died."""

    records: tuple[tuple[Any, ...], ...]
    runs: int
    seconds: float
    workers: int
    seed: int | None
    horizon: float
    record: str
    retried: tuple[int, ...] = ()
    #: The executor's ``scheduler`` (a Dask cluster's address), None for local ones.
    scheduler: str | None = None


@dataclass(frozen=True)
class _Skip:
    """A consumer that needs no run of a chunk."""

    inner: Any
    samples: int = 0
    record: str = "jumps"

    def analyze(self, compiled, trace):  # pragma: no cover - never called
        raise AssertionError


def campaign_key(names: Sequence[str], seed: int | None, horizon: float) -> str:
    """A campaign's name in a checkpoint: its checks, first seed and horizon."""
    return f"{'+'.join(names)}|seed={seed}|horizon={float(horizon)!r}"


class _Campaign:
    """One campaign's chunks and records: what the two drivers (in this process,
    :meth:`run_here`; in an executor, :meth:`run_pooled`) share."""

    def __init__(self, consumers: list, *, seed: int | None, total: int, chunk: int,
                 horizon: float, record: str, log: CampaignLog | None, bar: Progress):
        self.consumers, self.seed, self.total, self.chunk = consumers, seed, total, chunk
        self.horizon, self.record, self.log, self.bar = horizon, record, log, bar
        self.starts = range(0, total, chunk)          # lazy: never a list of the chunks
        self.records: list[list[Any]] = [[] for _ in consumers]
        self.active = [True] * len(consumers)
        self.stored: dict[int, list] = dict(log.done) if log is not None else {}
        # Runs whose records exist (stored or simulated now): progress, interrupts.
        self.completed = sum(self.size(s) for s in self.stored)
        self.runs = 0                                  # CampaignResult.runs
        self.retried: set[int] = set()

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.consumers]

    def size(self, start: int) -> int:
        return 1 if self.seed is None else min(self.total, start + self.chunk) - start

    def seeds_of(self, start: int) -> tuple[int, ...] | None:
        if self.seed is None:
            return None
        return tuple(range(self.seed + start, self.seed + start + self.size(start)))

    def task(self, start: int) -> ChunkTask:
        # Consumers that still need runs of this chunk (others get samples=0 there).
        wanted = tuple(c if self.active[k] and c.samples > start else _Skip(c)
                       for k, c in enumerate(self.consumers))
        return ChunkTask(start, self.seeds_of(start), self.horizon, self.record, wanted)

    def finished(self, start: int, parts: list) -> None:
        """A chunk simulated now: saved in the checkpoint, counted."""
        if self.log is not None:
            self.log.add(start, self.seeds_of(start), parts)
        self.completed += self.size(start)
        self.bar.update(self.completed)

    def absorb(self, parts: list) -> None:
        """A chunk's records, in seed order after the previous chunks'."""
        for k, (consumer, part) in enumerate(zip(self.consumers, parts)):
            if not self.active[k]:
                continue
            self.records[k].extend(part)
            keep = consumer.keep(self.records[k]) if hasattr(consumer, "keep") else None
            if keep is not None:
                del self.records[k][keep:]
                self.active[k] = False
            elif len(self.records[k]) >= consumer.samples:
                self.active[k] = False

    # ------------------------------------------------------------ in this process
    def run_here(self, compiled: CompiledAutomaton) -> None:
        for start in self.starts:
            if not any(self.active):
                break
            parts = self.stored.pop(start, None)
            if parts is None:
                t = self.task(start)
                parts, _ = _chunk_task(compiled, start, t.seeds, t.horizon, t.record,
                                       t.consumers)
                self.finished(start, parts)
            self.runs += self.size(start)
            self.absorb(parts)

    # ------------------------------------------------------------ in an executor
    def run_pooled(self, executor: ChunkExecutor) -> None:
        """Keep ``workers * IN_FLIGHT_PER_WORKER`` chunks in flight, absorb them in
        seed order; chunks lost with a broken pool are run again one at a time."""
        pending: dict[Any, int] = {}
        results: dict[int, list] = {}
        failures: dict[int, int] = {}
        unresolved: list[int] = []      # lost chunks not yet run again successfully
        requeued: list[int] = []        # refused by a broken executor (not attempted)
        saved = frozenset(self.stored)      # (self.stored empties as it is absorbed)
        upcoming = (s for s in self.starts if s not in saved)
        limit = max(1, executor.workers * IN_FLIGHT_PER_WORKER)
        head = 0                         # index into starts of the next chunk to absorb
        while True:
            head = self._absorb_ready(head, results)
            if head >= len(self.starts) or not any(self.active):
                break
            self._fill(executor, pending, unresolved, requeued, upcoming, limit)
            if not pending and not executor.broken:
                raise AssertionError("campaign: no chunk in flight and none to absorb")
            lost = self._collect(executor, executor.wait(pending), pending, results,
                                 unresolved)
            if executor.broken:
                # Every chunk still in flight went down with the pool.
                lost += self._collect(executor, executor.wait(pending, every=True),
                                      pending, results, unresolved)
                executor.replace()
            for start in dict.fromkeys(lost):
                failures[start] = failures.get(start, 0) + lost.count(start)
                if failures[start] > MAX_CHUNK_RETRIES:
                    seeds = self.seeds_of(start)
                    raise ChunkFailed(None if seeds is None else (seeds[0], seeds[-1]),
                                      failures[start], self.names,
                                      None if self.log is None else self.log.path)
                self.retried.add(start)
                if start not in unresolved:
                    bisect.insort(unresolved, start)

    def _absorb_ready(self, head: int, results: dict[int, list]) -> int:
        while head < len(self.starts) and any(self.active):
            start = self.starts[head]
            if start in self.stored:
                parts = self.stored.pop(start)
                self.runs += self.size(start)     # simulated by an earlier run
            elif start in results:
                parts = results.pop(start)
            else:
                break
            self.absorb(parts)
            head += 1
        return head

    def _fill(self, executor: ChunkExecutor, pending: dict, unresolved: list[int],
              requeued: list[int], upcoming: Iterator[int], limit: int) -> None:
        """Submit chunks: a lost one alone (nothing else in flight, so that a second
        death is its own), else up to ``limit`` in flight."""
        while True:
            if unresolved:
                if pending:
                    return
                start = unresolved.pop(0)
                retry = True
            elif len(pending) >= limit:
                return
            else:
                start = requeued.pop(0) if requeued else next(upcoming, None)
                retry = False
                if start is None:
                    return
            try:
                pending[executor.submit(self.task(start))] = start
            except WorkerLost:
                # Never in flight, so no attempt was lost: run it in the new pool.
                if retry:
                    bisect.insort(unresolved, start)
                else:
                    requeued.insert(0, start)
                return

    def _collect(self, executor: ChunkExecutor, done: Iterable[Any], pending: dict,
                 results: dict[int, list], unresolved: list[int]) -> list[int]:
        """Results of finished handles; the chunks lost with their worker."""
        lost = []
        for handle in done:
            start = pending.pop(handle)
            try:
                parts = executor.result(handle)
            except WorkerLost as exc:
                lost.extend([start] * exc.attempts)     # once per attempt lost
                continue
            rerun = getattr(executor, "rerun", None)
            if rerun is not None and rerun(handle):
                self.retried.add(start)           # the executor ran it again itself
            results[start] = parts
            self.finished(start, parts)
            self.runs += self.size(start)
        return lost


def run_campaign(compiled: CompiledAutomaton, consumers: Sequence[Consumer], *,
                 seed: int | None, horizon: float, workers: int = 1,
                 chunk: int = CHUNK_RUNS, path: str | None = None,
                 overrides: dict[str, float] | None = None,
                 progress: bool | None = None, label: str = "verify check",
                 checkpoint: Checkpoint | None = None,
                 executor: Callable[..., ChunkExecutor] | None = None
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
        Draw a progress bar on stderr (None: only when stderr is a terminal); unless
        False, a resumed campaign also says so on stderr.
    label : str
        The progress bar's label.
    checkpoint : verify.checkpoint.Checkpoint, optional
        Completed chunks are saved there; the chunks it already has are not simulated
        again (and its chunk size is used).
    executor : callable, optional
        ``executor(compiled, workers, path, overrides)`` gives the
        :class:`ChunkExecutor` of a pooled campaign (default :class:`LocalPool`, with
        ``workers > 1``); when given, every campaign with runs uses it, even with one
        worker (``workers`` is then the executor's: the look-ahead of chunks).

    Returns
    -------
    CampaignResult

    Raises
    ------
    CampaignInterrupted
        On SIGINT/SIGTERM (with :func:`stop_on_signals`) or Ctrl-C, once the workers
        are stopped and the checkpoint written.
    ChunkFailed
        A chunk's worker process died more than :data:`MAX_CHUNK_RETRIES` times.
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
    names = [c.name for c in consumers]
    log = None
    if checkpoint is not None and total:
        log = checkpoint.campaign(campaign_key(names, seed, horizon), checks=names,
                                  seed=seed, horizon=horizon, runs=total, chunk=chunk)
        chunk = log.chunk                  # a resumed campaign keeps its chunks
    bar = Progress(total, label, progress)
    state = _Campaign(consumers, seed=seed, total=total, chunk=chunk, horizon=horizon,
                      record=record, log=log, bar=bar)
    if state.stored:
        bar.update(state.completed)
        if progress is not False:
            print(f"{label}: resuming from the checkpoint {log.path}: "
                  f"{state.completed} of {total} runs already done", file=sys.stderr)
    use_pool = len(state.starts) > 0 if executor is not None else \
        workers > 1 and len(state.starts) > 1
    scheduler = None
    try:
        if not use_pool:
            state.run_here(compiled)
        else:
            make = executor or LocalPool
            with make(compiled, workers, path, overrides) as pool:
                scheduler = getattr(pool, "scheduler", None)
                state.run_pooled(pool)
    except KeyboardInterrupt as exc:
        raise CampaignInterrupted(getattr(exc, "signum", signal.SIGINT), checks=names,
                                  done=state.completed, total=total,
                                  checkpoint=None if log is None else log.path) from None
    finally:
        bar.close()
        if log is not None:
            log.owner.flush()
    return CampaignResult(records=tuple(tuple(r) for r in state.records),
                          runs=state.runs, seconds=time.perf_counter() - t_start,
                          workers=workers if use_pool else 1, seed=seed,
                          horizon=horizon, record=record,
                          retried=tuple(state.seeds_of(s)[0] if seed is not None else s
                                        for s in sorted(state.retried)),
                          scheduler=scheduler)
