"""verify.report and verify.check: the report, formats, exit codes, options."""
import io
import json
import os
import textwrap

import jsonschema
import pytest

from hybrid import loads
from verify import check, cli
from verify.campaign import Progress
from verify.report import Report, UnavailableResult, exit_code, overall_verdict

DATA = os.path.join(os.path.dirname(__file__), "data")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCHEMA = json.load(open(os.path.join(ROOT, "docs", "report.schema.json")))


def run(capsys, *argv):
    code = cli.main(["check", *argv, "--quiet"])
    out = capsys.readouterr()
    return code, out.out, out.err


class Fake:
    def __init__(self, check, verdict, mode=None):
        self.check, self.verdict, self.mode = check, verdict, mode

    def to_dict(self):
        return {"check": self.check, "verdict": self.verdict, "mode": self.mode}

    def summary(self):
        return f"{self.check}: {self.verdict} -- evidence | with a pipe"


@pytest.mark.parametrize("verdicts,expected,code", [
    (["pass", "proved"], "pass", 0), (["pass", "fail"], "fail", 1),
    (["proved", "unknown"], "unknown", 3), (["falsified", "unknown"], "fail", 1),
    ([], "unknown", 3)])
def test_overall_verdict_and_exit_code(verdicts, expected, code):
    assert overall_verdict(verdicts) == expected and exit_code(expected) == code
    r = Report("a", tuple(Fake("mlf", v) for v in verdicts))
    assert r.verdict == expected and r.exit_code == code


def test_formats_of_a_report():
    r = Report("auto", (Fake("lyapunov", "proved", "q1"), Fake("lyapunov", "falsified")),
               source="f.yaml")
    text = r.to_text()
    assert text.startswith("auto (f.yaml): FAIL") and "lyapunov" in text
    md = r.to_markdown()
    assert "| check | subject | verdict | evidence |" in md and "\\|" in md
    d = json.loads(r.to_json())
    assert d["verdict"] == "fail" and d["exit_code"] == 1
    jsonschema.validate(d, SCHEMA)


def test_json_validates_and_passes_on_a_passing_file(capsys):
    code, out, _ = run(capsys, os.path.join(DATA, "checks_linear_mlf.yaml"),
                       "--format", "json", "--samples", "30")
    d = json.loads(out)
    jsonschema.validate(d, SCHEMA)
    assert code == 0 and d["verdict"] == "pass"
    mlf = next(c for c in d["checks"] if c["check"] == "mlf")
    assert mlf["samples"] == 30 and mlf["violations"] == 0
    # zeno reuses the same runs (same seed and horizon): one campaign.
    assert len(d["simulation"]["campaigns"]) == 1


def test_failing_file_exits_1_with_a_replay_command(capsys, tmp_path):
    out_file = tmp_path / "report.md"
    code, out, _ = run(capsys, os.path.join(DATA, "checks_linear_unstable.yaml"),
                       "--format", "markdown", "--samples", "5", "--out", str(out_file))
    assert code == 1
    assert "verify simulate" in out and "--seed 0" in out
    assert out_file.read_text() == out


def test_zeno_files_exit_1_and_json_carries_the_zeno_time(capsys):
    code, out, _ = run(capsys, os.path.join(DATA, "checks_two_tank.yaml"), "--format",
                       "json")
    d = json.loads(out)
    jsonschema.validate(d, SCHEMA)
    assert code == 1 and d["checks"][0]["kind"] == "zeno"
    assert d["checks"][0]["zeno_time"] == pytest.approx(2 / 0.35, rel=1e-6)


def test_unknown_exits_3(capsys, tmp_path):
    f = tmp_path / "stuck.yaml"
    f.write_text(textwrap.dedent("""
        name: stuck
        state: [x]
        modes:
          a: {flow: {x: 1}}
          b: {flow: {x: -1}}
        transitions:
          - {from: a, to: b, when: x >= 1}
          - {from: b, to: a, when: x <= 0}
        initial: {mode: a, state: {x: 0.5}}
        simulation: {horizon: 100, max_jumps: 20}
        checks:
          zeno: {}
    """))
    code, out, _ = run(capsys, str(f))
    assert code == 3 and "undecided" in out


@pytest.mark.parametrize("snippet,field,words", [
    ("mlf: {samles: 10}", "checks.mlf.samles", "did you mean 'samples'"),
    ("mlf: {samples: ten}", "checks.mlf.samples", "expected an integer"),
    ("mlf: {confidence: 1.5}", "checks.mlf.confidence", "expected a number < 1"),
    ("mlf: {modes: [q3]}", "checks.mlf.modes", "no mode named 'q3'"),
    ("zeno: {structural: 3}", "checks.zeno.structural", "expected true or false"),
    ("mfl: {}", "checks.mfl", "did you mean 'mlf'"),
    ("convergence: {mode: q1}", "checks.convergence", "needs a mode and a target"),
    ("convergence: {mode: q1, target: 'x1 <= 0 and x2 <= 0'}",
     "checks.convergence.target", "one comparison"),
    ("mlf: {sprt: {target: 2}}", "checks.mlf.sprt.target", "expected a number < 1"),
])
def test_bad_checks_options_exit_2_naming_the_line(capsys, tmp_path, snippet, field,
                                                   words):
    text = open(os.path.join(DATA, "checks_linear_mlf.yaml")).read()
    text = text.split("checks:")[0] + "checks:\n  " + snippet + "\n"
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    code, out, err = run(capsys, str(f))
    assert code == 2 and out == ""
    assert field in err and words in err
    line = len(text.split("checks:")[0].splitlines()) + 2
    assert f"bad.yaml:{line}:" in err


def test_only_with_an_unknown_check_exits_2(capsys):
    code, _, err = run(capsys, os.path.join(DATA, "checks_two_tank.yaml"), "--only",
                       "zeno,mfl")
    assert code == 2 and "unknown check 'mfl'" in err and "did you mean 'mlf'" in err


def test_defaults_without_checks_section():
    a = loads(open(os.path.join(DATA, "checks_linear_mlf.yaml")).read()
              .split("checks:")[0])
    plan = check.plan_checks(a)
    assert plan.names == ("lyapunov", "mlf", "zeno") and plan.defaults_used
    assert plan.mlf.samples == 1000 and plan.mlf.modes == ("q1", "q2")
    # a scenario: zeno samples it too (not one run)
    from verify.zeno import SCENARIO_SAMPLES
    assert plan.zeno.samples == SCENARIO_SAMPLES > 1 and plan.zeno.horizon == 20
    a = loads(open(os.path.join(DATA, "checks_two_tank.yaml")).read().split("checks:")[0])
    assert check.plan_checks(a).names == ("zeno",)


def test_command_line_overrides_samples_and_seed():
    a = loads(open(os.path.join(DATA, "checks_linear_mlf.yaml")).read())
    plan = check.plan_checks(a, samples=7, seed=42, only="mlf")
    assert plan.names == ("mlf",) and plan.mlf.samples == 7 and plan.mlf.seed == 42


def test_missing_lyapunov_analyzer_is_unknown(monkeypatch):
    monkeypatch.setattr(check, "_lyapunov_analyzer", lambda: None)
    a = loads(open(os.path.join(DATA, "checks_decay.yaml")).read())
    report = check.run_checks(a, check.plan_checks(a, only="lyapunov"))
    (r,) = report.results
    assert isinstance(r, UnavailableResult) and r.verdict == "unknown"
    assert "analyzer not available" in r.summary() and report.exit_code == 3


def test_progress_bar_only_on_terminals():
    quiet = io.StringIO()
    bar = Progress(10, "x", stream=quiet)
    bar.update(5)
    bar.close()
    assert quiet.getvalue() == ""                  # StringIO is not a terminal

    class Tty(io.StringIO):
        def isatty(self):
            return True
    tty = Tty()
    bar = Progress(10, "campaign", stream=tty)
    bar.update(10)
    assert "10/10 runs" in tty.getvalue()
    assert Progress(10, "x", enabled=False, stream=Tty()).enabled is False


def test_replay_commands_quote_and_repeat_set():
    cmds = check.replay_commands("my file.yaml", {"e": 0.5}, 17, 40.0)
    assert cmds["simulate"] == "verify simulate 'my file.yaml' --seed 17 --horizon 40 " \
                               "--set e=0.5"
    assert cmds["plot"].startswith("verify plot 'my file.yaml' --seed 17")


def test_workers_do_not_change_the_report(capsys):
    f = os.path.join(DATA, "checks_linear_unstable.yaml")
    reports = []
    for workers in ("1", "2"):
        code, out, _ = run(capsys, f, "--format", "json", "--samples", "40",
                           "--workers", workers)
        d = json.loads(out)
        for c in d["checks"]:
            c.pop("seconds", None)
        reports.append((code, d["checks"]))
    assert reports[0] == reports[1] and reports[0][0] == 1


@pytest.mark.slow
def test_robot_files_end_to_end(capsys):
    three = os.path.join(ROOT, "sims", "robot", "three_mode.yaml")
    code, out, _ = run(capsys, three, "--only", "mlf,zeno,convergence", "--samples",
                       "40", "--format", "json")
    d = json.loads(out)
    jsonschema.validate(d, SCHEMA)
    assert code == 0, [(c["check"], c["verdict"]) for c in d["checks"]]
    hard = os.path.join(ROOT, "sims", "robot", "hard_switching.yaml")
    code, out, _ = run(capsys, hard, "--only", "mlf,zeno", "--samples", "5")
    # the paper's hard switches fail both checks, as the file expects
    assert code == 0 and "chatter" in out and "switch_in" in out
    d_hard = {line.split()[0] for line in out.splitlines()
              if "fail (expected)" in line and line.split()[0] in ("mlf", "zeno")}
    assert d_hard == {"mlf", "zeno"}


# ------------------------------------------------------------------ verdict words:
# "fail" only when a property of the automaton is refuted; no certificate is no
# refutation; V-dot <= 0 proves Lyapunov stability, not asymptotic stability

class FakeLyapunov:
    def __init__(self, mode, verdict, prop="none", lasalle=None, certificate=None,
                 summary=None):
        self.mode, self.verdict = mode, verdict
        self.d = {"check": "lyapunov", "mode": mode, "verdict": verdict,
                  "property": prop, "lasalle": lasalle, "certificate": certificate or {}}
        self._summary = summary or f"lyapunov {mode}: {verdict} (x) [0.01 s]"

    def to_dict(self):
        return dict(self.d)

    def summary(self):
        return self._summary


def test_no_common_quadratic_lyapunov_function_is_not_a_refutation():
    from verify.report import counted_verdict
    common = FakeLyapunov("common(q1,q2)", "falsified",
                          certificate={"found": False, "dual_R": [[[1, 0], [0, 0]]]})
    q1 = FakeLyapunov("q1", "proved", "negative_definite")
    r = Report("pair", (q1, FakeLyapunov("q2", "proved", "negative_definite"), common))
    assert counted_verdict(common) == "unknown"
    assert r.verdict == "unknown" and r.exit_code == 3
    d = json.loads(r.to_json())
    jsonschema.validate(d, SCHEMA)
    c = d["checks"][2]
    assert c["verdict"] == "unknown" and c["analyzer_verdict"] == "falsified"
    assert c["refutes"] is False and c["stability"].startswith("no certificate")
    assert "FAIL" not in r.to_text() and "no certificate" in r.to_text()
    assert "| **unknown** | no certificate" in r.to_markdown()
    # a counterexample to a mode's V is still a refutation
    bad = FakeLyapunov("q1", "falsified", certificate={})
    r2 = Report("pair", (bad, common))
    assert r2.verdict == "fail" and r2.exit_code == 1
    assert counted_verdict(bad) == "falsified"


def test_stability_words_of_the_lyapunov_verdicts():
    from verify.report import stability_words
    semi = FakeLyapunov("q", "proved", "negative_semidefinite", lasalle="not shown: ...",
                        summary="lyapunov q: proved (negative semidefinite, sign "
                                "analysis); V-dot = -2*x**2; LaSalle not shown [0.01 s]")
    words = stability_words(semi.to_dict())
    assert "Lyapunov stability proved" in words
    assert "asymptotic stability not proved" in words
    ev = Report("a", (semi,))._rows()[0][3]
    assert ev.startswith("Lyapunov stability proved") and "LaSalle not shown" in ev
    shown = FakeLyapunov("q", "proved", "negative_semidefinite", lasalle="shown: ...")
    assert "asymptotic stability by LaSalle" in stability_words(shown.to_dict())
    definite = FakeLyapunov("q", "proved", "negative_definite")
    assert stability_words(definite.to_dict()).startswith("asymptotic stability proved")
    assert stability_words(FakeLyapunov("q", "unknown").to_dict()) is None
    assert stability_words({"check": "mlf", "verdict": "pass"}) is None


PAIR = """
    # Egerstedt's pair (tests/test_synthesis.py A1, A2): each mode stable, no common
    # quadratic Lyapunov function
    name: no-common-qlf
    state: [x1, x2]
    parameters: {eps: 0.1}
    modes:
      m1:
        flow: {x1: -eps*x1 + x2, x2: -2*x1 - eps*x2}
        lyapunov: 2*x1**2 + x2**2
      m2:
        flow: {x1: -eps*x1 + 2*x2, x2: -x1 - eps*x2}
        lyapunov: x1**2 + 2*x2**2
    transitions:
      - {from: m1, to: m2, when: x1*x2 > 0}
      - {from: m2, to: m1, when: x1*x2 < 0}
    initial: {mode: m2, state: {x1: 0, x2: 1}}
    checks:
      lyapunov:
        domain: {x1: [-1, 1], x2: [-1, 1]}
        switched: common
"""


def test_switched_common_without_a_common_qlf_exits_3_not_1(capsys, tmp_path):
    f = tmp_path / "pair.yaml"
    f.write_text(textwrap.dedent(PAIR))
    code, out, _ = run(capsys, str(f), "--format", "json")
    d = json.loads(out)
    jsonschema.validate(d, SCHEMA)
    by_mode = {c["mode"]: c for c in d["checks"]}
    assert by_mode["m1"]["verdict"] == by_mode["m2"]["verdict"] == "proved"
    common = by_mode["common(m1,m2)"]
    assert common["analyzer_verdict"] == "falsified"        # the dual certificate
    assert "dual_R" in common["certificate"]
    assert common["verdict"] == "unknown" and common["refutes"] is False
    assert d["verdict"] == "unknown" and d["exit_code"] == 3 and code == 3
    code, out, _ = run(capsys, str(f))
    assert code == 3
    assert out.splitlines()[0].endswith("UNKNOWN")
    words = " ".join(out.split())            # the table wraps the evidence
    assert "no certificate: no common quadratic Lyapunov function exists" in words
    assert "stability under switching is not refuted" in words
    assert "exit status 3 (unknown)" in out


def test_semidefinite_vdot_says_lyapunov_stable_not_asymptotically(capsys, tmp_path):
    # x' = -x, y' = 0: V-dot = -2 x^2 <= 0; {x = 0} is a line of equilibria, so
    # LaSalle is not shown: stable, not asymptotically stable (true: y stays put)
    f = tmp_path / "semi.yaml"
    f.write_text(textwrap.dedent("""
        name: semi
        state: [x, y]
        modes:
          q: {flow: {x: -x, y: 0}, lyapunov: x**2 + y**2}
        initial: {mode: q, state: {x: 1, y: 1}}
        checks:
          lyapunov: {domain: {x: [-1, 1], y: [-1, 1]}}
    """))
    code, out, _ = run(capsys, str(f), "--format", "json")
    d = json.loads(out)
    (q,) = [c for c in d["checks"] if c["mode"] == "q"]
    assert q["verdict"] == "proved" and q["property"] == "negative_semidefinite"
    assert q["lasalle"].startswith("not shown")
    assert "Lyapunov stability proved" in q["stability"]
    assert "asymptotic stability not proved" in q["stability"]
    assert code == 0
    _, text, _ = run(capsys, str(f))
    words = " ".join(text.split())           # the table wraps the evidence
    assert "Lyapunov stability proved (V-dot <= 0); asymptotic stability not proved" \
        in words


def test_no_stability_words_when_the_domain_is_no_neighbourhood():
    from verify.report import stability_words
    d = FakeLyapunov("q", "proved", "negative_definite").to_dict()
    d["notes"] = ["degenerate domain: x in [0.5, 0.5] is not a neighbourhood of the "
                  "equilibrium, so no stability follows"]
    assert stability_words(d) is None
