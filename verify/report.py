"""The report of ``verify check``: one verdict per check, as text, Markdown or JSON.

Every analyzer returns a frozen result with ``verdict``, ``to_dict()`` (JSON-ready,
``check`` naming the analyzer) and ``summary()``.  :class:`Report` combines them:
the overall verdict is "fail" when any check refuted a property of the automaton
(verdict "fail" or "falsified"), else "unknown" when any is undecided, else "pass"; the
exit status is 1, 3 and 0 respectively (docs/checks.md).  The JSON layout is documented
by docs/report.schema.json.

A "falsified" that refutes only the existence of a *certificate* -- the exact dual
certificate of ``switched: common`` proves that no common quadratic Lyapunov function
exists, not that the switched system is unstable -- is no refutation: it counts, and is
reported, as "unknown" with the evidence "no certificate: ..." (the analyzer's own word
is kept as ``analyzer_verdict`` in the JSON).  See :func:`counted_verdict`.

Lyapunov results also get, in words, what they prove about stability
(:func:`stability_words`): V-dot < 0 proves asymptotic stability; V-dot <= 0 proves
Lyapunov stability only, asymptotic stability only with LaSalle shown.
"""
from __future__ import annotations

__all__ = ["Report", "UnavailableResult", "REFUTED", "UNDECIDED", "PASSED",
           "overall_verdict", "exit_code", "jsonable", "SCHEMA_VERSION",
           "counted_verdict", "refutes_property", "stability_words", "NO_CERTIFICATE"]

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


#: Evidence of a result that only shows that no certificate (of a given form) exists.
NO_CERTIFICATE = "no certificate"
#: Notes of a lyapunov result after which a proof says nothing about stability (the
#: domain is no neighbourhood of the equilibrium).
_NO_STABILITY = ("no stability follows", "not a neighbourhood", "lies outside its domain")


def refutes_property(d: dict) -> bool:
    """Whether a refuting result (verdict fail/falsified, as a ``to_dict()``) refutes a
    property of the automaton, rather than the existence of a certificate.

    Not a refutation: a result that says so (``"refutes": false``), and the lyapunov
    check's ``switched: common`` result with its dual certificate: no common quadratic
    Lyapunov function exists, which does not make the switched system unstable
    (docs/checks.md).  Everything else that is fail/falsified is a refutation (a
    counterexample to the file's V, a non-Hurwitz linear mode, an MLF violation, ...).
    """
    if d.get("verdict") not in REFUTED:
        return False
    if d.get("refutes") is False:
        return False
    if d.get("check") == "lyapunov":
        mode = str(d.get("mode") or "")
        cert = d.get("certificate") if isinstance(d.get("certificate"), dict) else {}
        if mode.startswith("common(") or "dual_R" in cert:
            return False
    return True


def counted_verdict(result) -> str:
    """The verdict a result counts as in the overall verdict (and is reported as):
    its own, except a "falsified" that refutes only a certificate: "unknown"."""
    v = result.verdict
    if v in REFUTED and not refutes_property(result.to_dict()):
        return "unknown"
    return v


def stability_words(d: dict) -> str | None:
    """What a lyapunov result (``to_dict()``) proves about stability, in words; None
    for other checks and for results that prove nothing."""
    if d.get("check") != "lyapunov":
        return None
    mode = str(d.get("mode") or "")
    verdict, prop = d.get("verdict"), d.get("property")
    if verdict in REFUTED and not refutes_property(d):
        return (f"{NO_CERTIFICATE}: no common quadratic Lyapunov function exists "
                "(exact dual certificate); stability under switching is not refuted, "
                "only undecided")
    if verdict != "proved" or mode.startswith(("common(", "multiple(")):
        return None
    notes = " ".join(map(str, d.get("notes") or ())) + " " + " ".join(
        map(str, d.get("obstacles") or ()))
    if any(w in notes for w in _NO_STABILITY):
        return None        # e.g. a degenerate box: V's properties, but no stability
    if prop == "negative_definite":
        return "asymptotic stability proved (V > 0, V-dot < 0 on the domain)"
    if prop == "negative_semidefinite":
        lasalle = str(d.get("lasalle") or "")
        if lasalle.startswith("shown"):
            return ("Lyapunov stability proved (V-dot <= 0); asymptotic stability by "
                    "LaSalle (the largest invariant set in {V-dot = 0} is the "
                    "equilibrium)")
        return ("Lyapunov stability proved (V-dot <= 0); asymptotic stability not "
                "proved (LaSalle not shown)")
    return None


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
    words = stability_words(d)
    said = text.lower()
    if words and words.lower() not in said and not (
            NO_CERTIFICATE not in words and ("asymptotic stab" in said or
                                            "lyapunov stab" in said)):
        text = f"{words}; {text}"      # first: the table truncates long evidence
    if limit is not None and len(text) > limit:
        text = text[:limit - 3].rstrip() + "..."
    return text


def _check_dict(result) -> dict:
    """A result's JSON object: its ``to_dict()``, with the verdict it counts as (the
    analyzer's own kept as ``analyzer_verdict`` when they differ) and ``stability``
    (:func:`stability_words`) for lyapunov results."""
    d = dict(result.to_dict())
    counted = counted_verdict(result)
    if counted != d.get("verdict", result.verdict):
        d["analyzer_verdict"] = d.get("verdict", result.verdict)
        d["verdict"] = counted
        d["refutes"] = False
    words = stability_words(result.to_dict())
    if words:
        d["stability"] = words
    return d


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
        return overall_verdict([counted_verdict(r) for r in self.results])

    @property
    def exit_code(self) -> int:
        return exit_code(self.verdict)

    # ------------------------------------------------------------ dict / JSON
    def to_dict(self) -> dict:
        return jsonable({
            "schema_version": SCHEMA_VERSION, "automaton": self.automaton,
            "file": self.source, "verdict": self.verdict, "exit_code": self.exit_code,
            "checks": [_check_dict(r) for r in self.results],
            "simulation": {"campaigns": list(self.campaigns)},
            "notes": list(self.notes), "seconds": self.seconds})

    def to_json(self, indent: int | None = 1) -> str:
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False) + "\n"

    # ------------------------------------------------------------ text
    def _rows(self, limit: int | None = EVIDENCE_LIMIT) -> list[tuple[str, str, str, str]]:
        return [(r.to_dict().get("check", "?"), _subject(r.to_dict()), counted_verdict(r),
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
            lines += ["", f"{d.get('check', '?')} {_subject(d)}: {counted_verdict(r)}"]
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
            lines += ["", f"## {d.get('check', '?')} {_subject(d)}: {counted_verdict(r)}", ""]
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
