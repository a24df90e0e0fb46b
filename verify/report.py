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

**Expected outcomes** (``checks.<name>.expect``, docs/checks.md): a result whose
counted verdict is the expected one (for zeno: a fail of the expected kind) counts as
passed and is shown "fail (expected)"; any other outcome counts as failed and is shown
with what was expected, e.g. "pass (expected fail)".  :class:`CheckOutcome` is one
result with its expectation (``Report.checks``).
"""
from __future__ import annotations

__all__ = ["Report", "UnavailableResult", "CheckOutcome", "REFUTED", "UNDECIDED",
           "PASSED", "overall_verdict", "exit_code", "jsonable", "SCHEMA_VERSION",
           "counted_verdict", "refutes_property", "stability_words", "NO_CERTIFICATE",
           "EXPECT_VERDICTS", "ZENO_KINDS", "outcome_of"]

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
#: Values of ``checks.<name>.expect`` for every check, and the zeno kinds it may
#: also name (a zeno fail of that kind).
EXPECT_VERDICTS = ("pass", "fail", "unknown")
ZENO_KINDS = ("zeno", "chatter", "zeno_instant")
_PASS_FAIL = {"proved": "pass", "falsified": "fail"}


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


@dataclass(frozen=True)
class CheckOutcome:
    """One check result of a report with its expected outcome.

    Attributes
    ----------
    check, subject : the analyzer (``"zeno"``) and the mode (mlf: its modes, joined
        by commas; None when the check has no mode, e.g. zeno).
    verdict : the verdict the result counts as (:func:`counted_verdict`).
    expected : ``checks.<check>.expect`` for this result, or None.
    met : whether the outcome is the expected one (None without an expectation).
    result : the analyzer's result (``to_dict()``, ``summary()``, its fields).
    """

    check: str
    subject: str | None
    verdict: str
    expected: str | None = None
    met: bool | None = None
    result: Any = field(default=None, repr=False, compare=False)

    @property
    def counts_as(self) -> str:
        """The verdict in the overall verdict: pass when the expectation is met, fail
        when it is not, else :attr:`verdict`."""
        if self.met is None:
            return self.verdict
        return "pass" if self.met else "fail"

    @property
    def label(self) -> str:
        """The report's verdict cell: ``fail``, ``fail (expected)``,
        ``pass (expected fail)``."""
        if self.met is None:
            return self.verdict
        return f"{self.verdict} (expected)" if self.met else \
            f"{self.verdict} (expected {self.expected})"

    @property
    def got(self) -> str:
        """What came, in the words of an expectation (``fail (chatter)`` for zeno)."""
        d = self.result.to_dict() if self.result is not None else {}
        if self.check == "zeno" and self.verdict == "fail" and d.get("kind"):
            return f"fail ({d['kind']})"
        return self.verdict

    def unmet_text(self) -> str:
        """Why an unmet expectation counts as failed ("" when met or none)."""
        if self.met is not False:
            return ""
        return (f"expected {self.expected} (checks.{self.check}.expect), got "
                f"{self.got}: counted as failed")

    def to_dict(self) -> dict:
        """The JSON object of the result (see docs/report.schema.json)."""
        d = _check_dict(self.result)
        if self.expected is not None:
            d["expected"] = self.expected
            d["expectation_met"] = bool(self.met)
        return d


def _expected_for(result, expectations) -> str | None:
    d = result.to_dict()
    check, mode = d.get("check"), d.get("mode")
    switched = isinstance(mode, str) and mode.startswith(("common(", "multiple("))
    whole = None
    for c, subject, value in expectations:
        if c != check:
            continue
        if subject is None:
            whole = value
        elif subject == mode or (subject == "switched" and switched):
            return value
    return whole


def outcome_of(result, expectations: Sequence[tuple] = ()) -> CheckOutcome:
    """A result with its expectation: ``expectations`` are ``(check, mode or None,
    value)`` as :func:`verify.check.split_expectations` gives them (a mode's own
    expectation before the check's)."""
    d = result.to_dict()
    verdict = counted_verdict(result)
    expected = _expected_for(result, expectations)
    met = None
    if expected is not None:
        got = _PASS_FAIL.get(verdict, verdict)
        if expected in ZENO_KINDS:
            met = got == "fail" and d.get("kind") == expected
        else:
            met = got == _PASS_FAIL.get(expected, expected)
    subject = d.get("mode")
    if subject is None and d.get("modes"):          # mlf: the modes it checked
        subject = ",".join(map(str, d["modes"]))
    return CheckOutcome(check=str(d.get("check", getattr(result, "check", "?"))),
                        subject=None if subject is None else str(subject),
                        verdict=verdict,
                        expected=expected, met=met, result=result)


def overall_verdict(verdicts: Sequence[str]) -> str:
    """"fail" if any refuted, "unknown" if any undecided (or none ran), else "pass"."""
    if any(v in REFUTED for v in verdicts):
        return "fail"
    if not verdicts or any(v not in PASSED for v in verdicts):
        return "unknown"
    return "pass"


def exit_code(verdict: str) -> int:
    """0 pass, 1 fail, 3 unknown (docs/checks.md)."""
    return {"pass": 0, "fail": 1}.get(verdict, 3)


def _pool_words(campaign: dict) -> str:
    """The footer's words on a campaign's workers (and Dask ``scheduler``) and the
    chunks run again after a worker process died (``retried_chunks``, docs/checks.md,
    Long campaigns)."""
    workers = campaign.get("workers", 1)
    if campaign.get("scheduler"):
        words = [f"{workers} worker{'' if workers == 1 else 's'} of the Dask scheduler "
                 f"{campaign['scheduler']}"]
    else:
        words = [f"{workers} workers"] if workers > 1 else []
    retried = campaign.get("retried_chunks") or ()
    if retried:
        words.append(f"{len(retried)} chunk{'' if len(retried) == 1 else 's'} re-run "
                     f"after a worker process died, first seeds "
                     f"{', '.join(map(str, retried))}")
    return f" ({'; '.join(words)})" if words else ""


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


def _point(values: dict) -> str:
    return ", ".join(f"{k} = {v:.6g}" if isinstance(v, (int, float)) else f"{k} = {v}"
                     for k, v in values.items())


def _flat(value: Any) -> str:
    """A certificate's nested fields on one line: ``key: value; key: (...)``."""
    if isinstance(value, dict):
        return "; ".join(f"{k}: " + (f"({_flat(v)})" if isinstance(v, dict) else
                                     _flat(v)) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ", ".join(_flat(v) for v in value)
    return str(value)


def _lyapunov_markdown(d: dict) -> list[str]:
    """The evidence of a Lyapunov result as a Markdown list: V, V-dot, what was
    proved of each, the domain, the certificate, LaSalle, the counterexample."""
    items = []
    if d.get("lyapunov"):
        items.append(f"V = `{d['lyapunov']}`")
    if d.get("vdot"):
        items.append(f"V-dot = `{d['vdot']}`")
    if d.get("coordinates"):
        items.append(f"coordinates: {d['coordinates']}")
    if d.get("positive_definite"):
        items.append(f"V positive definite: {d['positive_definite']}")
    if d.get("property"):
        items.append(f"V-dot: {str(d['property']).replace('_', ' ')} proved"
                     if d["property"] != "none" else "V-dot: no sign proved")
    if d.get("domain"):
        items.append("domain: " + ", ".join(
            f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in d["domain"].items()))
    if d.get("equilibrium"):
        items.append(f"equilibrium: {_point(d['equilibrium'])}")
    if d.get("certificate"):
        items.append(f"certificate: {_flat(d['certificate'])}")
    if d.get("lasalle"):
        items.append(f"LaSalle: {d['lasalle']}")
    if isinstance(d.get("counterexample"), dict):
        of = "V" if d.get("counterexample_of") == "V" else "V-dot"
        value = d.get("v_at_counterexample") if of == "V" else \
            d.get("vdot_at_counterexample")
        at = f" ({of} = {value:.6g} there)" if isinstance(value, (int, float)) else ""
        items.append(f"**counterexample** of {of}: {_point(d['counterexample'])}{at}")
    items += [f"tried: {t}" for t in d.get("tried") or ()]
    items += [f"note: {n}" for n in d.get("notes") or ()]
    items += [f"obstacle: {n}" for n in d.get("obstacles") or ()]
    return [f"- {i}" for i in items] + ([""] if items else [])


def _replays(d: dict) -> list[str]:
    out = []
    for key in ("first_violation", "first_incomplete", "worst"):
        v = d.get(key)
        if isinstance(v, dict) and isinstance(v.get("replay"), dict):
            out.append(f"{key.replace('_', ' ')}: " + v["replay"]["simulate"])
            if "plot" in v["replay"]:
                out.append(" " * (len(key) + 2) + v["replay"]["plot"])
    return out


@dataclass(frozen=True, repr=False)
class Report:
    """All check results of one automaton (what :func:`verify.check` returns).

    Attributes
    ----------
    automaton : str
        The automaton's name.
    results : tuple
        The analyzers' results in report order (:attr:`checks` pairs each with its
        expected outcome).
    source : str
        The file.
    campaigns : tuple of dict
        What was simulated (runs, seconds, workers, horizon).
    seconds : float
        Wall time of the whole check.
    notes : tuple of str
    expectations : tuple of (check, mode or None, value)
        The files' ``expect`` keys (:func:`verify.check.split_expectations`).

    A notebook shows the Markdown table (``_repr_markdown_``); ``print(report)``
    the text report.
    """

    automaton: str
    results: tuple
    source: str = ""
    campaigns: tuple = ()
    seconds: float = 0.0
    notes: tuple = field(default_factory=tuple)
    expectations: tuple = ()

    @property
    def checks(self) -> tuple[CheckOutcome, ...]:
        """Every result with its verdict and expected outcome, in report order."""
        return tuple(outcome_of(r, self.expectations) for r in self.results)

    def outcome(self, result) -> CheckOutcome:
        """The :class:`CheckOutcome` of one of :attr:`results`."""
        return outcome_of(result, self.expectations)

    @property
    def verdict(self) -> str:
        """"pass", "fail" or "unknown" (expected outcomes count as passed)."""
        return overall_verdict([o.counts_as for o in self.checks])

    @property
    def exit_code(self) -> int:
        """The exit status of ``verify check``: 0 pass, 1 fail, 3 unknown."""
        return exit_code(self.verdict)

    def __repr__(self) -> str:
        shown = ", ".join(f"{o.check}{'[' + o.subject + ']' if o.subject else ''}: "
                          f"{o.label}" for o in self.checks)
        return (f"<Report {self.automaton}: {self.verdict} (exit {self.exit_code}); "
                f"{shown or 'no checks'}>")

    def __str__(self) -> str:
        return self.to_text()

    def _repr_markdown_(self) -> str:
        return self.to_markdown()

    # ------------------------------------------------------------ dict / JSON
    def to_dict(self) -> dict:
        """The JSON report as Python values (docs/report.schema.json)."""
        return jsonable({
            "schema_version": SCHEMA_VERSION, "automaton": self.automaton,
            "file": self.source, "verdict": self.verdict, "exit_code": self.exit_code,
            "checks": [o.to_dict() for o in self.checks],
            "simulation": {"campaigns": list(self.campaigns)},
            "notes": list(self.notes), "seconds": self.seconds})

    def to_json(self, indent: int | None = 1) -> str:
        """The JSON report (``verify check --format json``); non-finite numbers are
        null."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False) + "\n"

    def render(self, format: str = "text") -> str:
        """The report as ``verify check --format`` writes it: "text", "markdown" or
        "json"."""
        formats = {"text": self.to_text, "markdown": self.to_markdown,
                   "json": self.to_json}
        if format not in formats:
            raise ValueError(f"format={format!r}: expected one of {', '.join(formats)}")
        return formats[format]()

    # ------------------------------------------------------------ text
    def _rows(self, limit: int | None = EVIDENCE_LIMIT) -> list[tuple[str, str, str, str]]:
        rows = []
        for o in self.checks:
            d = o.result.to_dict()
            evidence = _evidence(o.result, None)
            if o.met is False:
                evidence = f"{o.unmet_text()}; {evidence}"
            if limit is not None and len(evidence) > limit:
                evidence = evidence[:limit - 3].rstrip() + "..."
            rows.append((d.get("check", "?"), _subject(d), o.label, evidence))
        return rows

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
        for o in self.checks:
            d = o.result.to_dict()
            expl = d.get("explanation") or ""
            if isinstance(d.get("counterexample"), dict):
                expl = (expl + " Counterexample: " + _point(d["counterexample"])
                        + ".").strip()
            if o.met is False:
                expl = (o.unmet_text() + ". " + expl).strip()
            if not expl and not _replays(d):
                continue
            lines += ["", f"{d.get('check', '?')} {_subject(d)}: {o.label}"]
            lines += ["  " + s for s in textwrap.wrap(expl, TEXT_WIDTH - 2)]
            lines += ["  replay " + s for s in _replays(d)]
        lines += ["", self._footer()]
        return "\n".join(lines) + "\n"

    def _footer(self) -> str:
        sims = "; ".join(f"{c['runs']} run{'' if c['runs'] == 1 else 's'} x {c['horizon']:g} s in {c['seconds']:.1f} s"
                         + _pool_words(c) for c in self.campaigns)
        expected = [o.met for o in self.checks if o.met is not None]
        met = sum(expected)
        said = (f"; expected outcomes: {met} met, {len(expected) - met} not met"
                if expected else "")
        return (f"exit status {self.exit_code} ({self.verdict}){said}; "
                f"{self.seconds:.1f} s" + (f"; simulated {sims}" if sims else ""))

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
        for o in self.checks:
            d = o.result.to_dict()
            lines += ["", f"## {d.get('check', '?')} {_subject(d)}: {o.label}", ""]
            if o.met is False:
                lines += [f"**{o.unmet_text()}.**", ""]
            if d.get("method"):
                lines += [f"*Method:* {d['method']}", ""]
            if d.get("explanation"):
                lines += [d["explanation"], ""]
            if d.get("check") == "lyapunov":
                lines += _lyapunov_markdown(d)
            elif isinstance(d.get("counterexample"), dict):
                lines += ["*Counterexample:* " + _point(d["counterexample"]), ""]
            reps = _replays(d)
            if reps:
                lines += ["Replay:", "", "```sh"]
                lines += [x.split(": ", 1)[-1].strip() for x in reps]
                lines += ["```"]
        lines += ["", self._footer()]
        return "\n".join(lines) + "\n"
