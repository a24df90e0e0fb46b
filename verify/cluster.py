"""Monte-Carlo campaigns on a Dask cluster: ``verify check FILE --scheduler ADDRESS``.

``--scheduler tcp://HOST:PORT`` (or ``tls://HOST:PORT``, the address ``dask
scheduler`` prints) sends the chunks of every campaign of ``verify check`` to the
workers of that Dask cluster instead of local processes; ``--scheduler local`` starts
a :class:`distributed.LocalCluster` of ``--workers`` processes for the command.  The
cluster is one more :class:`verify.campaign.ChunkExecutor` (:class:`DaskExecutor`):
runs depend only on their seeds and records are merged in seed order, so the report
is the one of a local run (its wall-clock fields aside), with the scheduler's address
in each campaign (``scheduler`` in the JSON).  ``dask.distributed`` is imported only
here and only when a scheduler is given (the ``dask`` extra: ``pip install
'hybrid-verify[dask]'``); without it ``--scheduler`` is refused with exit status 2.

How a session goes (:class:`DaskSession`, one per ``verify check``):

* It connects within :data:`CONNECT_TIMEOUT` seconds (else exit status 2 naming the
  address) and waits up to :data:`WORKERS_TIMEOUT` seconds for a first worker.  The
  look-ahead of the campaign is the cluster's worker threads at that moment (at most
  :data:`verify.campaign.IN_FLIGHT_PER_WORKER` chunks in flight per thread), and
  chunks are submitted lazily as others complete: memory stays bounded whatever the
  number of runs (each result is fetched, absorbed and released at once).
* The automaton is sent once per worker, not per chunk: a worker plugin
  (:class:`AutomatonPlugin`) carries the automaton, pickled, keyed by its sha256; its
  ``setup`` runs on every worker of the cluster, the ones that join later included (a
  worker restarted after a crash), and the worker compiles it on its first chunk
  (:func:`compiled_on_worker`, a small per-process cache).
* A worker that dies: Dask runs its chunks again on other workers by itself
  (:data:`TASK_RETRIES` more attempts, too, for a chunk that raises); the chunks it
  re-ran are read from the scheduler (the tasks' ``suspicious`` count) and listed in
  the campaign's ``retried_chunks`` as on the local path.  A chunk Dask gives up on
  (``KilledWorker``: more deaths than the scheduler's ``allowed-failures``) stops the
  campaign with :class:`verify.campaign.ChunkFailed` (exit status 4).
* Interrupts (SIGINT, SIGTERM): the chunks in flight are cancelled, the session's
  client disconnects and the cluster is left running (a ``local`` one is closed).  A
  lost connection to the scheduler is :class:`ClusterLost` (exit status 4; with
  ``--checkpoint FILE`` the same command resumes, locally or on any cluster: the
  scheduler is not part of a checkpoint's identity).
"""
from __future__ import annotations

__all__ = ["SCHEDULER_LOCAL", "SCHEMES", "CONNECT_TIMEOUT", "WORKERS_TIMEOUT",
           "CLOSE_TIMEOUT", "TASK_RETRIES", "INSTALL_HINT", "ClusterLost",
           "parse_scheduler", "DaskSession", "DaskExecutor", "install_payload",
           "compiled_on_worker", "run_chunk_on_worker"]
# (``AutomatonPlugin`` too, made on first use: not in __all__, so that ``import *``
# does not import dask.)

import asyncio
import concurrent.futures
import hashlib
import itertools
import logging
import pickle
import re
import threading
import uuid
from collections import OrderedDict
from contextlib import suppress
from typing import Any, Iterable

from hybrid import CompiledAutomaton, HybridAutomaton, compile_automaton

from . import campaign as _campaign
from .campaign import MAX_CHUNK_RETRIES, ChunkTask, WorkerLost
from .usage import InvalidArgument

#: ``--scheduler local``: a LocalCluster of ``--workers`` processes for the command.
SCHEDULER_LOCAL = "local"
#: Address schemes accepted (Dask's TCP transport, plain or TLS).
SCHEMES = ("tcp", "tls")
#: Seconds to reach the scheduler before ``--scheduler`` is refused (exit status 2).
CONNECT_TIMEOUT = 10.0
#: Seconds to wait for a first worker when the scheduler has none.
WORKERS_TIMEOUT = 60.0
#: Seconds given to the client (and a ``local`` cluster) to close.
CLOSE_TIMEOUT = 5.0
#: Dask's ``retries=`` of a chunk (attempts after an exception in the chunk).
TASK_RETRIES = MAX_CHUNK_RETRIES
#: The message when dask.distributed cannot be imported.
INSTALL_HINT = "install the dask extra: pip install 'hybrid-verify[dask]'"
#: Prefixes of the Dask keys of chunks and of the automaton plugins.
CHUNK_KEY_PREFIX = "hybrid-verify-chunk"
PLUGIN_NAME_PREFIX = "hybrid-verify-automaton"
#: Automata kept per worker process: pickled (from plugins) and compiled.
PAYLOAD_CACHE = 16
COMPILED_CACHE = 4
#: The HTTP server (dashboard) of a ``local`` cluster: any free port, never a clash.
LOCAL_DASHBOARD = ":0"
#: Level of the ``distributed`` loggers in this process during a session the command
#: opened (Dask logs a lost connection with its traceback; the command says it once).
CLIENT_LOG_LEVEL = logging.CRITICAL
#: An example of an address, for the messages.
EXAMPLE_ADDRESS = "tcp://127.0.0.1:8786"

#: What a lost connection to the scheduler raises in the client (futures cancelled
#: with "scheduler-connection-lost", closed comms, a closed client's loop).
_CONNECTION_ERRORS = (OSError, RuntimeError, asyncio.CancelledError,
                      concurrent.futures.CancelledError)

_ADDRESS = re.compile(
    r"(?P<scheme>[A-Za-z]+)://(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9]"
    r"(?:[A-Za-z0-9.-]*[A-Za-z0-9])?):(?P<port>[0-9]{1,5})")


class ClusterLost(RuntimeError):
    """The connection to the Dask scheduler was lost during a campaign (exit status 4
    on the command line; ``--checkpoint FILE`` resumes)."""


# ------------------------------------------------------------------ the address
def _is_client(value: Any) -> bool:
    """Whether ``value`` is a :class:`distributed.Client` (without importing dask)."""
    return any(t.__name__ == "Client" and t.__module__.startswith("distributed")
               for t in type(value).__mro__)


def parse_scheduler(value: Any) -> Any:
    """``scheduler`` of :func:`verify.check` (``--scheduler``) validated: None, the
    text :data:`SCHEDULER_LOCAL`, an address ``tcp://HOST:PORT`` / ``tls://HOST:PORT``
    (scheme lower-cased), or a :class:`distributed.Client` (Python only; used as it
    is and left open).

    Raises
    ------
    verify.usage.InvalidArgument
        Anything else, naming the value and what is expected.
    """
    if value is None or _is_client(value):
        return value
    if not isinstance(value, str):
        raise InvalidArgument("scheduler", value, "expected the address of a Dask "
                              "scheduler (a text), 'local' or a distributed.Client, got "
                              f"{type(value).__name__}", example=EXAMPLE_ADDRESS)
    text = value.strip()
    if text.lower() == SCHEDULER_LOCAL:
        return SCHEDULER_LOCAL
    match = _ADDRESS.fullmatch(text)
    if match is None or match["scheme"].lower() not in SCHEMES:
        raise InvalidArgument("scheduler", value, "expected the address of a Dask "
                              "scheduler, tcp://HOST:PORT or tls://HOST:PORT (the "
                              "address `dask scheduler` prints), or 'local' (a local "
                              "Dask cluster of --workers processes)",
                              example=EXAMPLE_ADDRESS)
    if not 1 <= int(match["port"]) <= 65535:
        raise InvalidArgument("scheduler", value, f"port {match['port']}: expected a "
                              "port from 1 to 65535", example=EXAMPLE_ADDRESS)
    return f"{match['scheme'].lower()}://{match['host']}:{int(match['port'])}"


def _shown(scheduler: Any) -> str:
    """The scheduler as the messages show it."""
    if _is_client(scheduler):
        return str(getattr(getattr(scheduler, "scheduler", None), "address", scheduler))
    return str(scheduler)


def _distributed(scheduler: Any):
    """The ``distributed`` package, or :class:`InvalidArgument` (exit status 2) with
    :data:`INSTALL_HINT` when it is not installed."""
    try:
        import distributed  # noqa: PLC0415 - the optional dask extra, on use only
    except ImportError:
        raise InvalidArgument("scheduler", _shown(scheduler), INSTALL_HINT) from None
    return distributed


# ------------------------------------------------------------------ worker side
_PAYLOADS: "OrderedDict[str, bytes]" = OrderedDict()
_COMPILED: "OrderedDict[str, CompiledAutomaton]" = OrderedDict()
_WORKER_LOCK = threading.Lock()


def _remember(cache: OrderedDict, key: str, value: Any, size: int) -> None:
    """Put ``value`` in a small LRU cache (most recent last)."""
    cache[key] = value
    cache.move_to_end(key)
    while len(cache) > size:
        cache.popitem(last=False)


def install_payload(key: str, payload: bytes) -> None:
    """In a worker process: keep the pickled automaton ``key`` (its plugin's setup)."""
    with _WORKER_LOCK:
        _remember(_PAYLOADS, key, payload, PAYLOAD_CACHE)


def compiled_on_worker(key: str) -> CompiledAutomaton:
    """In a worker process: the compiled automaton of ``key`` (compiled on first use,
    then cached; the threads of a worker share it)."""
    with _WORKER_LOCK:
        compiled = _COMPILED.get(key)
        if compiled is None:
            payload = _PAYLOADS.get(key)
            if payload is None:
                raise RuntimeError(f"the automaton {key[:12]}... was not sent to this "
                                   "Dask worker (its worker plugin did not run here)")
            compiled = compile_automaton(pickle.loads(payload))
        _remember(_COMPILED, key, compiled, COMPILED_CACHE)
        return compiled


def run_chunk_on_worker(key: str, start: int, seeds: tuple[int, ...] | None,
                        horizon: float, record: str, consumers: tuple) -> list[list[Any]]:
    """The Dask task of one chunk: its records, one list per consumer (as
    :class:`verify.campaign.LocalPool`'s workers compute them)."""
    parts, _ = _campaign._chunk_task(compiled_on_worker(key), start, seeds, horizon,
                                     record, consumers)
    return parts


_PLUGIN_CLASS: type | None = None


def _plugin_class() -> type:
    """:class:`AutomatonPlugin`, made on first use: it derives from
    ``distributed.WorkerPlugin``, which is imported only then.  It is a module
    attribute (module ``__getattr__``), so the plugin pickles by reference."""
    global _PLUGIN_CLASS
    if _PLUGIN_CLASS is None:
        from distributed.diagnostics.plugin import WorkerPlugin  # noqa: PLC0415

        class AutomatonPlugin(WorkerPlugin):
            """Gives every worker of the cluster, present and future, the pickled
            automaton ``payload`` under ``key`` (its sha256)."""

            def __init__(self, key: str, payload: bytes):
                self.key, self.payload = key, payload

            def setup(self, worker) -> None:
                install_payload(self.key, self.payload)

        AutomatonPlugin.__module__ = __name__
        AutomatonPlugin.__qualname__ = "AutomatonPlugin"
        _PLUGIN_CLASS = AutomatonPlugin
    return _PLUGIN_CLASS


def __getattr__(name: str) -> Any:
    if name == "AutomatonPlugin":
        return _plugin_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Times the workers running each task died (on the scheduler, ``run_on_scheduler``).
#: A lambda, so that it is pickled by value: the scheduler needs no hybrid-verify.
_SUSPICIOUS = (lambda keys, dask_scheduler=None: {   # noqa: E731
    k: dask_scheduler.tasks[k].suspicious for k in keys if k in dask_scheduler.tasks})


# ------------------------------------------------------------------ client side
class DaskSession:
    """The connection of one ``verify check`` to a Dask cluster.

    Parameters
    ----------
    scheduler : str or distributed.Client
        An address (:func:`parse_scheduler`), :data:`SCHEDULER_LOCAL`, or a client
        (used as it is, not closed).
    workers : int
        Processes of a ``local`` cluster (else unused).
    automaton : HybridAutomaton
        What the campaigns simulate (sent to the workers once, pickled).

    Attributes: ``address`` (the scheduler's), ``workers`` (worker threads of the
    cluster when the session started), ``key`` (the automaton's sha256).

    Raises
    ------
    verify.usage.InvalidArgument
        dask.distributed is not installed, the scheduler cannot be reached within
        :data:`CONNECT_TIMEOUT` s, or it has no worker within
        :data:`WORKERS_TIMEOUT` s (exit status 2).
    """

    def __init__(self, scheduler: Any, workers: int, automaton: HybridAutomaton):
        self.distributed = _distributed(scheduler)
        self.cluster = None
        self.owns_client = not _is_client(scheduler)
        self.client = scheduler if not self.owns_client else None
        self.plugin_name: str | None = None
        self._muted: list[tuple[logging.Handler, int]] = []
        if self.owns_client:
            self._mute_dask_logs()
        try:
            if self.client is None:
                self.client = self._connect(scheduler, workers)
            self.address = str(self.client.scheduler.address)
            try:
                self.workers = self._threads(scheduler)
                self.key = self._ship(automaton)
            except OSError as exc:          # distributed's CommClosedError, ...
                raise ClusterLost(f"lost the connection to the Dask scheduler "
                                  f"{self.address} ({type(exc).__name__}: {exc})"
                                  ) from None
        except BaseException:
            self.close()
            raise

    def _connect(self, scheduler: str, workers: int):
        """A client of the scheduler at ``scheduler`` (or of a new local cluster)."""
        dd = self.distributed
        if scheduler == SCHEDULER_LOCAL:
            self.cluster = dd.LocalCluster(n_workers=workers, threads_per_worker=1,
                                           processes=True,
                                           dashboard_address=LOCAL_DASHBOARD)
            return dd.Client(self.cluster, set_as_default=False)
        try:
            return dd.Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, asyncio.TimeoutError) as exc:
            raise InvalidArgument("scheduler", scheduler, "no Dask scheduler answered "
                                  f"there within {CONNECT_TIMEOUT:g} s ({exc}); start "
                                  "one with `dask scheduler` and give the address it "
                                  "prints, or check the host, port and firewall"
                                  ) from None

    def _threads(self, scheduler: Any) -> int:
        """Worker threads of the cluster (waiting for a first worker if need be)."""
        threads = sum(self.client.nthreads().values())
        if threads:
            return threads
        try:
            self.client.wait_for_workers(1, timeout=WORKERS_TIMEOUT)
        except (OSError, TimeoutError, asyncio.TimeoutError):
            raise InvalidArgument("scheduler", _shown(scheduler), f"the Dask scheduler "
                                  f"has no worker (waited {WORKERS_TIMEOUT:g} s); start "
                                  f"some with `dask worker {self.address}`") from None
        return max(1, sum(self.client.nthreads().values()))

    def _ship(self, automaton: HybridAutomaton) -> str:
        """Register the plugin that gives every worker the automaton; its key."""
        import cloudpickle  # noqa: PLC0415 - a dependency of distributed
        payload = cloudpickle.dumps(automaton)
        key = hashlib.sha256(payload).hexdigest()
        name = f"{PLUGIN_NAME_PREFIX}-{key[:16]}-{uuid.uuid4().hex[:8]}"
        self.client.register_plugin(_plugin_class()(key, payload), name=name)
        self.plugin_name = name
        return key

    def executor(self, compiled: CompiledAutomaton, workers: int, path: str | None,
                 overrides: dict[str, float] | None) -> "DaskExecutor":
        """The ``executor`` factory of :func:`verify.campaign.run_campaign`."""
        return DaskExecutor(self)

    def close(self) -> None:
        """Unregister the plugin, disconnect (a given client stays open) and close a
        ``local`` cluster; a remote cluster is left running.  Best effort."""
        if self.client is not None and self.plugin_name is not None:
            with suppress(Exception):
                self.client.unregister_worker_plugin(self.plugin_name)
            self.plugin_name = None
        if self.owns_client and self.client is not None:
            with suppress(Exception):
                self.client.close(timeout=CLOSE_TIMEOUT)
            self.client = None
        if self.cluster is not None:
            with suppress(Exception):
                self.cluster.close(timeout=CLOSE_TIMEOUT)
            self.cluster = None
        for handler, level in self._muted:
            handler.setLevel(level)
        self._muted = []

    def _mute_dask_logs(self) -> None:
        """Raise the handlers of the ``distributed`` logger (Dask's own, on stderr) to
        :data:`CLIENT_LOG_LEVEL` until :meth:`close`."""
        for handler in logging.getLogger("distributed").handlers:
            self._muted.append((handler, handler.level))
            handler.setLevel(max(handler.level, CLIENT_LOG_LEVEL))

    def __enter__(self) -> "DaskSession":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close()


class DaskExecutor:
    """The :class:`verify.campaign.ChunkExecutor` of a :class:`DaskSession`: one Dask
    task per chunk (:func:`run_chunk_on_worker`), never broken (Dask replaces its
    workers and reschedules their chunks itself)."""

    def __init__(self, session: DaskSession):
        self.session, self.client = session, session.client
        self.workers, self.scheduler = session.workers, session.address
        self._token = uuid.uuid4().hex[:12]
        self._numbers = itertools.count()
        self._futures: set = set()
        self._deaths: dict[str, int] = {}
        self._observe = True

    def __enter__(self) -> "DaskExecutor":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        self.close(kill=kind is not None)

    @property
    def broken(self) -> bool:
        return False

    def submit(self, task: ChunkTask) -> Any:
        key = f"{CHUNK_KEY_PREFIX}-{self._token}-{task.start}-{next(self._numbers)}"
        try:
            future = self.client.submit(
                run_chunk_on_worker, self.session.key, task.start, task.seeds,
                task.horizon, task.record, task.consumers, key=key, pure=False,
                retries=TASK_RETRIES)
        except _CONNECTION_ERRORS as exc:
            raise self._lost(exc) from None
        self._futures.add(future)
        return future

    def wait(self, handles: Iterable[Any], every: bool = False) -> set:
        try:
            with self.client.as_current():     # distributed.wait uses that client
                done, _ = self.distributed.wait(
                    list(handles), return_when="ALL_COMPLETED" if every
                    else "FIRST_COMPLETED")
        except _CONNECTION_ERRORS as exc:
            raise self._lost(exc) from None
        self._observe_deaths(done)
        return set(done)

    def result(self, handle: Any) -> list[list[Any]]:
        try:
            return handle.result()
        except self.distributed.KilledWorker as exc:
            # Dask gave up after its own attempts: the campaign stops (ChunkFailed).
            allowed = getattr(exc, "allowed_failures", MAX_CHUNK_RETRIES)
            deaths = self._deaths.pop(handle.key, 0)
            raise WorkerLost(str(exc), attempts=max(deaths, allowed + 1)) from None
        except (asyncio.CancelledError, concurrent.futures.CancelledError) as exc:
            raise self._lost(exc) from None      # cancelled: the scheduler is gone
        finally:
            self._release(handle)

    def rerun(self, handle: Any) -> bool:
        """Whether a worker died while running this (completed) chunk: Dask ran it
        again (read from the scheduler when the chunk completed)."""
        return self._deaths.pop(handle.key, 0) > 0

    def replace(self) -> None:
        """Nothing to do: the cluster replaces its workers itself."""

    def close(self, kill: bool = False) -> None:
        """Cancel the chunks still in flight (nothing waits for them); the cluster
        and its workers are left running."""
        futures, self._futures = list(self._futures), set()
        if futures:
            with suppress(Exception):
                self.client.cancel(futures, force=True)
        self._deaths.clear()

    # ------------------------------------------------------------ helpers
    @property
    def distributed(self):
        return self.session.distributed

    def _observe_deaths(self, done: Iterable[Any]) -> None:
        """Read the ``suspicious`` count (workers that died running it) of each
        completed chunk from the scheduler, in one call (unobserved when the
        scheduler does not run client code)."""
        keys = [f.key for f in done]
        if not keys or not self._observe:
            return
        try:
            counts = self.client.run_on_scheduler(_SUSPICIOUS, keys)
        except Exception:  # noqa: BLE001 - e.g. distributed.scheduler.pickle: false
            self._observe = False
            return
        self._deaths.update({k: int(n) for k, n in counts.items() if n})

    def _release(self, handle: Any) -> None:
        """Forget a chunk's future: its result is freed on the worker."""
        self._futures.discard(handle)
        with suppress(Exception):
            handle.release()

    def _lost(self, exc: BaseException) -> ClusterLost:
        said = (str(exc).strip().splitlines() or [""])[0]      # Dask's first line
        return ClusterLost(f"lost the connection to the Dask scheduler {self.scheduler} "
                           f"({type(exc).__name__}: {said}); with --checkpoint FILE the "
                           "same command resumes where it stopped")
