"""docs/report.schema.json describes every field of the JSON report.

The published schema lets objects grow (consumers ignore fields they do not know);
here every object the schema lists properties for is closed
(``unevaluatedProperties: false``, JSON Schema 2020-12, which sees the fields the
per-check ``if``/``then`` branches describe), so a field the report writes and the
schema does not describe fails the test.  Objects the schema marks
``additionalProperties: true`` (evidence such as a zeno run or a certificate) stay
open.
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest

import verify
from verify.report import Report, UnavailableResult

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"
SCHEMA = json.loads((ROOT / "docs" / "report.schema.json").read_text())
#: Fragments applied through ``allOf``/``then`` of ``$defs/check``: closed there.
FRAGMENTS = ("lyapunov", "mlf", "zeno", "convergence")


def closed(schema: dict) -> dict:
    """A copy of the schema where every object with ``properties`` and no explicit
    ``additionalProperties`` admits no other field."""
    out = copy.deepcopy(schema)

    def walk(node, fragment=False):
        if isinstance(node, dict):
            if "properties" in node and "additionalProperties" not in node \
                    and not fragment:
                node["unevaluatedProperties"] = False
            for key, value in node.items():
                if key == "$defs":
                    for name, sub in value.items():
                        walk(sub, fragment=name in FRAGMENTS)
                elif key == "properties":
                    for sub in value.values():
                        walk(sub)
                elif key != "if":             # a condition, not a description
                    walk(value)
            return
        if isinstance(node, list):
            for item in node:
                walk(item)

    walk(out)
    return out


VALIDATOR = jsonschema.Draft202012Validator(closed(SCHEMA))


def errors_of(document: dict) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}"
            for e in VALIDATOR.iter_errors(document)]


def test_the_schemas_are_valid_2020_12():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)
    jsonschema.Draft202012Validator.check_schema(closed(SCHEMA))


def test_the_closed_schema_refuses_an_undescribed_field():
    d = {"schema_version": 1, "automaton": "a", "verdict": "pass", "exit_code": 0,
         "checks": [{"check": "zeno", "verdict": "pass", "kind": "none",
                     "zeno_time": None, "jumps": 0, "surprise": 1}]}
    assert errors_of(d) == ["checks/0: Unevaluated properties are not allowed "
                            "('surprise' was unexpected)"]
    del d["checks"][0]["surprise"]
    assert errors_of(d) == []
    d["checks"][0]["verdict"] = "proved"      # zeno verdicts are pass/fail/unknown
    assert errors_of(d) and not jsonschema.Draft202012Validator(SCHEMA).is_valid(d)


class CommonRefuted:
    """The certificate-only "falsified" of ``switched: common`` (no common quadratic
    Lyapunov function): written as unknown with analyzer_verdict and refutes."""

    mode, verdict, check = "common(q1,q2)", "falsified", "lyapunov"

    def to_dict(self):
        return {"check": "lyapunov", "mode": self.mode, "verdict": "falsified",
                "property": "none", "method": "dual certificate", "vdot": None,
                "certificate": {"found": False, "dual_R": [[[1, 0], [0, 0]]]},
                "explanation": "no common quadratic Lyapunov function"}

    def summary(self):
        return "lyapunov common(q1,q2): falsified -- no common P"


REPORTS = {
    # lyapunov falsified with a counterexample, mlf with a V-dot violation, expected
    "wrong_candidate": lambda: verify.check(DATA / "expect" / "wrong_candidate.yaml"),
    # zeno without jumps, an unexpected pass
    "decay_expect_zeno": lambda: verify.check(DATA / "expect" / "decay_expect_zeno.yaml"),
    # convergence with a certified bound, certificates and a worst entry
    "convergence": lambda: verify.check(DATA / "checks_decay.yaml", samples=3),
    # what the analyzers cannot write on these files; a campaign that lost a worker,
    # and one on a Dask cluster
    "made_up": lambda: Report("made-up", (
        UnavailableResult("lyapunov", "analyzer not available"), CommonRefuted()),
        source="x.yaml", notes=("a note",), campaigns=(
            {"checks": ["mlf"], "runs": 4000, "seed": 0, "horizon": 2.0,
             "record": "dense", "seconds": 1.5, "workers": 2,
             "retried_chunks": [1000, 2000]},
            {"checks": ["zeno"], "runs": 20, "seed": 7, "horizon": 2.0,
             "record": "jumps", "seconds": 0.5, "workers": 8,
             "scheduler": "tcp://127.0.0.1:8786"})),
}


@pytest.mark.parametrize("name", sorted(REPORTS))
def test_reports_follow_the_schema(name):
    report = REPORTS[name]()
    document = json.loads(report.to_json())
    assert errors_of(document) == []
    assert document["exit_code"] == report.exit_code
    expected = {"wrong_candidate": (0, ["falsified", "fail"]),
                "decay_expect_zeno": (1, ["pass"]),
                "convergence": (0, ["pass"]),
                "made_up": (3, ["unknown", "unknown"])}[name]
    assert (document["exit_code"], [c["verdict"] for c in document["checks"]]) == \
        expected
    if name == "wrong_candidate":
        lyap, mlf = document["checks"]
        assert lyap["counterexample"] == {"x": 0.5, "y": 0.5}
        assert mlf["first_violation"]["test"] == "vdot"
        assert all(c["expectation_met"] for c in document["checks"])
    if name == "convergence":
        (c,) = document["checks"]
        assert c["certified_by"] == "linear" and c["bound_kind"] == "certified"
        assert any(x["used"] for x in c["certificates"])
    if name == "made_up":
        assert document["checks"][1]["analyzer_verdict"] == "falsified"
        assert document["checks"][1]["refutes"] is False
        assert document["simulation"]["campaigns"][0]["retried_chunks"] == [1000, 2000]
        assert document["simulation"]["campaigns"][1]["scheduler"] == \
            "tcp://127.0.0.1:8786"
        assert "(8 workers of the Dask scheduler tcp://127.0.0.1:8786)" in \
            report.to_text()
