"""The lyapunov check is bounded whatever the analysis does: its process is stopped
at a hard limit, and its death is an answer (unknown), never a hang or a traceback."""
from __future__ import annotations

import os
import time

import pytest

from hybrid import load
from verify import check, lyapunov
from verify.report import UnavailableResult

DATA = os.path.join(os.path.dirname(__file__), "data")
needs_fork = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")


def _sleeping(automaton, options=None):
    time.sleep(60)
    return ()


def _dying(automaton, options=None):
    os._exit(9)


@needs_fork
def test_a_stuck_analysis_is_stopped_at_its_hard_limit(monkeypatch):
    monkeypatch.setattr(lyapunov, "check_lyapunov", _sleeping)
    monkeypatch.setattr(check, "LYAPUNOV_HARD_SECONDS", 1.0)
    monkeypatch.setattr(check, "LYAPUNOV_HARD_FACTOR", 0.0)
    a = load(os.path.join(DATA, "checks_decay.yaml"))
    t0 = time.perf_counter()
    report = check.run_checks(a, check.plan_checks(a, only="lyapunov"))
    elapsed = time.perf_counter() - t0
    (r,) = report.results
    assert isinstance(r, UnavailableResult) and r.verdict == "unknown"
    assert "hard limit of 1 s" in r.summary() and report.exit_code == 3
    assert elapsed < 30        # not the 60 s the analysis would have slept


@needs_fork
def test_a_dead_analysis_process_is_unknown(monkeypatch):
    monkeypatch.setattr(lyapunov, "check_lyapunov", _dying)
    a = load(os.path.join(DATA, "checks_decay.yaml"))
    report = check.run_checks(a, check.plan_checks(a, only="lyapunov"))
    (r,) = report.results
    assert r.verdict == "unknown" and "process died" in r.summary()
