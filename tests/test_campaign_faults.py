"""Monte-Carlo campaigns survive faults (docs/checks.md, Long campaigns).

The command runs for real in subprocesses: a worker process is killed with SIGKILL
(found among the command's children in /proc), SIGINT and SIGTERM are sent to the
command.  A chunk that kills its worker every time, and the resumption of an
interrupted campaign, run the command line in this process (``verify.cli.main``):
the workers are forked from it and inherit a wrapped ``verify.campaign._chunk_task``
(the worker really dies of SIGKILL; the resumed campaign records which chunks it
simulates).  Reports are compared as JSON without their wall-clock fields.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hybrid
import verify
from verify import campaign, checkpoint, cli
from verify.report import Report
from verify.usage import InvalidArgument

ROOT = Path(__file__).resolve().parent.parent
#: A one-mode automaton whose runs are cheap (about 0.3 ms with the MLF check).
TINY = (ROOT / "tests" / "data" / "campaign_tiny.yaml").read_text()
#: Runs of the campaigns under fault: 8 chunks of 1000 with 2 workers.
SAMPLES = 8000
CHUNK = 1000
#: Wall-clock fields (removed before comparing reports), and the record of a fault.
TIMING_KEYS = {"seconds"}
FAULT_KEYS = {"retried_chunks"}
#: Seconds between two looks at a running command; longest wait for any event.
POLL = 0.01
PATIENCE = 120.0


# ------------------------------------------------------------------ helpers
def _strip(x, keys=TIMING_KEYS | FAULT_KEYS):
    if isinstance(x, dict):
        return {k: _strip(v, keys) for k, v in x.items() if k not in keys}
    if isinstance(x, list):
        return [_strip(v, keys) for v in x]
    return x


def _command(path: str, *extra: str) -> list[str]:
    return ["check", path, "--samples", str(SAMPLES), "--workers", "2", "--format",
            "json", "--quiet", *extra]


def _start(argv: list[str]) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    return subprocess.Popen([sys.executable, "-m", "verify", *argv], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _children(pid: int) -> list[int]:
    """Live (not zombie) child processes of ``pid``, from /proc."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        state, ppid = stat.rsplit(")", 1)[1].split()[:2]
        if int(ppid) == pid and state != "Z":
            out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _wait_for(what, proc: subprocess.Popen, why: str):
    """Poll ``what()`` until it is true while the command runs; its value."""
    deadline = time.monotonic() + PATIENCE
    while time.monotonic() < deadline:
        value = what()
        if value:
            return value
        if proc.poll() is not None:
            pytest.fail(f"the command ended before {why}: {proc.communicate()[1]}")
        time.sleep(POLL)
    proc.kill()
    pytest.fail(f"timed out waiting for {why}")


def _saved(path: Path) -> set[int]:
    """First run offsets of the chunks a checkpoint holds (empty if unreadable)."""
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError):
        return set()
    return {int(s) for c in document["campaigns"].values() for s in c["chunks"]}


def _record_chunks(monkeypatch, log: Path) -> None:
    """Make every chunk simulated from now on (in this process or a forked worker)
    append its first run offset to ``log``."""
    real = campaign._chunk_task

    def recorded(compiled, offset, *rest):
        with open(log, "a", encoding="utf-8") as handle:
            handle.write(f"{offset}\n")
        return real(compiled, offset, *rest)

    monkeypatch.setattr(campaign, "_chunk_task", recorded)


def _last_line(text: str) -> str:
    """The command's own last word on stderr (whatever a library warned before)."""
    lines = text.strip().splitlines()
    return lines[-1] if lines else ""


def _recorded(log: Path) -> list[int]:
    return [int(x) for x in log.read_text().split()] if log.exists() else []


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("faults") / "tiny.yaml"
    path.write_text(TINY)
    return str(path)


@pytest.fixture(scope="module")
def reference(tiny) -> dict:
    """The JSON report of an unfaulted run of the campaign."""
    return json.loads(verify.check(tiny, samples=SAMPLES, workers=2).to_json())


# ------------------------------------------------------------------ worker death
def test_a_killed_worker_is_replaced_and_the_report_is_unchanged(tiny, reference):
    proc = _start(_command(tiny))
    workers = _wait_for(lambda: (lambda k: k if len(k) >= 2 else None)(
        _children(proc.pid)), proc, "the workers started")
    os.kill(workers[0], signal.SIGKILL)
    out, err = proc.communicate(timeout=PATIENCE)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    report = json.loads(out)
    (run,) = report["simulation"]["campaigns"]
    # The chunks in flight in the broken pool were run again, and say so.
    assert run["retried_chunks"] and set(run["retried_chunks"]) <= set(
        range(0, SAMPLES, CHUNK))
    assert _strip(report) == _strip(reference)
    assert "retried_chunks" not in reference["simulation"]["campaigns"][0]
    text = Report("tiny", (), campaigns=(run,)).to_text()
    assert (f"(2 workers; {len(run['retried_chunks'])} chunk" in text
            and "re-run after a worker process died, first seeds "
                + ", ".join(map(str, run["retried_chunks"])) in text)


def test_a_chunk_that_keeps_killing_its_worker_stops_with_exit_4(tiny, monkeypatch,
                                                                  capsys):
    real = campaign._chunk_task

    def deadly(compiled, offset, *rest):
        if offset == 2 * CHUNK:
            os.kill(os.getpid(), signal.SIGKILL)       # in the worker: a real death
        return real(compiled, offset, *rest)

    monkeypatch.setattr(campaign, "_chunk_task", deadly)
    code = cli.main(["check", tiny, "--samples", str(4 * CHUNK), "--workers", "2",
                     "--quiet"])
    out, err = capsys.readouterr()
    assert code == cli.EXIT_INTERNAL == 4 and out == ""
    attempts = campaign.MAX_CHUNK_RETRIES + 1
    assert err.startswith("verify check: internal error: the chunk of runs with seeds "
                          f"2000..2999 (mlf) was attempted {attempts} times and its "
                          "worker process died each time")
    assert "Traceback" not in err and "seeds 0..999" not in err


# ------------------------------------------------------------------ interrupts
def test_sigint_stops_the_workers_and_the_same_command_resumes(tiny, reference,
                                                               tmp_path, monkeypatch,
                                                               capsys):
    store = tmp_path / "run.ckpt"
    # (not --quiet: a resumed campaign says so on stderr)
    argv = [a for a in _command(tiny, "--checkpoint", str(store)) if a != "--quiet"]
    proc = _start(argv)
    _wait_for(lambda: _saved(store), proc, "a chunk was saved")
    workers = _children(proc.pid)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=PATIENCE)
    assert proc.returncode == 130 and out == "" and "Traceback" not in err
    said = re.fullmatch(rf"verify check: interrupted after (\d+) of {SAMPLES} runs of "
                        rf"mlf; resume with the same command \(checkpoint: "
                        rf"{re.escape(str(store))}\)", _last_line(err))
    assert said, err
    saved = _saved(store)
    assert int(said[1]) == CHUNK * len(saved) and 0 < len(saved) < SAMPLES // CHUNK
    assert workers and not any(_alive(w) for w in workers)

    # The same command resumes: the saved chunks are not simulated again.
    log = tmp_path / "simulated"
    _record_chunks(monkeypatch, log)
    assert cli.main(argv) == 0
    out, err = capsys.readouterr()
    assert _strip(json.loads(out)) == _strip(reference)
    assert (f"resuming from the checkpoint {store}: {said[1]} of {SAMPLES} runs "
            "already done") in err
    again = _recorded(log)
    assert sorted(again) == sorted(set(range(0, SAMPLES, CHUNK)) - saved)
    # The file is kept, complete (a run from it simulates nothing: see below).
    assert _saved(store) == set(range(0, SAMPLES, CHUNK))


def test_sigterm_without_checkpoint_exits_143_and_says_how_to_resume(tiny):
    proc = _start(_command(tiny))
    workers = _wait_for(lambda: (lambda k: k if len(k) >= 2 else None)(
        _children(proc.pid)), proc, "the workers started")
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=PATIENCE)
    assert proc.returncode == 143 and out == "" and "Traceback" not in err
    assert re.fullmatch(rf"verify check: interrupted after \d+ of {SAMPLES} runs of "
                        r"mlf; nothing was saved: with --checkpoint FILE an interrupted "
                        r"campaign resumes where it stopped", _last_line(err)), err
    assert not any(_alive(w) for w in workers)


# ------------------------------------------------------------------ checkpoints
def _checked(argv: list[str], capsys) -> tuple[int, str, str]:
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture()
def finished(tmp_path, capsys):
    """An automaton file, and the checkpoint and JSON report of a complete run."""
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    store = tmp_path / "tiny.ckpt"
    argv = ["check", str(path), "--samples", "300", "--format", "json", "--quiet",
            "--checkpoint", str(store)]
    code, out, _ = _checked(argv, capsys)
    assert code == 0 and _saved(store) == {0}
    return path, store, argv, json.loads(out)


def _bump_version(store: Path) -> None:
    document = json.loads(store.read_text())
    document["header"]["version"] = "0.0.1"
    store.write_text(json.dumps(document))


@pytest.mark.parametrize("change, extra, message", [
    ("content", [], "it was written for another content of the automaton file"),
    ("option", ["--seed", "5"], "it was written with no --seed, this command has "
                                "--seed 5"),
    ("option", ["--only", "mlf,zeno"], "it was written with no --only, this command "
                                       "has --only mlf,zeno"),
    ("version", [], f"it was written by hybrid-verify 0.0.1, this is "
                    f"{verify.__version__}"),
])
def test_a_checkpoint_of_another_file_command_or_version_is_refused(
        finished, capsys, change, extra, message):
    path, store, argv, _ = finished
    if change == "content":
        path.write_text(TINY.replace("horizon: 2", "horizon: 3"))
    if change == "version":
        _bump_version(store)
    before = store.read_text()
    code, out, err = _checked(argv + extra, capsys)
    assert code == 2 and out == ""
    assert err.startswith(f"verify check: --checkpoint {store}: cannot be resumed by "
                          "this command: ")
    assert message in err and "Delete it or give another --checkpoint FILE" in err
    assert "Traceback" not in err and store.read_text() == before


def test_workers_format_quiet_and_out_do_not_change_the_checkpoint(finished, capsys,
                                                                  monkeypatch, tmp_path):
    path, store, argv, first = finished

    def never(*args):
        raise AssertionError("a saved chunk was simulated again")

    monkeypatch.setattr(campaign, "_chunk_task", never)
    code, out, _ = _checked(argv[:4] + ["--workers", "2", "--format", "text",
                                        "--checkpoint", str(store)], capsys)
    assert code == 0 and "PASS" in out
    report = tmp_path / "report.json"
    code, _, _ = _checked(argv + ["--workers", "2", "--out", str(report)], capsys)
    assert code == 0
    assert _strip(json.loads(report.read_text()), TIMING_KEYS) == _strip(first,
                                                                         TIMING_KEYS)


def test_the_header_is_checked_before_anything_is_unpickled(finished, capsys, tmp_path):
    path, store, argv, _ = finished
    marker = tmp_path / "unpickled"

    class Payload:
        def __reduce__(self):
            return (Path.touch, (marker,))

    document = json.loads(store.read_text())
    chunk = document["campaigns"]["mlf|seed=0|horizon=2.0"]["chunks"]["0"]
    chunk["records"] = checkpoint.encode_records([[Payload()]])
    store.write_text(json.dumps(document))
    code, _, err = _checked(argv + ["--seed", "1"], capsys)      # another command
    assert code == 2 and "--seed 1" in err and not marker.exists()
    code, _, err = _checked(argv, capsys)                          # the same command
    assert code == 2 and not marker.exists()
    assert f"--checkpoint {store}: is damaged (pathlib.Path.touch is not part of " \
           "campaign records)" in err
    store.write_text("not a checkpoint")
    code, _, err = _checked(argv, capsys)
    assert code == 2 and "is not a checkpoint of verify check" in err


def test_an_unexpected_error_is_exit_4_never_1(tiny, monkeypatch, capsys):
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(verify.api, "check", broken)
    code, out, err = _checked(["check", tiny], capsys)
    assert code == cli.EXIT_INTERNAL and out == ""
    assert err.startswith("verify check: internal error: RuntimeError: boom")


def test_a_checkpoint_needs_the_automaton_as_a_file(tiny, tmp_path):
    store = tmp_path / "x.ckpt"
    with pytest.raises(InvalidArgument, match=r"^checkpoint='.*x.ckpt': needs the "
                                              r"automaton as a file path"):
        verify.check(hybrid.load(tiny), checkpoint=str(store))
    assert not store.exists()
