"""``verify check``: run the analyzers a file's ``checks`` section asks for.

The section is validated here (unknown keys with a did-you-mean, wrong types and
values: :class:`hybrid.ModelError` naming file, line and field -> exit status 2).
Monte-Carlo checks that use the same runs (same first seed and horizon) share one
campaign (:mod:`verify.campaign`): each consumes the first ``samples`` runs.  A file
without a ``checks`` section runs the defaults: lyapunov when a mode has a Lyapunov
candidate, zeno over the simulation horizon, and mlf when the file also has a
scenario (docs/checks.md).

A section may say which outcome is expected (``expect: fail``, for zeno also
``expect: zeno`` or ``chatter``; docs/checks.md, Expected verdicts): the key is read
and validated here and removed before the analyzers see the section
(:func:`split_expectations`); :mod:`verify.report` compares the outcome.

The module is callable: ``verify.check(path, ...)`` is :func:`verify.api.check`, the
one entry point of the command line and of Python (``from verify import check`` keeps
giving this module, with :func:`plan_checks` and :func:`run_checks`).
"""
from __future__ import annotations

__all__ = ["CHECK_NAMES", "Plan", "plan_checks", "run_checks", "main", "replay_commands",
           "split_expectations", "EXPECT_KEY", "expect_values"]

import difflib
import math
import multiprocessing
import shlex
import sys
import time
import types
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import nullcontext
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any, Iterable, Mapping

from hybrid import CompiledAutomaton, HybridAutomaton, ModelError, compile_automaton
from hybrid.expr import parse_guard
from hybrid.limits import MAX_SAMPLES

from . import convergence as _conv
from . import mlf as _mlf
from . import zeno as _zeno
from .campaign import quiet_worker_signals, run_campaign, signals_blocked
from .checkpoint import Checkpoint
from .cluster import DaskSession
from .report import EXPECT_VERDICTS, ZENO_KINDS, Report, UnavailableResult
from .stats import SPRT
from .usage import InvalidArgument

CHECK_NAMES = ("lyapunov", "mlf", "zeno", "convergence")

#: Option keys of each check (lyapunov's own are validated by verify.lyapunov).
MLF_KEYS = ("samples", "horizon", "seed", "confidence", "modes", "relax", "rtol", "atol",
            "per_step", "sprt")
SPRT_KEYS = ("target", "indifference", "alpha", "beta")
ZENO_KEYS = ("samples", "horizon", "seed", "window", "min_jumps", "structural")
CONVERGENCE_KEYS = ("mode", "target", "samples", "horizon", "seed", "domain",
                    "go_to_goal")
GO_TO_GOAL_KEYS = ("distance", "heading", "vmax", "k2", "k3")
#: Run the lyapunov analyzer in a helper process while the campaigns simulate.
LYAPUNOV_IN_BACKGROUND = True
#: Hard limit of that process: this many seconds plus FACTOR x its per-mode budget
#: (``checks.lyapunov.seconds``) per analysed mode; then it is stopped -> unknown.
LYAPUNOV_HARD_SECONDS = 60.0
LYAPUNOV_HARD_FACTOR = 10.0
#: Address-space cap of that process (bytes).
LYAPUNOV_MEMORY_BYTES = 12 * 2**30
#: Default samples per Monte-Carlo check.
DEFAULT_SAMPLES = {"mlf": 1000, "zeno": 1, "convergence": 200}


# ------------------------------------------------------------------ validation
class _Section:
    """Typed reads of one ``checks.<name>`` mapping, errors with file:line."""

    def __init__(self, automaton: HybridAutomaton, path: str, raw: Any,
                 keys: tuple[str, ...]):
        self.a, self.path = automaton, path
        if raw is None:
            raw = {}
        if not isinstance(raw, Mapping):
            raise self.error(f"expected a mapping of options ({', '.join(keys)}), got "
                             f"{_kind(raw)}", "")
        for key in raw:
            if key not in keys:
                hint = difflib.get_close_matches(str(key), keys, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                raise self.error(f"unknown option {key!r}{tip} (options: "
                                 f"{', '.join(keys)})", str(key))
        self.raw = raw

    def error(self, message: str, key: str) -> ModelError:
        field_ = f"{self.path}.{key}" if key else self.path
        return ModelError(message, self.a.span(field_), field_)

    def has(self, key: str) -> bool:
        return key in self.raw and self.raw[key] is not None

    def integer(self, key: str, default: int, minimum: int | None = None,
                maximum: int | None = None) -> int:
        if not self.has(key):
            return default
        v = self.raw[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or \
                (isinstance(v, float) and not v.is_integer()):
            raise self.error(f"expected an integer, got {_kind(v)} {v!r}", key)
        v = int(v)
        if minimum is not None and v < minimum:
            raise self.error(f"expected an integer >= {minimum}, got {v}", key)
        if maximum is not None and v > maximum:
            raise self.error(f"expected an integer <= {maximum:,} (the documented "
                             f"maximum; docs/FORMAT.md, Limits), got {v:,}", key)
        return v

    def number(self, key: str, default: float | None, *, low: float | None = None,
               high: float | None = None, open_low: bool = False,
               open_high: bool = False) -> float | None:
        if not self.has(key):
            return default
        v = self.raw[key]
        if isinstance(v, str):
            try:
                v = float(v)          # YAML 1.1 reads 1e-6 as a string
            except ValueError:
                raise self.error(f"expected a number, got the text {v!r}", key) from None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.error(f"expected a finite number, got {_kind(v)} {v!r}", key)
        v = float(v)
        if low is not None and (v < low or (open_low and v == low)):
            raise self.error(f"expected a number {'>' if open_low else '>='} {low:g}, "
                             f"got {v:g}", key)
        if high is not None and (v > high or (open_high and v == high)):
            raise self.error(f"expected a number {'<' if open_high else '<='} {high:g}, "
                             f"got {v:g}", key)
        return v

    def boolean(self, key: str, default: bool) -> bool:
        if not self.has(key):
            return default
        v = self.raw[key]
        if not isinstance(v, bool):
            raise self.error(f"expected true or false, got {_kind(v)} {v!r}", key)
        return v

    def text(self, key: str, default: str | None = None) -> str | None:
        if not self.has(key):
            return default
        v = self.raw[key]
        if isinstance(v, bool) or not isinstance(v, (str, int, float)):
            raise self.error(f"expected a text, got {_kind(v)}", key)
        return str(v)

    def mode_list(self, key: str, default: tuple[str, ...], need_lyapunov: bool
                  ) -> tuple[str, ...]:
        if not self.has(key):
            return default
        v = self.raw[key]
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, (list, tuple)) or not v:
            raise self.error("expected a list of mode names, e.g. [q1, q2]", key)
        out = []
        for name in v:
            out.append(self.mode_name(str(name), key, need_lyapunov))
        return tuple(out)

    def mode_name(self, name: str, key: str, need_lyapunov: bool = False) -> str:
        modes = self.a.mode_names
        if name not in modes:
            hint = difflib.get_close_matches(name, modes, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise self.error(f"no mode named {name!r}{tip} (modes: {', '.join(modes)})",
                             key)
        if need_lyapunov and self.a.mode(name).lyapunov is None:
            raise self.error(f"mode {name!r} has no lyapunov candidate (modes with one: "
                             f"{', '.join(_lyapunov_modes(self.a)) or 'none'})", key)
        return name

    def sub(self, key: str, keys: tuple[str, ...]) -> "_Section | None":
        if not self.has(key):
            return None
        return _Section(self.a, f"{self.path}.{key}", self.raw[key], keys)


def _kind(v: Any) -> str:
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, Mapping):
        return "a mapping"
    if isinstance(v, (list, tuple)):
        return "a list"
    if isinstance(v, str):
        return "a text"
    if isinstance(v, (int, float)):
        return "a number"
    return type(v).__name__


def _lyapunov_modes(a: HybridAutomaton) -> tuple[str, ...]:
    return tuple(m.name for m in a.modes if m.lyapunov is not None)


# ------------------------------------------------------------------ the plan
@dataclass(frozen=True)
class Plan:
    """What ``verify check`` will run: options per check (None: not run)."""

    lyapunov: bool
    mlf: _mlf.MLFOptions | None
    zeno: _zeno.ZenoOptions | None
    convergence: _conv.ConvergenceOptions | None
    names: tuple[str, ...]
    defaults_used: bool = False
    #: Expected outcomes, ``(check, mode or None, value)``: the ``expect`` keys.
    expect: tuple[tuple[str, str | None, str], ...] = ()


def parse_only(only: str | Iterable[str] | None) -> tuple[str, ...] | None:
    """The checks of ``only`` (comma-separated text or names), in the given order.

    Raises
    ------
    verify.usage.InvalidArgument
        Not a text or list of texts, empty, or an unknown check (with a suggestion).
    """
    if only is None:
        return None
    if isinstance(only, str):
        names = tuple(s.strip() for s in only.split(","))
    elif isinstance(only, Iterable) and not isinstance(only, (bytes, Mapping)):
        names = tuple(only)
        bad = [n for n in names if not isinstance(n, str)]
        if bad:
            raise InvalidArgument("only", only, f"expected check names (texts), got "
                                  f"{type(bad[0]).__name__} {bad[0]!r}; checks: "
                                  f"{', '.join(CHECK_NAMES)}")
        names = tuple(n.strip() for n in names)
    else:
        raise InvalidArgument("only", only, "expected a comma-separated text or a list "
                              f"of check names among {', '.join(CHECK_NAMES)}, got "
                              f"{type(only).__name__}")
    names = tuple(n for n in names if n)
    if not names:
        raise InvalidArgument("only", only, "expected at least one check among "
                              f"{', '.join(CHECK_NAMES)} (leave it out to run the "
                              "file's checks)")
    for n in names:
        if n not in CHECK_NAMES:
            hint = difflib.get_close_matches(n, CHECK_NAMES, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise InvalidArgument("only", only, f"unknown check {n!r}{tip} (checks: "
                                  f"{', '.join(CHECK_NAMES)})")
    return tuple(dict.fromkeys(names))


# ------------------------------------------------------------------ expectations
#: The key of a ``checks.<name>`` section that gives the expected outcome.
EXPECT_KEY = "expect"
#: Verdict words of the lyapunov analyzer, accepted as ``expect`` values there.
_LYAPUNOV_WORDS = {"proved": "pass", "falsified": "fail"}


def expect_values(check: str) -> tuple[str, ...]:
    """The values ``checks.<check>.expect`` accepts."""
    extra = {"zeno": ZENO_KINDS, "lyapunov": tuple(_LYAPUNOV_WORDS)}.get(check, ())
    return EXPECT_VERDICTS + tuple(extra)


def _expect_value(a: HybridAutomaton, check: str, value: Any, field_: str) -> str:
    allowed = expect_values(check)
    if isinstance(value, str) and value.strip() in allowed:
        return _LYAPUNOV_WORDS.get(value.strip(), value.strip())
    hint = difflib.get_close_matches(str(value), allowed, n=1)
    tip = f"; did you mean {hint[0]!r}?" if hint else ""
    got = f"the text {value!r}" if isinstance(value, str) else f"{_kind(value)} {value!r}"
    raise ModelError(f"expected one of {', '.join(allowed)}, got {got}{tip}",
                     a.span(field_), field_)


def split_expectations(a: HybridAutomaton) -> tuple[HybridAutomaton, tuple]:
    """``a`` without the ``expect`` keys of its ``checks`` sections, and the
    expectations as ``(check, mode or None, value)``.

    ``expect`` is a word (every result of the check), or for lyapunov also a mapping
    mode -> word (``switched`` for the switched-system result).  The analyzers validate
    their own sections and would refuse the key: they get the automaton without it.

    Raises
    ------
    ModelError
        A value that is not allowed (names the file, line and field, and the values
        allowed).
    """
    checks = a.checks or {}
    found: list[tuple[str, str | None, str]] = []
    stripped: dict[str, Any] = {}
    for name, section in checks.items():
        # (an unknown check is plan_checks' error, with its suggestion)
        if name not in CHECK_NAMES or not (isinstance(section, Mapping)
                                           and EXPECT_KEY in section):
            stripped[name] = section
            continue
        field_ = f"checks.{name}.{EXPECT_KEY}"
        value = section[EXPECT_KEY]
        if name == "lyapunov" and isinstance(value, Mapping):
            subjects = (*a.mode_names, "switched")
            for mode, word in value.items():
                if mode not in subjects:
                    hint = difflib.get_close_matches(str(mode), subjects, n=1)
                    tip = f"; did you mean {hint[0]!r}?" if hint else ""
                    raise ModelError(f"no mode named {mode!r}{tip} (expected a mode "
                                     f"name or 'switched': {', '.join(subjects)})",
                                     a.span(f"{field_}.{mode}"), f"{field_}.{mode}")
                found.append((name, str(mode), _expect_value(
                    a, name, word, f"{field_}.{mode}")))
        elif value is not None:
            if isinstance(value, Mapping):
                raise ModelError(f"expected one of {', '.join(expect_values(name))}, "
                                 "got a mapping (a mapping mode -> value is for the "
                                 "lyapunov check only)", a.span(field_), field_)
            found.append((name, None, _expect_value(a, name, value, field_)))
        rest = {k: v for k, v in section.items() if k != EXPECT_KEY}
        # An empty section means the defaults, as `zeno: {expect: zeno}` intends.
        stripped[name] = rest if rest else None
    if not found and len(stripped) == len(checks) and \
            all(stripped[k] is checks[k] for k in checks):
        return a, ()
    return replace(a, checks=MappingProxyType(stripped)), tuple(found)


def plan_checks(a: HybridAutomaton, *, only: str | Iterable[str] | None = None,
                samples: int | None = None, seed: int | None = None) -> Plan:
    """Validate ``a.checks`` and decide what to run.

    Parameters
    ----------
    a : HybridAutomaton
    only : the checks to run (comma-separated text or names; ``--only``), or None for
        the file's.
    samples, seed : overrides of every Monte-Carlo check's options (``--samples``,
        ``--seed``; validated by :func:`verify.api.check`).

    Raises
    ------
    ModelError
        A bad ``checks`` section (names the field and line).
    verify.usage.InvalidArgument
        A bad ``only``.
    """
    a, expect = split_expectations(a)
    checks = dict(a.checks or {})
    for key in checks:
        if key not in CHECK_NAMES:
            hint = difflib.get_close_matches(str(key), CHECK_NAMES, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ModelError(f"unknown check {key!r}{tip} (checks: "
                             f"{', '.join(CHECK_NAMES)})", a.span(f"checks.{key}"),
                             f"checks.{key}")
    selected = parse_only(only)
    defaults_used = not checks
    if selected is None:
        if checks:
            selected = tuple(n for n in CHECK_NAMES if n in checks)
        else:
            lyap = bool(_lyapunov_modes(a))
            selected = tuple(n for n, on in (("lyapunov", lyap), ("mlf", lyap and not
                                                                   a.scenario.empty),
                                              ("zeno", True)) if on)
    horizon0 = a.simulation.horizon
    mlf = zeno = conv = None
    if "mlf" in selected:
        s = _Section(a, "checks.mlf", checks.get("mlf"), MLF_KEYS)
        modes = _lyapunov_modes(a)
        mlf_modes = s.mode_list("modes", modes, need_lyapunov=True)
        if not mlf_modes:
            raise ModelError("the mlf check needs modes with a lyapunov candidate; no "
                             "mode has one", a.span("checks.mlf"), "checks.mlf")
        sp = s.sub("sprt", SPRT_KEYS)
        sprt = None
        if sp is not None:
            if not sp.has("target"):
                raise sp.error("sprt needs a target probability, e.g. {target: 0.01}", "")
            target = sp.number("target", None, low=0, high=1, open_low=True,
                               open_high=True)
            try:
                sprt = SPRT(target=target,
                            indifference=sp.number("indifference", None, low=0,
                                                   open_low=True),
                            alpha=sp.number("alpha", 0.05, low=0, high=0.5,
                                            open_low=True, open_high=True),
                            beta=sp.number("beta", 0.05, low=0, high=0.5, open_low=True,
                                           open_high=True))
            except ValueError as exc:
                raise sp.error(str(exc), "") from None
        mlf = _mlf.MLFOptions(
            modes=mlf_modes,
            samples=samples or s.integer("samples", DEFAULT_SAMPLES["mlf"], 1,
                                         MAX_SAMPLES),
            horizon=s.number("horizon", horizon0, low=0, open_low=True),
            seed=seed if seed is not None else s.integer("seed", 0),
            confidence=s.number("confidence", 0.95, low=0, high=1, open_low=True,
                                open_high=True),
            relax=s.number("relax", 0.0, low=0),
            rtol=s.number("rtol", _mlf.RTOL_CHECK, low=0),
            atol=s.number("atol", _mlf.ATOL_CHECK, low=0),
            per_step=s.integer("per_step", _mlf.PER_STEP, 1), sprt=sprt)
        if a.scenario.empty:
            mlf = replace(mlf, samples=1)
    if "zeno" in selected:
        s = _Section(a, "checks.zeno", checks.get("zeno"), ZENO_KEYS)
        zeno = _zeno.ZenoOptions(
            samples=samples or s.integer("samples", DEFAULT_SAMPLES["zeno"], 1,
                                         MAX_SAMPLES),
            horizon=s.number("horizon", horizon0, low=0, open_low=True),
            seed=seed if seed is not None else s.integer("seed", 0),
            window=s.number("window", None, low=0, open_low=True),
            min_jumps=s.integer("min_jumps", _zeno.CHATTER_JUMPS, 3),
            structural=s.boolean("structural", True))
        if a.scenario.empty:
            zeno = replace(zeno, samples=1)
        elif not samples and not s.has("samples"):
            # Sample the scenario, not one run (runs of other campaigns that end
            # Zeno-like are added in run_checks: _zeno.campaign_evidence).
            zeno = replace(zeno, samples=_zeno.SCENARIO_SAMPLES)
    if "convergence" in selected:
        s = _Section(a, "checks.convergence", checks.get("convergence"),
                     CONVERGENCE_KEYS)
        if not s.has("mode") or not s.has("target"):
            raise s.error("the convergence check needs a mode and a target, e.g. "
                          "{mode: GG, target: \"d <= dmin\"}", "")
        mode = s.mode_name(s.text("mode"), "mode")
        target = s.text("target")
        try:
            crossing = parse_guard(target, a.symbols).either
        except Exception as exc:  # noqa: BLE001 - the expression error's own message
            raise s.error(f"target {target!r}: {exc} (expected one comparison, e.g. "
                          f"\"d <= dmin\")", "target") from None
        if crossing:
            raise s.error(f"target {target!r}: `==` is a surface, not a set a run can "
                          "be in; expected one comparison with < <= > >=, e.g. "
                          "\"d <= dmin\"", "target")
        domain = None
        if s.has("domain"):
            raw = s.raw["domain"]
            if not isinstance(raw, Mapping):
                raise s.error("expected a mapping name: [low, high]", "domain")
            items = []
            known = set(a.state) | set(a.registers) | set(a.parameter_names)
            for name, rng in raw.items():
                if name not in known:
                    hint = difflib.get_close_matches(str(name), sorted(known), n=1)
                    tip = f"; did you mean {hint[0]!r}?" if hint else ""
                    raise s.error(f"unknown name {name!r}{tip}", f"domain.{name}")
                if (not isinstance(rng, (list, tuple)) or len(rng) != 2
                        or any(isinstance(x, bool) or not isinstance(x, (int, float))
                               for x in rng) or rng[0] > rng[1]):
                    raise s.error("expected [low, high] with low <= high",
                                  f"domain.{name}")
                items.append((str(name), float(rng[0]), float(rng[1])))
            domain = tuple(items)
        gtg = s.sub("go_to_goal", GO_TO_GOAL_KEYS)
        names = ConvergenceDefaults
        if gtg is not None:
            names = tuple(gtg.text(k, d) for k, d in zip(GO_TO_GOAL_KEYS,
                                                         ConvergenceDefaults))
        conv = _conv.ConvergenceOptions(
            mode=mode, target=target,
            samples=samples or s.integer("samples", DEFAULT_SAMPLES["convergence"], 1,
                                         MAX_SAMPLES),
            horizon=s.number("horizon", horizon0, low=0, open_low=True),
            seed=seed if seed is not None else s.integer("seed", 0),
            domain=domain, go_to_goal=names)
        if a.scenario.empty:
            conv = replace(conv, samples=1)
    return Plan(lyapunov="lyapunov" in selected, mlf=mlf, zeno=zeno, convergence=conv,
                names=selected, defaults_used=defaults_used,
                expect=tuple(e for e in expect if e[0] in selected))


ConvergenceDefaults = _conv.ConvergenceOptions(mode="", target="").go_to_goal


# ------------------------------------------------------------------ running
def _exact(value: float) -> str:
    """Short text of a number that reads back as exactly the same float."""
    short = f"{float(value):g}"
    return short if float(short) == float(value) else repr(float(value))


def replay_commands(path: str, overrides: Mapping[str, float], seed: int | None,
                    horizon: float) -> dict[str, str]:
    """The commands that replay one run: its trace and its plot."""
    sets = "".join(f" --set {shlex.quote(f'{k}={_exact(v)}')}" for k, v in overrides.items())
    where = shlex.quote(path)
    seed_text = f" --seed {seed}" if seed is not None else ""
    tail = f"{seed_text} --horizon {_exact(horizon)}{sets}"
    return {"simulate": f"verify simulate {where}{tail}",
            "plot": f"verify plot {where}{tail}"}


def _lyapunov_analyzer():
    """(lyapunov_options, check_lyapunov) or None when verify.lyapunov is missing."""
    try:
        from . import lyapunov as _lyap  # noqa: PLC0415 - heavy (cvxpy): import on use
        return _lyap.lyapunov_options, _lyap.check_lyapunov
    except ImportError:
        return None


_UNAVAILABLE = ("analyzer not available (verify.lyapunov could not be imported)")


def _lyapunov_results(a: HybridAutomaton, options: Any) -> tuple:
    analyzer = _lyapunov_analyzer()
    if analyzer is None:
        return (UnavailableResult("lyapunov", _UNAVAILABLE),)
    try:
        return tuple(analyzer[1](a, options))
    except ModelError:
        raise
    except Exception as exc:  # noqa: BLE001 - reported, not hidden
        return (UnavailableResult("lyapunov", f"analyzer failed: "
                                  f"{type(exc).__name__}: {exc}"),)


_BACKGROUND: dict[str, Any] = {}


def _background_job() -> tuple:
    return _lyapunov_results(_BACKGROUND["automaton"], _BACKGROUND["options"])


class _Lyapunov:
    """The lyapunov check, run in a forked helper process while the campaigns run
    (it needs no simulation); in this process when fork is unavailable or the
    results cannot be sent back."""

    def __init__(self, a: HybridAutomaton, background: bool):
        self.a = a
        analyzer = _lyapunov_analyzer()
        self.options = analyzer[0](a) if analyzer else None   # ModelError -> exit 2
        self.pool = self.future = None
        self.results = None
        if analyzer is None:
            self.results = (UnavailableResult("lyapunov", _UNAVAILABLE),)
        elif background and "fork" in multiprocessing.get_all_start_methods():
            _BACKGROUND.update(automaton=a, options=self.options)
            ctx = multiprocessing.get_context("fork")
            self.pool = ProcessPoolExecutor(max_workers=1, mp_context=ctx,
                                            initializer=_limit_memory)
            with signals_blocked():            # the helper is forked in here
                self.future = self.pool.submit(_background_job)
            self.started = time.perf_counter()

    def hard_limit(self) -> float:
        """Seconds after which the analysis process is stopped, whatever it is doing
        (symbolic steps have no clock of their own)."""
        n = len(self.options.modes) if self.options.modes is not None else len(self.a.modes)
        return LYAPUNOV_HARD_SECONDS + LYAPUNOV_HARD_FACTOR * self.options.seconds * \
            (n + (self.options.switched != "none"))

    def collect(self) -> tuple:
        if self.results is not None:
            return self.results
        if self.future is not None:
            limit = self.hard_limit()
            stopped = False
            try:
                left = max(0.0, limit - (time.perf_counter() - self.started))
                self.results = self.future.result(timeout=left)
            except ModelError:
                raise
            except TimeoutError:
                stopped = True
                self.results = (UnavailableResult("lyapunov", (
                    f"the analysis did not finish within its hard limit of {limit:.0f} s "
                    "and was stopped (the symbolic steps on this file are too "
                    "expensive); simplify V or the flow, or analyse fewer modes")),)
            except BrokenProcessPool:
                stopped = True
                self.results = (UnavailableResult("lyapunov", (
                    "the analysis process died (it exceeded its memory limit of "
                    f"{LYAPUNOV_MEMORY_BYTES / 2**30:.0f} GiB?); simplify V or the "
                    "flow")),)
            except KeyboardInterrupt:
                stopped = True                 # not waiting for the analysis to end
                raise
            except Exception:  # noqa: BLE001 - e.g. unpicklable results: run here
                self.results = None
            finally:
                if stopped:
                    self.stop()
                else:
                    self.pool.shutdown(wait=True)
                _BACKGROUND.clear()
        if self.results is None:
            self.results = _lyapunov_results(self.a, self.options)
        return self.results

    def stop(self) -> None:
        """Kill the helper process (past its limit, or when the check is interrupted)."""
        if self.pool is None:
            return
        for proc in list((getattr(self.pool, "_processes", None) or {}).values()):
            proc.kill()
        self.pool.shutdown(wait=False, cancel_futures=True)
        _BACKGROUND.clear()


def _limit_memory() -> None:
    """Cap the analysis process's address space (a MemoryError there, not a machine
    brought to its knees); Ctrl-C is for the main process, which stops this one."""
    quiet_worker_signals()
    try:
        import resource  # noqa: PLC0415 - POSIX only
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        cap = LYAPUNOV_MEMORY_BYTES if hard == resource.RLIM_INFINITY else \
            min(hard, LYAPUNOV_MEMORY_BYTES)
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    except (ImportError, ValueError, OSError):
        pass


def _analyse(a: HybridAutomaton, plan: Plan, compiled: CompiledAutomaton,
             lyap: "_Lyapunov | None", *, path: str, overrides: dict[str, float],
             workers: int, progress: bool | None, checkpoint: Checkpoint | None,
             cluster: DaskSession | None = None) -> tuple[list, list[dict]]:
    """The campaigns and the analyzers of :func:`run_checks`: (results per check,
    the report's campaign records); ``cluster``: the campaigns run on its workers."""
    results = []
    consumers: list[tuple[str, Any, Any]] = []
    if plan.mlf is not None:
        consumers.append(("mlf", _mlf.MLFConsumer(plan.mlf), plan.mlf))
    if plan.zeno is not None:
        consumers.append(("zeno", _zeno.ZenoConsumer(plan.zeno), plan.zeno))
    if plan.convergence is not None:
        consumers.append(("convergence", _conv.ConvergenceConsumer(plan.convergence),
                          plan.convergence))
    # Group consumers by the runs they use: (first seed, horizon).
    scenario = not a.scenario.empty
    groups: dict[tuple, list] = {}
    for name, consumer, opts in consumers:
        key = (opts.seed if scenario else None, opts.horizon)
        groups.setdefault(key, []).append((name, consumer, opts))
    records: dict[str, tuple] = {}
    campaign_seconds: dict[str, float] = {}
    campaigns = []
    for (seed, horizon), members in groups.items():
        label = "verify check " + "+".join(m[0] for m in members)
        res = run_campaign(compiled, [m[1] for m in members], seed=seed, horizon=horizon,
                           workers=cluster.workers if cluster else workers,
                           path=path or None, overrides=overrides,
                           progress=progress, label=label, checkpoint=checkpoint,
                           executor=cluster.executor if cluster else None)
        for (name, _, _), recs in zip(members, res.records):
            records[name] = recs
            campaign_seconds[name] = res.seconds
        campaigns.append({"checks": [m[0] for m in members], "runs": res.runs,
                          "seed": seed, "horizon": horizon, "record": res.record,
                          "seconds": res.seconds, "workers": res.workers})
        if res.scheduler is not None:
            # Only on a Dask cluster: a local run's report stays as it always was.
            campaigns[-1]["scheduler"] = res.scheduler
        if res.retried:
            # Only after a fault: an unfaulted report stays as it always was.
            campaigns[-1]["retried_chunks"] = list(res.retried)

    def replay_for(horizon):
        return lambda s: replay_commands(path or a.source, overrides, s, horizon)

    if plan.mlf is not None:
        t0 = time.perf_counter()
        r = _mlf.summarize(records["mlf"], plan.mlf if scenario else
                           replace(plan.mlf, seed=None), replay=replay_for(plan.mlf.horizon),
                           compiled=compiled)
        results.append(("mlf", (replace(r, seconds=campaign_seconds["mlf"]
                                        + time.perf_counter() - t0),)))
    if plan.zeno is not None:
        t0 = time.perf_counter()
        zeno_runs = list(records["zeno"])
        # Runs of the other campaigns that ended Zeno-like (zeno_instant, max_jumps)
        # are analysed too: the zeno verdict never contradicts them.
        for other, other_opts in (("mlf", plan.mlf), ("convergence", plan.convergence)):
            if other_opts is not None and other in records:
                zeno_runs += _zeno.campaign_evidence(
                    compiled, records[other], zeno_runs, plan.zeno,
                    horizon=other_opts.horizon, source=other)
        structural = (_zeno.structural_check(compiled, zeno_runs)
                      if plan.zeno.structural else None)
        r = _zeno.summarize(zeno_runs, plan.zeno, structural=structural,
                            replay=lambda s, h=plan.zeno.horizon: replay_for(h)(s))
        results.append(("zeno", (replace(r, seconds=campaign_seconds["zeno"]
                                         + time.perf_counter() - t0),)))
    if plan.convergence is not None:
        r = _conv.summarize(a, records["convergence"], plan.convergence,
                            replay=replay_for(plan.convergence.horizon),
                            seconds=campaign_seconds["convergence"])
        results.append(("convergence", (r,)))
    if lyap is not None:
        results.append(("lyapunov", lyap.collect()))
    return results, campaigns


def _cluster_session(scheduler: Any, workers: int, a: HybridAutomaton, plan: Plan):
    """The Dask session the campaigns run in (:class:`verify.cluster.DaskSession`,
    connected now), or a null context: no scheduler, or no Monte-Carlo check."""
    if scheduler is None or all(o is None for o in (plan.mlf, plan.zeno,
                                                    plan.convergence)):
        return nullcontext()
    return DaskSession(scheduler, workers, a)


def run_checks(a: HybridAutomaton, plan: Plan, *, path: str = "",
               overrides: Mapping[str, float] | None = None, workers: int = 1,
               progress: bool | None = None,
               compiled: CompiledAutomaton | None = None,
               checkpoint: Checkpoint | None = None, scheduler: Any = None) -> Report:
    """Run the planned checks and assemble the report.

    Parameters
    ----------
    a : HybridAutomaton (with ``--set`` applied)
    plan : Plan
    path, overrides : the file and ``--set`` values (replay commands, workers).
    workers : local processes for the campaigns.
    progress : progress bar on stderr (None: when stderr is a terminal).
    checkpoint : completed chunks of the campaigns are saved there, and those it has
        are not simulated again (:mod:`verify.checkpoint`).
    scheduler : a Dask scheduler's address, "local" or a ``distributed.Client``
        (:func:`verify.cluster.parse_scheduler`): the campaigns run on that cluster
        (:mod:`verify.cluster`; ``workers`` is then the size of a "local" one).

    Raises
    ------
    verify.campaign.CampaignInterrupted, verify.campaign.ChunkFailed
        See :func:`verify.campaign.run_campaign`; the lyapunov helper process is
        stopped first.
    """
    t_start = time.perf_counter()
    overrides = dict(overrides or {})
    a, _ = split_expectations(a)          # the analyzers validate their sections
    compiled = compiled or compile_automaton(a)
    lyap = _Lyapunov(a, LYAPUNOV_IN_BACKGROUND) if plan.lyapunov else None
    try:
        # (after the lyapunov helper is forked: no fork once the client's threads run)
        with _cluster_session(scheduler, workers, a, plan) as cluster:
            results, campaigns = _analyse(a, plan, compiled, lyap, path=path,
                                          overrides=overrides, workers=workers,
                                          progress=progress, checkpoint=checkpoint,
                                          cluster=cluster)
    except BaseException:
        # An interrupt or an error: the helper process must not outlive the check.
        if lyap is not None:
            lyap.stop()
        raise
    order = {n: k for k, n in enumerate(CHECK_NAMES)}
    flat = tuple(r for _, rs in sorted(results, key=lambda x: order[x[0]]) for r in rs)
    notes = ()
    if plan.defaults_used:
        notes = ("the file has no checks section: ran the defaults ("
                 + ", ".join(plan.names) + "; see docs/checks.md)",)
    return Report(automaton=a.name, results=flat, source=path or a.source,
                  campaigns=tuple(campaigns), seconds=time.perf_counter() - t_start,
                  notes=notes, expectations=plan.expect)


def main(args) -> int:
    """``verify check`` with an argparse namespace: :func:`verify.cli.cmd_check`."""
    from .cli import cmd_check  # noqa: PLC0415 - cli imports this module on use
    return cmd_check(args)


class _CallableModule(types.ModuleType):
    """This module, callable as :func:`verify.api.check` (``verify.check(path)``).

    ``verify.check`` is both this module (``import verify.check`` binds it) and the
    entry point: a function of that name would be replaced by the module whenever
    the module is imported."""

    def __call__(self, path_or_automaton, **options) -> Report:
        from .api import check  # noqa: PLC0415 - api imports this module
        return check(path_or_automaton, **options)

    @property
    def __signature__(self):           # inspect.signature(verify.check)
        import inspect  # noqa: PLC0415
        from .api import check  # noqa: PLC0415
        return inspect.signature(check)


sys.modules[__name__].__class__ = _CallableModule
