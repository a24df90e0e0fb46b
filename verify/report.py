"""The report of ``verify check``: one verdict per check, as text, Markdown or JSON.

Every analyzer returns a frozen result with ``verdict``, ``to_dict()`` (JSON-ready,
``check`` naming the analyzer) and ``summary()``.  :class:`Report` combines them:
the overall verdict is "fail" when any check refuted its property (verdict "fail" or
"falsified"), else "unknown" when any is undecided, else "pass"; the exit status is
1, 3 and 0 respectively (docs/checks.md).  The JSON layout is documented by
docs/report.schema.json.
"""
from __future__ import annotations

__all__ = ["Report", "UnavailableResult", "REFUTED", "UNDECIDED", "PASSED",
           "overall_verdict", "exit_code", "jsonable", "SCHEMA_VERSION"]

import json
import math
import textwrap
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

#: Version of the JSON layout (docs/report.schema.json).
SCHEMA_VERSION = 1
REFUTED = frozenset({"fail", "falsified"})
UNDECIDED = frozenset({"unknown"})
PASSED = frozenset({"pass", "proved"})
#: Width of wrapped explanations in the text report.
TEXT_WIDTH = 88
#: Longest evidence shown in a table cell (the JSON keeps everything).
EVIDENCE_LIMIT = 240


@dataclass(frozen=True)
class UnavailableResult:
    """A check that could not run (analyzer missing or failed): verdict unknown."""

    check: str
    reason: str
    mode: str | None = None
    verdict: str = "unknown"

    def to_dict(self) -> dict:
        return {"check": self.check, "mode": self.mode, "verdict": self.verdict,
                "method": "none", "explanation": self.reason}

    def summary(self) -> str:
        return f"{self.check}: unknown -- {self.reason}"


def overall_verdict(verdicts: Sequence[str]) -> str:
    """"fail" if any refuted, "unknown" if any undecided (or none ran), else "pass"."""
    if any(v in REFUTED for v in verdicts):
        return "fail"
    if not verdicts or any(v not in PASSED for v in verdicts):
        return "unknown"
    return "pass"


def exit_code(verdict: str) -> int:
    """0 pass, 1 fail, 3 unknown (DESIGN.md)."""
    return {"pass": 0, "fail": 1}.get(verdict, 3)


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars/arrays as Python values and non-finite floats as None."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if math.isfinite(x) else None
    if x is None or isinstance(x, (str, int, bool)):
        return x
    return str(x)


def _subject(d: dict) -> str:
    if d.get("mode"):
        return str(d["mode"])
    if d.get("modes"):
        return ",".join(map(str, d["modes"]))
    return "-"


def _evidence(result, limit: int | None = None) -> str:
    text = result.summary()
    d = result.to_dict()
    head = f"{d.get('check', '')} {_subject(d)}: {result.verdict}"
    if " -- " in text:
        text = text.split(" -- ", 1)[1]
    elif text.startswith(head):
        text = text[len(head):].lstrip(" :;,-") or text
    if limit is not None and len(text) > limit:
        text = text[:limit - 3].rstrip() + "..."
    return text


def _replays(d: dict) -> list[str]:
    out = []
    for key in ("first_violation", "first_incomplete", "worst"):
        v = d.get(key)
        if isinstance(v, dict) and isinstance(v.get("replay"), dict):
            out.append(f"{key.replace('_', ' ')}: " + v["replay"]["simulate"])
            if "plot" in v["replay"]:
                out.append(" " * (len(key) + 2) + v["replay"]["plot"])
    return out


@dataclass(frozen=True)
class Report:
    """All check results of one automaton.

    automaton : its name; source : the file; results : check results in report
    order; campaigns : what was simulated (runs, seconds, workers, horizon);
    seconds : wall time of the whole check.
    """

    automaton: str
    results: tuple
    source: str = ""
    campaigns: tuple = ()
    seconds: float = 0.0
    notes: tuple = field(default_factory=tuple)

    @property
    def verdict(self) -> str:
        return overall_verdict([r.verdict for r in self.results])

    @property
    def exit_code(self) -> int:
        return exit_code(self.verdict)

    # ------------------------------------------------------------ dict / JSON
    def to_dict(self) -> dict:
        return jsonable({
            "schema_version": SCHEMA_VERSION, "automaton": self.automaton,
            "file": self.source, "verdict": self.verdict, "exit_code": self.exit_code,
            "checks": [r.to_dict() for r in self.results],
            "simulation": {"campaigns": list(self.campaigns)},
            "notes": list(self.notes), "seconds": self.seconds})

    def to_json(self, indent: int | None = 1) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False) + "\n"

    # ------------------------------------------------------------ text
    def _rows(self, limit: int | None = EVIDENCE_LIMIT) -> list[tuple[str, str, str, str]]:
        return [(r.to_dict().get("check", "?"), _subject(r.to_dict()), r.verdict,
                 _evidence(r, limit)) for r in self.results]

    def to_text(self) -> str:
        head = (f"{self.automaton}" + (f" ({self.source})" if self.source else "")
                + f": {self.verdict.upper()}")
        rows = [("check", "subject", "verdict", "evidence")] + self._rows()
        w = [max(len(r[i]) for r in rows) for i in range(3)]
        lines = [head, ""]
        for k, r in enumerate(rows):
            first = f"{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:<{w[2]}}  "
            ev = textwrap.wrap(r[3], max(30, TEXT_WIDTH - len(first))) or [""]
            lines.append(first + ev[0])
            lines.extend(" " * len(first) + e for e in ev[1:])
            if k == 0:
                lines.append("-" * min(TEXT_WIDTH, len(first) + max(len(x[3])
                                                                     for x in rows)))
        for r in self.results:
            d = r.to_dict()
            expl = d.get("explanation") or ""
            if isinstance(d.get("counterexample"), dict):
                expl = (expl + " Counterexample: " + ", ".join(
                    f"{k} = {v:.6g}" if isinstance(v, (int, float)) else f"{k} = {v}"
                    for k, v in d["counterexample"].items()) + ".").strip()
            if not expl and not _replays(d):
                continue
            lines += ["", f"{d.get('check', '?')} {_subject(d)}: {r.verdict}"]
            lines += ["  " + s for s in textwrap.wrap(expl, TEXT_WIDTH - 2)]
            lines += ["  replay " + s for s in _replays(d)]
        lines += ["", self._footer()]
        return "\n".join(lines) + "\n"

    def _footer(self) -> str:
        sims = "; ".join(f"{c['runs']} run{'' if c['runs'] == 1 else 's'} x {c['horizon']:g} s in {c['seconds']:.1f} s"
                         + (f" ({c['workers']} workers)" if c.get("workers", 1) > 1
                            else "") for c in self.campaigns)
        return (f"exit status {self.exit_code} ({self.verdict}); {self.seconds:.1f} s"
                + (f"; simulated {sims}" if sims else ""))

    # ------------------------------------------------------------ markdown
    def to_markdown(self) -> str:
        def cell(s: str) -> str:
            return str(s).replace("|", "\\|").replace("\n", " ")
        lines = [f"# `verify check` {self.automaton}", "",
                 f"**Verdict: {self.verdict}** (exit status {self.exit_code})"
                 + (f" -- `{self.source}`" if self.source else ""), "",
                 "| check | subject | verdict | evidence |", "|---|---|---|---|"]
        for c, s, v, e in self._rows():
            lines.append(f"| {cell(c)} | {cell(s)} | **{cell(v)}** | {cell(e)} |")
        for r in self.results:
            d = r.to_dict()
            lines += ["", f"## {d.get('check', '?')} {_subject(d)}: {r.verdict}", ""]
            if d.get("method"):
                lines += [f"*Method:* {d['method']}", ""]
            if d.get("explanation"):
                lines += [d["explanation"], ""]
            if isinstance(d.get("counterexample"), dict):
                lines += ["*Counterexample:* " + ", ".join(
                    f"{k} = {v:.6g}" if isinstance(v, (int, float)) else f"{k} = {v}"
                    for k, v in d["counterexample"].items()), ""]
            reps = _replays(d)
            if reps:
                lines += ["Replay:", "", "```sh"]
                lines += [x.split(": ", 1)[-1].strip() for x in reps]
                lines += ["```"]
        lines += ["", self._footer()]
        return "\n".join(lines) + "\n"
