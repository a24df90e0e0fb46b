"""The command line: outputs, exit codes, and bad input reported without a traceback."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from verify.cli import main

BALL = os.path.join(os.path.dirname(__file__), "data", "bouncing_ball.yaml")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_simulate_json_has_the_design_fields(capsys):
    assert main(["simulate", BALL, "--horizon", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "horizon"
    first = out["jumps"][0]
    assert set(first) >= {"t", "j", "transition", "from", "to", "before", "after"}
    assert first["t"] == pytest.approx((2 * 10 / 9.81) ** 0.5, abs=1e-9)
    assert out["final"]["t"] == 3.0 and out["final"]["mode"] == "fall"


def test_simulate_set_overrides_a_parameter(capsys):
    assert main(["simulate", BALL, "--horizon", "3", "--set", "h0=2.5"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["jumps"][0]["t"] == pytest.approx((2 * 2.5 / 9.81) ** 0.5, abs=1e-9)


def test_simulate_csv_to_file(tmp_path):
    out = tmp_path / "run.csv"
    assert main(["simulate", BALL, "--horizon", "2", "--format", "csv",
                 "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "t,j,mode,point,h,v,n"
    assert float(lines[-1].split(",")[0]) == 2.0


def test_plot_writes_a_png(tmp_path):
    out = tmp_path / "ball.png"
    assert main(["plot", BALL, "--horizon", "3", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "no/such/file.yaml"], "no/such/file.yaml"),
    (["simulate", BALL, "--set", "nope=1"], "nope"),
    (["simulate", BALL, "--set", "e"], "NAME=VALUE"),
    (["simulate", BALL, "--set", "e=abc"], "must be a number"),
    (["simulate", BALL, "--horizon", "-1"], "expected a finite value > 0"),
    (["simulate", BALL, "--horizon", "nan"], "expected a finite value > 0"),
    (["plot", BALL, "--horizon", "inf"], "expected a finite value > 0"),
    (["simulate", BALL, "--seed", "-1"], "expected a seed"),
    (["check", BALL, "--seed", "x"], "expected a whole number"),
])
def test_bad_input_exits_2_with_a_message_and_no_traceback(argv, fragment, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err
    assert "Traceback" not in err


def test_bad_file_names_line_and_field_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(BALL).read().replace("flow: {h: v, v: -g}", "flow: {h: v}"))
    out = tmp_path / "out.json"
    proc = subprocess.run([sys.executable, "-m", "verify", "simulate", str(bad),
                           "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "bad.yaml:" in proc.stderr and "flow" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()
