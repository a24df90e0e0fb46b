"""`python -m paper_checks --quick`: every check as recorded, figures written, a few
found values re-derived independently."""
from __future__ import annotations

import json
import math
from dataclasses import FrozenInstanceError

import pytest
import sympy as sp

from paper_checks import DOES_NOT_HOLD, FAIL, PASS, CheckOutcome
from paper_checks import equations as eq
from paper_checks.__main__ import main
from paper_checks.registry import REGISTRY, select

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """One in-process ``python -m paper_checks --quick --out DIR`` for the module."""
    out = tmp_path_factory.mktemp("paper_checks")
    code = main(["--quick", "--out", str(out)])
    report = json.loads((out / "checks.json").read_text(encoding="utf-8"))
    return code, out, report


def test_quick_exits_zero_every_check_as_recorded(quick_run):
    code, _, report = quick_run
    bad = [(c["key"], c["status"], c["expected"], c["found"]) for c in report["checks"]
           if not c["as_expected"]]
    assert bad == []
    assert code == 0
    assert report["ok"] is True
    assert [c["key"] for c in report["checks"]] == [c.key for c in REGISTRY]
    assert {c["status"] for c in report["checks"]} <= {PASS, DOES_NOT_HOLD, FAIL}


@pytest.mark.parametrize("stem", ["fig6", "fig7", "fig8", "fig9a", "fig9b", "fig9c", "fig9d",
                                  "fig9e", "mc_rates", "mc_tf"])
def test_figures_are_png_files(quick_run, stem):
    _, out, _ = quick_run
    files = sorted(out.glob(f"{stem}*.png"))
    assert files, f"no {stem}*.png in {out}"
    for f in files:
        data = f.read_bytes()
        assert len(data) > 10_000 and data[:8] == PNG_MAGIC


def test_reports_written(quick_run):
    _, out, report = quick_run
    md = (out / "checks.md").read_text(encoding="utf-8")
    assert all(f"`{c.key}`" in md for c in REGISTRY)
    held_not = sum(c["status"] == DOES_NOT_HOLD for c in report["checks"])
    assert held_not > 0
    assert f"The {held_not} DOES NOT HOLD outcomes are expected" in md
    assert "Clopper-Pearson" in (out / "montecarlo.md").read_text(encoding="utf-8")
    assert report["quick"] is True and report["samples"] == 50


def _found(report, key):
    return next(c for c in report["checks"] if c["key"] == key)


def test_vtt_dot_is_minus_k2_abs_v_theta_squared(quick_run):
    # the symbolic result itself ...
    assert sp.simplify(eq.tt_vdot() - (-eq.K2 * sp.Abs(eq.V) * eq.TH**2)) == 0
    # ... and what the report says
    _, _, report = quick_run
    assert "dV_TT/dt = -k2*th**2*Abs(v)" in _found(report, "eq2")["found"]
    assert "negative SEMIdefinite" in _found(report, "tt-asymptotic")["found"]


def test_norm_bound_counterexample_reevaluates(quick_run):
    _, _, report = quick_run
    c = _found(report, "norm-bound")
    assert c["status"] == DOES_NOT_HOLD
    e = th = 0.1
    k1 = 2.0                      # the sims' k1
    norm = math.sqrt(e**2 + th**2)
    vtt = k1 * e**2 / 2 + th**2 / 2
    assert norm > vtt
    assert f"||x_TT|| = {norm:.4f} > V_TT = {vtt:.4f}" in c["found"]
    # what holds instead: ||x||^2 <= 2 V_TT / min(k1, 1)
    assert norm**2 <= 2 * vtt / min(k1, 1.0) + 1e-15
    assert eq.norm_bound_that_holds()


def test_eq6_needs_the_bearing_minus_heading_convention():
    assert sp.simplify(eq.gg_heading_rate("bearing-heading")
                       + eq.K2 * sp.tanh(eq.K3 * eq.THR)) == 0
    assert sp.simplify(eq.gg_heading_rate("heading-bearing")
                       + eq.K2 * sp.tanh(eq.K3 * eq.THR)) != 0


def test_sims_gg_flows_satisfy_eqs_6_and_7():
    for name in ("three_mode", "circular"):
        assert eq.file_gg_residuals(name) == (0, 0)


def test_eq8_as_printed_solves_the_approximate_ode():
    assert sp.simplify(eq.eq8_printed() - eq.eq8_derived()) == 0
    _, ok = eq.eq8_lambertw()
    assert ok


def test_exact_heading_solution_solves_eq6():
    phi = eq.heading_exact_solution()
    assert sp.simplify(sp.diff(phi, eq.T) + eq.K2 * sp.tanh(eq.K3 * phi)) == 0
    assert eq.time_exact_linear_phase(math.pi, math.radians(10), 1.5, 5.0) < \
        eq.delta_t1_paper(math.pi, math.radians(10), 1.5, 1 - math.tanh(5 * math.radians(10)))


def test_mc_three_mode_has_no_chatter_and_no_mlf_violation(quick_run):
    _, _, report = quick_run
    assert "three-mode 0/50" in _found(report, "mc-chatter")["found"]
    assert "three-mode 0/50" in _found(report, "mc-mlf")["found"]


def test_check_outcome_is_frozen_and_validated():
    o = CheckOutcome("eq. (1)", "claim", "found", PASS)
    with pytest.raises(FrozenInstanceError):
        o.status = FAIL
    with pytest.raises(ValueError):
        CheckOutcome("eq. (1)", "claim", "found", "MAYBE")


def test_registry_keys_unique_and_selectable():
    keys = [c.key for c in REGISTRY]
    assert len(keys) == len(set(keys))
    assert [c.key for c in select(["eq2", "eq1"])] == ["eq1", "eq2"]
    with pytest.raises(ValueError):
        select(["no-such-check"])


def test_cli_usage_errors_and_list(tmp_path, capsys):
    assert main(["--list"]) == 0
    assert "norm-bound" in capsys.readouterr().out
    assert main(["--only", "nope", "--out", str(tmp_path)]) == 2
    assert main(["--only", "eq5,typo-eq6", "--no-figures", "--out", str(tmp_path)]) == 0
    with pytest.raises(SystemExit):
        main(["--bogus"])
