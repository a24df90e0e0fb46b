"""Monte-Carlo campaigns on a Dask cluster (``verify check --scheduler``,
:mod:`verify.cluster`; docs/checks.md, Long campaigns).

A real :class:`distributed.LocalCluster` (2 worker processes, 1 thread each, spawned:
they import everything themselves and get the automaton from its worker plugin) is
started once for the module.  Reports are compared as JSON with a local run of the
same campaign, without their wall-clock fields and the ``scheduler`` they name.  The
local reference is computed before the cluster starts (its workers are forked: not
from a process where the client's threads run).
"""
from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import json
import os
import re
import signal
import socket
import sys
import threading
import time
import types
from pathlib import Path

import pytest

import hybrid
import verify
from verify import campaign, cli, cluster, mlf
from verify import check as check_module
from verify.report import Report

#: A one-mode automaton whose runs are cheap (the one of test_campaign_faults).
TINY = (Path(__file__).resolve().parent / "data" / "campaign_tiny.yaml").read_text() \
    .replace("simulation: {horizon: 2}", "simulation: {horizon: 2%s}")
#: The numpy backend where the file format has the choice: a compiled kernel would
#: be compiled again in every fresh worker process (the backends give the same runs).
BACKEND = ", backend: numpy" if "backend" in {
    f.name for f in dataclasses.fields(hybrid.SimulationSettings)} else ""
#: Runs of the campaigns: 4 chunks of 1000, all in flight at once on 2 workers.
SAMPLES = 4000
CHUNK = 1000
#: Wall-clock fields, and what a cluster or a fault adds to a report.
TIMING_KEYS = {"seconds"}
CLUSTER_KEYS = {"scheduler", "retried_chunks"}
#: Seconds between two looks at the cluster; longest wait for any event.
POLL = 0.01
PATIENCE = 60.0


def _strip(x, keys=TIMING_KEYS | CLUSTER_KEYS):
    if isinstance(x, dict):
        return {k: _strip(v, keys) for k, v in x.items() if k not in keys}
    if isinstance(x, list):
        return [_strip(v, keys) for v in x]
    return x


def _until(what, why: str):
    """Poll ``what()`` until it is true; its value."""
    deadline = time.monotonic() + PATIENCE
    while time.monotonic() < deadline:
        value = what()
        if value:
            return value
        time.sleep(POLL)
    pytest.fail(f"timed out waiting for {why}")


def _our_tasks(client) -> list:
    """The chunk tasks the scheduler still knows (of any hybrid-verify client)."""
    return client.run_on_scheduler(lambda dask_scheduler=None: [
        str(k) for k in dask_scheduler.tasks
        if str(k).startswith(cluster.CHUNK_KEY_PREFIX)])


def _busy_worker(client) -> str | None:
    """A worker with a chunk of ours in processing, if any."""
    for worker, keys in client.processing().items():
        if any(str(k).startswith(cluster.CHUNK_KEY_PREFIX) for k in keys):
            return worker
    return None


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("cluster") / "tiny.yaml"
    path.write_text(TINY % BACKEND)
    return str(path)


@pytest.fixture(scope="module")
def reference(tiny, tmp_path_factory) -> tuple[dict, Path]:
    """The JSON report of a local run (2 processes), and its complete checkpoint."""
    store = tmp_path_factory.mktemp("reference") / "local.ckpt"
    report = verify.check(tiny, samples=SAMPLES, workers=2, checkpoint=store)
    return json.loads(report.to_json()), store


@pytest.fixture(scope="module")
def dask_cluster(reference):
    """(LocalCluster, a client of it), for the module."""
    distributed = pytest.importorskip("distributed")
    local = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                     dashboard_address=cluster.LOCAL_DASHBOARD)
    client = distributed.Client(local, set_as_default=False)
    try:
        yield local, client
    finally:
        client.close()
        local.close()


@pytest.fixture()
def address(dask_cluster) -> str:
    return dask_cluster[0].scheduler_address


# ------------------------------------------------------------------ the report
def test_a_campaign_on_the_cluster_reports_as_a_local_run(tiny, reference, address,
                                                          dask_cluster, capsys):
    code = cli.main(["check", tiny, "--samples", str(SAMPLES), "--scheduler", address,
                     "--format", "json", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    report = json.loads(out)
    (run,) = report["simulation"]["campaigns"]
    assert run["scheduler"] == address and run["workers"] == 2
    assert "retried_chunks" not in run
    assert _strip(report) == _strip(reference[0])
    assert f"(2 workers of the Dask scheduler {address})" in Report(
        "tiny", (), campaigns=(run,)).to_text()
    # Nothing is left on the cluster: no chunk, no plugin; the workers run on.
    client = dask_cluster[1]
    _until(lambda: not _our_tasks(client), "the chunks to be released")
    plugins = client.run_on_scheduler(
        lambda dask_scheduler=None: list(dask_scheduler.worker_plugins))
    assert not [p for p in plugins if p.startswith(cluster.PLUGIN_NAME_PREFIX)]
    assert len(client.nthreads()) == 2


def test_a_run_started_locally_resumes_on_the_cluster(tiny, reference, address,
                                                      dask_cluster, tmp_path):
    from distributed import get_task_stream

    local, store = reference
    document = json.loads(store.read_text())
    (entry,) = document["campaigns"].values()
    dropped = {str(CHUNK), str(3 * CHUNK)}
    for start in dropped:
        del entry["chunks"][start]
    resumed = tmp_path / "resumed.ckpt"
    resumed.write_text(json.dumps(document))
    with get_task_stream(client=dask_cluster[1]) as stream:
        report = verify.check(tiny, samples=SAMPLES, scheduler=address,
                              checkpoint=resumed)
    document = report.to_dict()
    assert _strip(document) == _strip(local)
    assert document["simulation"]["campaigns"][0]["scheduler"] == address
    # Only the chunks the checkpoint lacked were simulated, on the cluster.
    simulated = {t["key"].split("-")[-2] for t in stream.data
                 if str(t["key"]).startswith(cluster.CHUNK_KEY_PREFIX)}
    assert simulated == dropped
    saved = json.loads(resumed.read_text())["campaigns"]
    assert set(next(iter(saved.values()))["chunks"]) == {
        str(s) for s in range(0, SAMPLES, CHUNK)}


def test_sigint_cancels_the_chunks_and_leaves_the_cluster_running(tiny, address,
                                                                   dask_cluster,
                                                                   tmp_path, capsys):
    client = dask_cluster[1]
    store = tmp_path / "run.ckpt"
    total = 10 * SAMPLES
    late = []

    def interrupt():
        _until(lambda: store.exists() and '"records"' in store.read_text(),
               "a chunk to be saved")
        os.kill(os.getpid(), signal.SIGINT)

    # A SIGINT after the command ended would reach this handler, not pytest's.
    previous = signal.signal(signal.SIGINT, lambda *_: late.append(True))
    try:
        threading.Thread(target=interrupt, daemon=True).start()
        code = cli.main(["check", tiny, "--samples", str(total), "--scheduler", address,
                         "--checkpoint", str(store), "--quiet"])
    finally:
        signal.signal(signal.SIGINT, previous)
    out, err = capsys.readouterr()
    assert not late and code == 130 and out == "" and "Traceback" not in err
    assert re.fullmatch(rf"verify check: interrupted after \d+ of {total} runs of mlf; "
                        rf"resume with the same command \(checkpoint: "
                        rf"{re.escape(str(store))}\)", err.strip().splitlines()[-1]), err
    # The chunks in flight were cancelled; the cluster is left running.
    _until(lambda: not _our_tasks(client), "the chunks to be cancelled")
    assert len(client.nthreads()) == 2
    assert client.submit(sum, [1, 2], pure=False).result(timeout=PATIENCE) == 3


# ------------------------------------------------------------------ usage errors
@pytest.mark.parametrize("value", ["http://127.0.0.1:8786", "tcp://127.0.0.1",
                                   "127.0.0.1:8786", "tcp://127.0.0.1:99999",
                                   "tcp://:8786"])
def test_a_bad_scheduler_address_exits_2_naming_it(tiny, capsys, value):
    code = cli.main(["check", tiny, "--scheduler", value, "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.startswith(f"verify check: --scheduler {value}: ")
    assert "tcp://HOST:PORT" in err or "port 99999" in err
    assert "Traceback" not in err


def test_an_unreachable_scheduler_exits_2(tiny, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)
    with socket.socket() as s:            # a port where nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    value = f"tcp://127.0.0.1:{port}"
    code = cli.main(["check", tiny, "--scheduler", value, "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.startswith(f"verify check: --scheduler {value}: no Dask scheduler "
                          "answered there within 1 s"), err


def test_without_dask_the_scheduler_says_what_to_install(tiny, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)    # import fails
    code = cli.main(["check", tiny, "--scheduler", "tcp://127.0.0.1:8786", "--quiet"])
    out, err = capsys.readouterr()
    assert (code, out) == (2, "")
    assert err == ("verify check: --scheduler tcp://127.0.0.1:8786: install the dask "
                   "extra: pip install 'hybrid-verify[dask]'\n")


def test_workers_with_a_scheduler_address_is_refused(tiny, capsys):
    code = cli.main(["check", tiny, "--workers", "2", "--scheduler",
                     "tcp://127.0.0.1:8786", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("verify check: --workers 2: with the scheduler "
                                        "tcp://127.0.0.1:8786 the campaigns run on")


# ------------------------------------------------------------------ --scheduler local
class _Borrowed:
    """The module's LocalCluster, lent to ``--scheduler local`` (its ``close`` is
    recorded, not done): the same code path without starting 2 more processes."""

    def __init__(self, real, made: list, **kwargs):
        self._real = real
        made.append(kwargs)
        self.closed = False

    def __getattr__(self, name):
        return getattr(self._real, name)

    def close(self, timeout=None):
        self.closed = True


def test_scheduler_local_starts_a_cluster_of_workers_processes(tiny, reference, capsys,
                                                               dask_cluster,
                                                               monkeypatch):
    import distributed

    made, lent = [], []

    def local_cluster(**kwargs):
        lent.append(_Borrowed(dask_cluster[0], made, **kwargs))
        return lent[-1]

    monkeypatch.setattr(distributed, "LocalCluster", local_cluster)
    code = cli.main(["check", tiny, "--samples", str(SAMPLES), "--scheduler", "local",
                     "--workers", "2", "--format", "json", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert made == [{"n_workers": 2, "threads_per_worker": 1, "processes": True,
                     "dashboard_address": cluster.LOCAL_DASHBOARD}]
    assert lent[0].closed                       # the command closes what it started
    report = json.loads(out)
    (run,) = report["simulation"]["campaigns"]
    assert run["scheduler"] == dask_cluster[0].scheduler_address
    assert _strip(report) == _strip(reference[0])


# ------------------------------------------------------------------ faults
class _Killed(Exception):
    """distributed.KilledWorker as the fake cluster raises it."""

    allowed_failures = 3


class _Future:
    """A chunk on the fake cluster: computed here when its result is asked for."""

    def __init__(self, key, function, args, fate):
        self.key, self.function, self.args, self.fate = key, function, args, fate

    def result(self):
        if self.fate == "killed":
            raise _Killed(self.key)
        if self.fate == "lost":                # the scheduler is gone
            raise concurrent.futures.CancelledError("scheduler-connection-lost")
        return self.function(*self.args)

    def release(self):
        pass


class _FakeClient:
    """What DaskExecutor asks of a client; ``deaths``: workers that died running the
    chunk of each first run offset (as the scheduler counts them); ``fates``: chunks
    Dask gave up on ("killed") or lost with the scheduler ("lost")."""

    def __init__(self, deaths: dict[int, int], fates: dict[int, str]):
        self.deaths, self.fates = deaths, fates

    def submit(self, function, *args, key, pure, retries):
        assert retries == cluster.TASK_RETRIES and not pure
        return _Future(key, function, args, self.fates.get(args[1]))

    def as_current(self):
        return contextlib.nullcontext()

    def run_on_scheduler(self, function, keys):
        tasks = {k: types.SimpleNamespace(
            suspicious=self.deaths.get(int(k.split("-")[-2]), 0)) for k in keys}
        return function(keys, dask_scheduler=types.SimpleNamespace(tasks=tasks))

    def cancel(self, futures, force=False):
        pass


def _fake_campaign(tiny, monkeypatch, deaths=None, fates=None):
    """The campaign of TINY through a DaskExecutor on the fake client."""
    a = hybrid.load(tiny)
    compiled = hybrid.compile_automaton(a)
    monkeypatch.setitem(cluster._COMPILED, "k" * 64, compiled)
    fake = types.SimpleNamespace(wait=lambda fs, return_when: (set(fs), set()),
                                 KilledWorker=_Killed)
    session = types.SimpleNamespace(client=_FakeClient(deaths or {}, fates or {}),
                                    workers=2, address="tcp://fake:8786",
                                    key="k" * 64, distributed=fake)
    plan = check_module.plan_checks(a, samples=SAMPLES)
    return campaign.run_campaign(
        compiled, [mlf.MLFConsumer(plan.mlf)], seed=0, horizon=2.0, workers=2,
        executor=lambda *_: cluster.DaskExecutor(session), progress=False)


def test_chunks_dask_reran_are_listed_and_one_it_gave_up_on_is_exit_4(tiny,
                                                                      monkeypatch):
    res = _fake_campaign(tiny, monkeypatch, deaths={CHUNK: 1})
    assert res.retried == (CHUNK,) and res.scheduler == "tcp://fake:8786"
    assert res.runs == SAMPLES and len(res.records[0]) == SAMPLES
    with pytest.raises(campaign.ChunkFailed) as failed:
        _fake_campaign(tiny, monkeypatch, fates={2 * CHUNK: "killed"})
    assert failed.value.seeds == (2 * CHUNK, 3 * CHUNK - 1)
    assert failed.value.attempts == _Killed.allowed_failures + 1
    with pytest.raises(cluster.ClusterLost, match=r"^lost the connection to the Dask "
                       r"scheduler tcp://fake:8786 \(CancelledError: scheduler-"
                       r"connection-lost\); with --checkpoint FILE"):
        _fake_campaign(tiny, monkeypatch, fates={CHUNK: "lost"})


def test_a_killed_worker_is_rescheduled_and_the_report_is_unchanged(tiny, reference,
                                                                    address,
                                                                    dask_cluster):
    client = dask_cluster[1]
    pids = client.run(os.getpid)              # worker address -> process id
    killed = []

    def kill():
        worker = _until(lambda: _busy_worker(client), "a chunk to run")
        os.kill(pids[worker], signal.SIGKILL)
        killed.append(worker)

    threading.Thread(target=kill, daemon=True).start()
    report = verify.check(tiny, samples=SAMPLES, scheduler=address).to_dict()
    assert killed
    (run,) = report["simulation"]["campaigns"]
    # Dask ran the dead worker's chunks again; the report says so, nothing else differs.
    assert run["retried_chunks"] and set(run["retried_chunks"]) <= set(
        range(0, SAMPLES, CHUNK))
    assert _strip(report) == _strip(reference[0])
    assert "re-run after a worker process died" in Report(
        "tiny", (), campaigns=(run,)).to_text()
