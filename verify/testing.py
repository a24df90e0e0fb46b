"""Property-based testing of hybrid automata: hypothesis strategies and assertions.

Strategies (for ``@hypothesis.given``)::

    states(automaton, mode, domain=None)   # dict name -> value in the mode's domain box
    scenarios(automaton)                   # ScenarioValues drawn from the file's scenario
    seeded_scenarios(automaton)            # ScenarioValues of a run seed (replay: --seed)
    runs(automaton, horizon=None)          # Run: a simulated trace of a drawn scenario

Assertions (each raises ``AssertionError`` with the counterexample and the command
that replays it)::

    assert_lyapunov_decrease(automaton, mode, state)    # V-dot(state) < 0 (or <= tol)
    assert_mlf(run)                                      # Branicky's MLF condition
    assert_no_zeno(run)                                  # no Zeno, chatter, instant loop
    assert_converges(run, mode, target, bound)           # time to the target <= bound

``automaton`` is a path to an automaton file, a :class:`hybrid.HybridAutomaton` or a
:class:`hybrid.CompiledAutomaton`.  Files are loaded and compiled once (a small cache
keyed on the file's real path, content hash and overrides; automaton objects are
cached by identity).  Strategies are lazy: nothing is loaded before the first draw.

Shrinking gives simple counterexamples: every value is a bounded ``st.floats`` (no NaN,
no infinity), which hypothesis shrinks towards 0 when the range contains it and
otherwise towards the simplest round number of the range (integers first, then short
fractions); ``choice`` shrinks to its first value.  See docs/testing.md.
"""
from __future__ import annotations

__all__ = [
    "ScenarioValues", "Run", "NamedValues", "states", "scenarios", "seeded_scenarios",
    "runs", "simulate_run", "assert_lyapunov_decrease", "assert_mlf", "assert_no_zeno",
    "assert_converges", "lyapunov_rate", "state_domain", "load_automaton",
    "compile_cached", "replay_commands", "simulation_settings", "DEFAULT_HALF_WIDTH",
    "LYAPUNOV_TOL", "MAX_SEED",
]

import collections
import functools
import hashlib
import math
import os
import shlex
from dataclasses import dataclass, field, replace
from typing import Any, Iterator, Mapping, Sequence

import numpy as np
import sympy
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from hybrid import (CompiledAutomaton, HybridAutomaton, ModelError, Trace,
                    compile_automaton, load, sample_scenario, simulate)
from hybrid.expr import NUMPY_FUNCTIONS, parse_guard
from hybrid.model import TIME, symbol

#: Half width of the box of a variable the lyapunov check gives no domain (around its
#: equilibrium, default 0) -- the same default as the analyzer (docs/lyapunov.md).
DEFAULT_HALF_WIDTH = 1.0
#: Default tolerance of :func:`assert_lyapunov_decrease` (absolute, on V-dot).
LYAPUNOV_TOL = 1e-9
#: Largest run seed drawn by :func:`seeded_scenarios`.
MAX_SEED = 2**32 - 1
#: Tolerance of "observed time exceeds the bound" [s] (as verify.convergence).
TIME_TOL = 1e-7
#: Relative tolerance when checking that a command-line replay reproduces a run.
REPLAY_RTOL = 1e-12
#: Automata kept compiled (per object identity) and files kept loaded.
CACHE_SIZE = 32


# ====================================================================== values
class NamedValues(Mapping[str, float]):
    """A read-only mapping name -> value, in a fixed order.

    numpy sees it as the row ``[[v1, v2, ...]]`` (shape (1, n)), so a
    :class:`ScenarioValues`' ``state`` can be passed as ``initial_state`` of
    :func:`hybrid.simulate` directly.
    """

    __slots__ = ("_items",)

    def __init__(self, items: Mapping[str, float] | Sequence[tuple[str, float]] = ()):
        pairs = items.items() if isinstance(items, Mapping) else items
        object.__setattr__(self, "_items", tuple((str(k), float(v)) for k, v in pairs))

    def __setattr__(self, name, value):  # pragma: no cover - read-only
        raise AttributeError("NamedValues is read-only")

    def __getitem__(self, key: str) -> float:
        for k, v in self._items:
            if k == key:
                return v
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __hash__(self) -> int:
        return hash(self._items)

    def __eq__(self, other) -> bool:
        if isinstance(other, Mapping):
            return dict(self._items) == dict(other)
        return NotImplemented

    def __array__(self, dtype=None, copy=None):
        return np.array([[v for _, v in self._items]], dtype=dtype or float)

    def __repr__(self) -> str:
        return "{" + ", ".join(f"{k!r}: {_num(v)}" for k, v in self._items) + "}"

    def __reduce__(self):
        return (NamedValues, (self._items,))


def _num(v: float) -> str:
    """A float as short as it round-trips (1.0 -> 1.0, 0.1 -> 0.1)."""
    return repr(float(v))


@dataclass(frozen=True)
class ScenarioValues:
    """One drawn scenario: the initial state and the drawn parameters.

    state : every state variable (state order), the file's initial state with the
        scenario's draws; as an array it is the (1, d) row ``simulate`` expects.
    parameters : the parameters drawn from the scenario (others keep the file's
        values, derived ones follow).
    seed : the run seed the values were drawn with (:func:`seeded_scenarios`), or
        None for values drawn by hypothesis (:func:`scenarios`).

    ``hybrid.simulate(c, initial_state=s.state, parameters=s.parameters)`` simulates
    it; so does :meth:`simulate`.
    """

    state: NamedValues
    parameters: NamedValues
    seed: int | None = None

    def simulate_kwargs(self) -> dict:
        """Keyword arguments of :func:`hybrid.simulate` for this one run."""
        kw: dict[str, Any] = {"initial_state": np.asarray(self.state),
                              "parameters": {k: np.array([v])
                                             for k, v in self.parameters.items()}}
        if self.seed is not None:
            kw["seeds"] = [self.seed]
        return kw

    def simulate(self, automaton, **options):
        """Simulate this scenario (``options`` as :func:`hybrid.simulate`);
        returns the :class:`hybrid.BatchResult` of one run."""
        ctx = _context(automaton)
        return simulate(ctx.compiled, **self.simulate_kwargs(), **options)

    def __repr__(self) -> str:
        seed = f", seed={self.seed}" if self.seed is not None else ""
        return f"ScenarioValues(state={self.state!r}, parameters={self.parameters!r}{seed})"

    def _repr_pretty_(self, p, cycle) -> None:   # hypothesis' falsifying examples
        p.text(repr(self))


@dataclass(frozen=True)
class Run:
    """A simulated run drawn by :func:`runs`: the trace, what produced it, and where
    it comes from (for replay commands).  Attributes of the trace (``segments``,
    ``jumps``, ``status``, ``t_final``, ``mode_final``, ``x_final`` ...) are
    available on the run itself.
    """

    trace: Trace
    scenario: ScenarioValues
    horizon: float
    compiled: CompiledAutomaton = field(repr=False, compare=False)
    source: str | None = None

    @property
    def automaton(self) -> HybridAutomaton:
        return self.compiled.automaton

    def __getattr__(self, name: str):
        if name.startswith("__") or name in ("trace", "scenario", "compiled"):
            raise AttributeError(name)
        return getattr(self.trace, name)

    def replay(self) -> list[str]:
        """Commands (or a Python call) that replay this run."""
        return replay_commands(self)

    def __repr__(self) -> str:
        return (f"Run({self.scenario!r}, horizon={_num(self.horizon)}, "
                f"status={self.trace.status.value}, t_final={self.trace.t_final:.6g}, "
                f"jumps={self.trace.n_jumps})")

    def _repr_pretty_(self, p, cycle) -> None:   # hypothesis' falsifying examples
        p.text(repr(self))


# ====================================================================== caches
class _Context:
    """An automaton, its compiled form (lazily) and the file it comes from."""

    def __init__(self, automaton: HybridAutomaton, path: str | None,
                 compiled: CompiledAutomaton | None = None):
        self.automaton = automaton
        self.path = path
        self._compiled = compiled
        self.cache: dict = {}

    @property
    def compiled(self) -> CompiledAutomaton:
        if self._compiled is None:
            self._compiled = compile_automaton(self.automaton)
            _remember(self._compiled, self)     # the same context from the compiled
        return self._compiled


@functools.lru_cache(maxsize=CACHE_SIZE)
def _file_context(real: str, digest: str, overrides: tuple, shown: str) -> _Context:
    a = load(shown, overrides=dict(overrides) or None)
    return _Context(a, shown)


_OBJECTS: "collections.OrderedDict[int, tuple[Any, _Context]]" = collections.OrderedDict()


def _remember(obj, ctx: _Context) -> None:
    _OBJECTS[id(obj)] = (obj, ctx)
    while len(_OBJECTS) > CACHE_SIZE:
        _OBJECTS.popitem(last=False)


def _digest(path: str) -> str:
    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return ""          # load() raises the ModelError naming the file


def _source_path(a: HybridAutomaton) -> str | None:
    return a.source if a.source and os.path.isfile(a.source) else None


def _context(x, overrides: Mapping[str, float] | None = None) -> _Context:
    """The cached context of a path, a HybridAutomaton or a CompiledAutomaton."""
    if isinstance(x, _Context):
        return x
    if isinstance(x, (Run,)):
        return _context(x.compiled)
    if isinstance(x, (str, os.PathLike)):
        shown = os.fspath(x)
        key = tuple(sorted((str(k), float(v)) for k, v in (overrides or {}).items()))
        return _file_context(os.path.realpath(shown), _digest(shown), key, shown)
    if overrides:
        raise TypeError("overrides are only accepted with a path; use "
                        "automaton.with_parameters(...) for an automaton object")
    if isinstance(x, (HybridAutomaton, CompiledAutomaton)):
        hit = _OBJECTS.get(id(x))
        if hit is not None and hit[0] is x:
            _OBJECTS.move_to_end(id(x))
            return hit[1]
        if isinstance(x, CompiledAutomaton):
            ctx = _Context(x.automaton, _source_path(x.automaton), x)
        else:
            ctx = _Context(x, _source_path(x))
        _remember(x, ctx)
        return ctx
    raise TypeError(f"expected a path, a HybridAutomaton or a CompiledAutomaton, got "
                    f"{type(x).__name__}")


def load_automaton(automaton, overrides: Mapping[str, float] | None = None
                   ) -> HybridAutomaton:
    """The :class:`hybrid.HybridAutomaton` of a path (loaded once per file content and
    overrides), of a compiled automaton, or the automaton itself."""
    return _context(automaton, overrides).automaton


def compile_cached(automaton, overrides: Mapping[str, float] | None = None
                   ) -> CompiledAutomaton:
    """The :class:`hybrid.CompiledAutomaton` of a path or automaton, compiled once."""
    return _context(automaton, overrides).compiled


def simulation_settings(max_examples: int = 20, **kwargs) -> settings:
    """Hypothesis settings for tests that simulate: no deadline, no too-slow health
    check (a simulation per example is slow by hypothesis' standards), few examples,
    and no ``explain`` phase (it re-runs a failing example ~100 times to report which
    lines only failing examples run: tens of seconds of simulation, little news).

    Use as a decorator: ``@simulation_settings(max_examples=10)``; other keywords
    are passed to :class:`hypothesis.settings`.
    """
    kwargs.setdefault("deadline", None)
    kwargs.setdefault("suppress_health_check", [HealthCheck.too_slow,
                                                HealthCheck.data_too_large])
    kwargs.setdefault("phases", tuple(p for p in Phase if p is not Phase.explain))
    return settings(max_examples=max_examples, **kwargs)


# ====================================================================== strategies
def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    lo, hi = float(lo), float(hi)
    if lo == hi:
        return st.just(lo)
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


def _value(a: HybridAutomaton, expr) -> float:
    vals = {symbol(n): v for n, v in a.parameter_dict.items()}
    e = expr if isinstance(expr, sympy.Basic) else sympy.sympify(expr)
    return float(sympy.N(a.expand(e).xreplace(vals)))


def state_domain(automaton, mode: str, domain: Mapping[str, Sequence[float]] | None = None
                 ) -> dict[str, tuple[float, float]]:
    """The box :func:`states` draws from: name -> (low, high).

    Every state variable, from the lyapunov check's domain of ``mode``
    (``checks.lyapunov.domain`` then ``domains.<mode>``), else
    [x* - DEFAULT_HALF_WIDTH, x* + DEFAULT_HALF_WIDTH] around the check's equilibrium
    (default 0), the analyzer's own default; plus the registers and ``t`` to which
    that domain gives a range.  ``domain`` overrides names one by one.
    """
    from . import lyapunov as _lyap
    a = load_automaton(automaton)
    a.mode_index(mode)                         # ModelError for an unknown mode
    options = _lyap.lyapunov_options(a)
    given = options.domain_for(mode)
    eq = options.equilibrium_for(mode)
    box: dict[str, tuple[float, float]] = {}
    for name in a.state:
        if name in given:
            box[name] = tuple(map(float, given[name]))
        else:
            c = _value(a, eq[name]) if name in eq else 0.0
            box[name] = (c - DEFAULT_HALF_WIDTH, c + DEFAULT_HALF_WIDTH)
    for name in (*a.registers, "t"):
        if name in given:
            box[name] = tuple(map(float, given[name]))
    for name, bounds in (domain or {}).items():
        if name not in a.state and name not in a.registers and name != "t":
            raise ValueError(f"domain: {name!r} is not a state variable, register or t "
                             f"of {a.name} (state: {', '.join(a.state)})")
        lo, hi = (float(b) for b in bounds)
        if not lo <= hi:
            raise ValueError(f"domain: {name}: expected [low, high] with low <= high, "
                             f"got [{lo}, {hi}]")
        box[name] = (lo, hi)
    return box


def states(automaton, mode: str, domain: Mapping[str, Sequence[float]] | None = None,
           *, invariant: bool = True) -> st.SearchStrategy[dict[str, float]]:
    """States of ``mode``: a dict of every state variable (plus the registers and
    ``t`` the lyapunov domain gives) drawn from :func:`state_domain`.

    With ``invariant`` (default) states outside the mode's invariant are rejected.
    The dict can be passed to :func:`assert_lyapunov_decrease` as it is.
    """
    def build():
        ctx = _context(automaton)
        box = state_domain(ctx.automaton, mode, domain)
        strategy = _ordered({n: _floats(lo, hi) for n, (lo, hi) in box.items()})
        q = ctx.automaton.mode_index(mode)
        if invariant and ctx.automaton.modes[q].invariant is not None:
            return strategy.filter(lambda s: _holds_invariant(ctx, q, s))
        return strategy
    return st.deferred(build)


@st.composite
def _ordered(draw, strategies: Mapping[str, st.SearchStrategy]) -> dict:
    """A dict of draws in the given key order (shown as a plain dict by hypothesis)."""
    return {name: draw(strategy) for name, strategy in strategies.items()}


def _holds_invariant(ctx: _Context, q: int, point: Mapping[str, float]) -> bool:
    t, X, R, P = _point_arrays(ctx, point)
    return bool(np.asarray(ctx.compiled.invariants[q](t, X, R, P))[0])


def _distribution(kind: str, args: Sequence[float]) -> st.SearchStrategy[float]:
    if kind == "uniform":
        lo, hi = sorted(args[:2])
        return _floats(lo, hi)
    if kind == "normal":
        mu, sigma = args[0], abs(args[1])
        return _floats(mu - 4 * sigma, mu + 4 * sigma)
    if kind == "choice":
        return st.sampled_from([float(v) for v in args])
    return st.just(float(args[0]))


def _scenario_values(ctx: _Context, drawn_p: Mapping[str, float],
                     drawn_x: Mapping[str, float], seed: int | None = None
                     ) -> ScenarioValues:
    c, a = ctx.compiled, ctx.automaton
    P = c.parameter_matrix(1, {k: np.array([v]) for k, v in drawn_p.items()} or None)
    X = c.initial_state(P)[:, 0].copy()
    for name, v in drawn_x.items():
        X[a.state.index(name)] = v
    return ScenarioValues(state=NamedValues(zip(a.state, X)),
                          parameters=NamedValues(drawn_p.items()), seed=seed)


def scenarios(automaton) -> st.SearchStrategy[ScenarioValues]:
    """Scenarios drawn like the file's ``scenario`` section, by hypothesis.

    ``uniform(a, b)`` -> floats in [a, b]; ``normal(mu, sigma)`` -> floats in
    [mu - 4 sigma, mu + 4 sigma]; ``choice(a, b, ...)`` -> one of the values;
    a plain value -> that value.  Distribution arguments are evaluated with the
    file's parameter values.  Without a scenario: the file's nominal initial state.
    """
    def build():
        ctx = _context(automaton)
        a = ctx.automaton
        nominal = {symbol(k): v for k, v in a.parameter_dict.items()}

        def args(d):
            return [float(sympy.N(x.xreplace(nominal))) for x in d.args]
        pars = _ordered({n: _distribution(d.kind, args(d))
                         for n, d in a.scenario.parameters})
        xs = _ordered({n: _distribution(d.kind, args(d)) for n, d in a.scenario.state})

        @st.composite
        def drawn(draw):
            return _scenario_values(ctx, draw(pars), draw(xs))
        return drawn()
    return st.deferred(build)


def seeded_scenarios(automaton, seeds: st.SearchStrategy[int] | None = None
                     ) -> st.SearchStrategy[ScenarioValues]:
    """Scenarios of run seeds: exactly the draws of ``verify check`` run ``seed``
    (:func:`hybrid.sample_scenario`), so a failing run replays with
    ``verify simulate FILE --seed S``.  Shrinks towards seed 0 (not towards simple
    values: use :func:`scenarios` for that)."""
    seeds = seeds if seeds is not None else st.integers(0, MAX_SEED)

    def build():
        ctx = _context(automaton)

        def of(seed: int) -> ScenarioValues:
            a = ctx.automaton
            draw = sample_scenario(ctx.compiled, [seed])
            return ScenarioValues(
                state=NamedValues(zip(a.state, draw.state[0])),
                parameters=NamedValues((k, v[0]) for k, v in draw.parameters.items()),
                seed=int(seed))
        @st.composite
        def drawn(draw):
            return of(draw(seeds))
        return drawn()
    return st.deferred(build)


def simulate_run(automaton, scenario: ScenarioValues | None = None,
                 horizon: float | None = None, record: str = "dense") -> Run:
    """Simulate one scenario (default: the file's nominal run) into a :class:`Run`."""
    ctx = _context(automaton)
    h = ctx.automaton.simulation.horizon if horizon is None else float(horizon)
    if scenario is None:
        scenario = _scenario_values(ctx, {}, {})
    res = simulate(ctx.compiled, horizon=h, record=record, **scenario.simulate_kwargs())
    return Run(trace=res.trace(0), scenario=scenario, horizon=h, compiled=ctx.compiled,
               source=ctx.path)


def runs(automaton, horizon: float | None = None, *,
         scenario: st.SearchStrategy[ScenarioValues] | None = None,
         record: str = "dense") -> st.SearchStrategy[Run]:
    """Simulated runs: a scenario drawn by ``scenario`` (default
    :func:`scenarios`), simulated up to ``horizon`` (default: the file's
    ``simulation.horizon``) with ``record`` ("dense" for :func:`assert_mlf`'s
    decrease test between step ends).  Each example simulates once: combine with
    :func:`simulation_settings`.
    """
    def build():
        ctx = _context(automaton)
        draws = scenario if scenario is not None else scenarios(ctx.compiled)

        @st.composite
        def simulated(draw):
            return simulate_run(ctx.compiled, draw(draws), horizon, record)
        return simulated()
    return st.deferred(build)


# ====================================================================== replay
def _close(x: float, y: float) -> bool:
    return x == y or (math.isfinite(x) and math.isfinite(y)
                      and abs(x - y) <= REPLAY_RTOL * max(1.0, abs(x), abs(y)))


def _numeric(a: HybridAutomaton, expr, values: Mapping) -> float:
    return float(sympy.N(a.expand(expr).xreplace(values)))


def _initial_of(a: HybridAutomaton) -> tuple[np.ndarray, np.ndarray]:
    """The file's initial state and registers with its parameter values."""
    vals = {symbol(n): v for n, v in a.parameter_dict.items()}
    x = [_numeric(a, e, vals) for e in a.initial.state]
    vals.update({symbol(n): v for n, v in zip(a.state, x)})
    r = [_numeric(a, e, vals) for e in a.initial.registers] if a.registers else []
    return np.array(x, float), np.array(r, float)


def _parameter_sets(current, params: Mapping[str, float], exprs: Mapping,
                    exclude=()) -> dict[str, float]:
    """--set values that make the replay's parameters (``current(sets)``) equal
    ``params``: the plain numbers that differ, then the derived ones that still do."""
    def differing(sets):
        now = current(sets)
        return [n for n, v in params.items()
                if n not in exclude and n in now and not _close(now[n], v)]
    sets = {n: float(params[n]) for n in differing({}) if not exprs[n].free_symbols}
    sets.update({n: float(params[n]) for n in differing(sets)})
    return sets


def _used_outside_initial_state(a: HybridAutomaton) -> set[str]:
    """Names used anywhere but in ``initial.state`` (flows, guards, lets, ...)."""
    exprs: list = [e for _, e in a.lets] + [e for _, e in a.parameters]
    exprs += list(a.initial.registers)
    for m in a.modes:
        exprs += [*m.flow, m.invariant, m.lyapunov]
    for tr in a.transitions:
        exprs += [tr.guard.function, tr.provided, *(e for _, e in tr.reset)]
    for _, d in (*a.scenario.state, *a.scenario.parameters):
        exprs += list(d.args)
    return {str(s) for e in exprs if isinstance(e, sympy.Basic) for s in e.free_symbols}


def _cli(kind: str, path: str, seed: int | None, horizon: float, sets: Mapping) -> str:
    text = f"verify {kind} {shlex.quote(path)}"
    if seed is not None:
        text += f" --seed {seed}"
    text += f" --horizon {horizon!r}"
    text += "".join(f" --set {shlex.quote(f'{k}={v!r}')}" for k, v in sets.items())
    return text


def _run_parts(run, automaton=None):
    """(trace, context, horizon) of a Run or of a Trace with its automaton."""
    if isinstance(run, Run):
        ctx = _context(run.compiled)
        if ctx.path is None and run.source:
            ctx.path = run.source
        return run.trace, ctx, run.horizon
    if isinstance(run, Trace):
        if automaton is None:
            raise TypeError("a Trace needs its automaton: pass automaton=PATH (or a "
                            "HybridAutomaton / CompiledAutomaton), or use a Run from "
                            "verify.testing.runs")
        ctx = _context(automaton)
        a = ctx.automaton
        horizon = a.simulation.horizon
        if run.status.value == "horizon" or run.t_final > horizon:
            horizon = run.t_final
        return run, ctx, float(horizon)
    raise TypeError(f"expected a verify.testing.Run or a hybrid.Trace, got "
                    f"{type(run).__name__}")


def replay_commands(run, automaton=None) -> list[str]:
    """Commands that replay a run: ``verify simulate``/``verify plot`` with
    ``--seed`` and/or ``--set`` when they reproduce it exactly (checked), else the
    Python call of :func:`hybrid.simulate`."""
    trace, ctx, horizon = _run_parts(run, automaton)
    a = ctx.automaton
    names = trace.parameter_names or a.parameter_names
    params = dict(zip(names, map(float, trace.parameters)))
    seg0 = trace.segments[0] if trace.segments else None
    x0 = seg0.x[0] if seg0 is not None else trace.x_final
    r0 = seg0.registers if seg0 is not None else trace.registers_final
    mode0 = seg0.mode if seg0 is not None else trace.mode_final
    path = ctx.path
    if path is not None:
        try:
            nominal = _context(path).automaton
            same = (nominal.state == a.state and nominal.registers == a.registers
                    and nominal.parameter_names == a.parameter_names)
        except ModelError:
            same = False
        if same and mode0 == nominal.initial.mode:
            sets = _cli_sets(nominal, trace, params, x0, r0)
            if sets is not None:
                return [_cli("simulate", path, trace.seed, horizon, sets),
                        _cli("plot", path, trace.seed, horizon, sets)]
    where = f"hybrid.load({path!r})" if path else "<the automaton>"
    differing = {k: v for k, v in params.items()
                 if not _close(v, a.parameter_dict.get(k, math.nan))}
    args = [f"initial_state=[{[float(v) for v in x0]!r}]"]
    if differing:
        args.append(f"parameters={differing!r}")
    if a.registers:
        args.append(f"initial_registers=[{[float(v) for v in r0]!r}]")
    if mode0 != a.initial.mode:
        args.append(f"initial_mode={mode0!r}")
    args.append(f"horizon={horizon!r}")
    return [f"hybrid.simulate({where}, {', '.join(args)}).trace(0)"]


def _cli_sets(nominal, trace, params, x0, r0) -> dict | None:
    """--set values for a command-line replay of ``trace``, or None if none exists."""
    seed = trace.seed
    exprs = dict(nominal.parameters)
    try:
        if seed is not None:
            drawn = {n for n, _ in nominal.scenario.parameters}
            fixed = {n: params[n] for n in drawn if n in params}
            sets = _parameter_sets(
                lambda s: nominal.with_parameters({**s, **fixed}).parameter_dict,
                params, exprs, exclude=drawn)
            cb = compile_cached(nominal.with_parameters(sets) if sets else nominal)
            draw = sample_scenario(cb, [seed])
            P = cb.parameter_matrix(1, draw.parameters or None)
            R = cb.initial_registers(draw.state.T.copy(), P)
            ok = (all(_close(float(u), float(v)) for u, v in zip(draw.state[0], x0))
                  and all(_close(float(u), params[n])
                          for n, u in zip(cb.automaton.parameter_names, P[:, 0]))
                  and all(_close(float(u), float(v)) for u, v in zip(R[:, 0], r0)))
            return sets if ok else None
        sets = _parameter_sets(
            lambda s: (nominal.with_parameters(s) if s else nominal).parameter_dict,
            params, exprs)
        base = nominal.with_parameters(sets) if sets else nominal
        x_file, _ = _initial_of(base)
        used = _used_outside_initial_state(nominal)
        free = set()          # parameters that only set the initial state
        for i, name in enumerate(nominal.state):
            if _close(x_file[i], float(x0[i])):
                continue
            e = nominal.initial.state[i]
            pname = str(e) if isinstance(e, sympy.Symbol) else None
            if pname not in nominal.parameter_names or pname in used:
                return None
            sets[pname] = float(x0[i])
            free.add(pname)
        base = nominal.with_parameters(sets) if sets else nominal
        x_file, r_file = _initial_of(base)
        ok = (all(_close(u, float(v)) for u, v in zip(x_file, x0))
              and all(_close(u, float(v)) for u, v in zip(r_file, r0))
              and all(_close(base.parameter_dict[n], v) for n, v in params.items()
                      if n not in free))
        return sets if ok else None
    except (ModelError, ValueError, TypeError, ZeroDivisionError):
        return None


def _replay_text(run, automaton, check: str) -> str:
    trace, ctx, _ = _run_parts(run, automaton)
    lines = replay_commands(run, automaton)
    label = "replay:" if lines[0].startswith("verify") else "replay in Python:"
    out = [f"  {label} {lines[0]}"] + [f"  {' ' * len(label)} {x}" for x in lines[1:]]
    if ctx.path:
        out.append(f"  check:  verify check {shlex.quote(ctx.path)} --only {check}")
    return "\n".join(out)


def _where(ctx: _Context) -> str:
    return ctx.path or ctx.automaton.source or ctx.automaton.name


def _seed_text(run, ctx: _Context) -> str:
    """Which run: its seed, the nominal run, or drawn values."""
    trace = run.trace if isinstance(run, Run) else run
    if trace.seed is not None:
        return f"seed {trace.seed}"
    if not isinstance(run, Run):
        return "no seed"
    nominal = _scenario_values(ctx, {}, {})
    if isinstance(run, Run) and not run.scenario.parameters \
            and run.scenario.state == nominal.state:
        return "the nominal run"
    return "drawn values, no seed"


def _fmt_point(point: Mapping[str, float]) -> str:
    return ", ".join(f"{k} = {float(v):.17g}" for k, v in point.items())


# ====================================================================== lyapunov
def _point_arrays(ctx: _Context, point: Mapping[str, float],
                  registers: Mapping[str, float] | None = None, t: float | None = None,
                  parameters: Mapping[str, float] | None = None, mode: str | None = None):
    """Batch arrays (t (1,), X (d,1), R (m,1), P (k,1)) of one point."""
    a = ctx.automaton
    missing = [n for n in a.state if n not in point]
    if missing:
        raise ValueError(f"the state needs every state variable of {a.name}; missing "
                         f"{', '.join(missing)}")
    X = np.array([[float(point[n])] for n in a.state], float).reshape(len(a.state), 1)
    fixed: dict[str, float] = {}
    if mode is not None and a.registers:
        key = ("fixed registers", mode)
        if key not in ctx.cache:
            try:
                from . import lyapunov as _lyap
                box = _lyap.lyapunov_options(a).domain_for(mode)
                ctx.cache[key] = {n: float(b[0]) for n, b in box.items()
                                  if n in a.registers and b[0] == b[1]}
            except ModelError:
                ctx.cache[key] = {}
        fixed = ctx.cache[key]
    R = np.array([[float(point.get(n, (registers or {}).get(n, fixed.get(n, d))))]
                  for n, d in zip(a.registers, a.register_defaults)],
                 float).reshape(len(a.registers), 1)
    P = ctx.compiled.parameter_matrix(1, {k: np.array([float(v)]) for k, v in
                                          (parameters or {}).items()} or None)
    tt = np.array([float(point.get("t", 0.0 if t is None else t))])
    return tt, X, R, P


def _batch(a: HybridAutomaton, expr: sympy.Expr):
    """expr (lets expanded) as a batch function f(t, X, R, P) -> (n,)."""
    syms = [TIME] + [symbol(n) for n in (*a.state, *a.registers, *a.parameter_names)]
    f = sympy.lambdify(syms, a.expand(expr), modules=[NUMPY_FUNCTIONS, "numpy"])

    def fn(t, X, R, P):
        return np.broadcast_to(np.asarray(f(t, *X, *R, *P), float), np.shape(t))
    return fn


def _gradient(ctx: _Context, q: int):
    """dV_q/dx (per state variable) and dV_q/dt as batch functions, or None."""
    key = ("gradient", q)
    if key not in ctx.cache:
        a = ctx.automaton
        try:
            v = a.expand(a.modes[q].lyapunov)
            parts = [sympy.diff(v, symbol(n)) for n in a.state] + [sympy.diff(v, TIME)]
            if any(p.has(sympy.Derivative, sympy.Subs) for p in parts):
                raise ValueError("unevaluated derivative")
            ctx.cache[key] = [_batch(a, p) for p in parts]
        except Exception:  # noqa: BLE001 - fall back on finite differences
            ctx.cache[key] = None
    return ctx.cache[key]


def lyapunov_rate(automaton, mode: str, state: Mapping[str, float], *,
                  registers: Mapping[str, float] | None = None, t: float | None = None,
                  parameters: Mapping[str, float] | None = None) -> tuple[float, float]:
    """(V, V-dot) of ``mode`` at ``state``: V-dot = grad V . f + dV/dt with the compiled
    flow and the symbolic gradient of V (central differences if sympy cannot
    differentiate it).

    ``state`` holds every state variable and may hold registers and ``t``; other
    registers take the value the lyapunov check's domain fixes ([a, a]), else their
    default (``registers:``), as the analyzer does.  ``parameters`` overrides
    parameter values.
    """
    ctx = _context(automaton)
    a, c = ctx.automaton, ctx.compiled
    q = a.mode_index(mode)
    if c.lyapunov[q] is None:
        raise ValueError(f"mode {mode!r} of {a.name} has no lyapunov candidate")
    tt, X, R, P = _point_arrays(ctx, state, registers, t, parameters, mode)
    with np.errstate(all="ignore"):
        V = float(np.asarray(c.lyapunov[q](tt, X, R, P))[0])
        f = np.asarray(c.flows[q](tt, X, R, P), float)[:, 0]
        grad = _gradient(ctx, q)
        if grad is not None:
            g = np.array([float(np.asarray(fn(tt, X, R, P))[0]) for fn in grad])
        else:
            g = _numeric_gradient(c.lyapunov[q], tt, X, R, P)
    vdot = float(np.dot(g[:-1], f) + g[-1]) if np.all(np.isfinite(g)) else math.nan
    return V, vdot


def _numeric_gradient(fn, tt, X, R, P) -> np.ndarray:
    d = X.shape[0]
    h = 1e-6 * (1.0 + np.abs(np.r_[X[:, 0], tt]))
    out = np.empty(d + 1)
    for i in range(d + 1):
        Xp, Xm, tp, tm = X.copy(), X.copy(), tt.copy(), tt.copy()
        if i < d:
            Xp[i] += h[i]
            Xm[i] -= h[i]
        else:
            tp += h[i]
            tm -= h[i]
        out[i] = (float(fn(tp, Xp, R, P)[0]) - float(fn(tm, Xm, R, P)[0])) / (2 * h[i])
    return out


def assert_lyapunov_decrease(automaton, mode: str, state: Mapping[str, float], *,
                             strict: bool = False, tol: float = LYAPUNOV_TOL,
                             registers: Mapping[str, float] | None = None,
                             t: float | None = None,
                             parameters: Mapping[str, float] | None = None) -> float:
    """Assert that V_mode decreases at ``state``: V-dot <= tol, or with ``strict``
    V-dot < 0 except at the equilibrium (where V <= tol and |V-dot| <= tol).

    Returns V-dot.  The AssertionError gives the state, V, V-dot and the command
    ``verify check FILE --only lyapunov``.  Arguments as :func:`lyapunov_rate`.
    """
    ctx = _context(automaton)
    V, vdot = lyapunov_rate(ctx, mode, state, registers=registers, t=t,
                            parameters=parameters)
    at_eq = abs(V) <= tol and abs(vdot) <= tol
    ok = math.isfinite(vdot) and (vdot < 0 or at_eq if strict else vdot <= tol)
    if ok:
        return vdot
    need = ("V-dot < 0 away from the equilibrium" if strict else f"V-dot <= {tol:g}")
    lines = [f"Lyapunov decrease fails in mode {mode} of {_where(ctx)}:",
             f"  at {_fmt_point(state)}"]
    extra = {k: v for k, v in (registers or {}).items()}
    if t is not None:
        extra["t"] = t
    if extra:
        lines.append(f"  with {_fmt_point(extra)}")
    if parameters:
        lines.append(f"  parameters {_fmt_point(parameters)}")
    lines.append(f"  V = {V:.17g}, V-dot = {vdot:.17g} (required: {need})")
    if ctx.path:
        lines.append(f"  check:  verify check {shlex.quote(ctx.path)} --only lyapunov")
    raise AssertionError("\n".join(lines))


# ====================================================================== mlf
def _plan(a: HybridAutomaton, check: str):
    from .check import plan_checks
    return getattr(plan_checks(a, only=check), check)


def assert_mlf(run, automaton=None, modes: Sequence[str] | None = None,
               relax: float | None = None, *, rtol: float | None = None,
               atol: float | None = None, per_step: int | None = None):
    """Assert Branicky's MLF condition along one run (:func:`verify.mlf.check_run`):
    V_q non-increasing while q is active, and V_q at each switch into q at most
    max(its value at the previous switch into q, relax) (plus the tolerance).

    ``run`` is a :class:`Run` (from :func:`runs`) or a :class:`hybrid.Trace` with
    ``automaton``.  ``modes``, ``relax``, ``rtol``, ``atol`` and ``per_step`` default
    to the file's ``checks.mlf`` (then the check's defaults).  A run that ended
    before its horizon is checked up to its end.  Returns the
    :class:`verify.mlf.MLFRun`; the AssertionError gives the seed, mode, time, the
    two values and the replay commands.
    """
    from . import mlf as _mlf
    trace, ctx, _ = _run_parts(run, automaton)
    a = ctx.automaton
    if modes is None and relax is None and rtol is None and atol is None \
            and per_step is None:
        base = _plan(a, "mlf")
    else:
        try:
            base = _plan(a, "mlf")
        except ModelError:
            if modes is None:
                raise
            base = _mlf.MLFOptions(modes=tuple(modes))
    opts = replace(base, modes=tuple(modes) if modes is not None else base.modes,
                   relax=float(relax) if relax is not None else base.relax,
                   rtol=float(rtol) if rtol is not None else base.rtol,
                   atol=float(atol) if atol is not None else base.atol,
                   per_step=int(per_step) if per_step is not None else base.per_step,
                   sprt=None)
    for m in opts.modes:
        if ctx.compiled.lyapunov[a.mode_index(m)] is None:
            raise ValueError(f"mode {m!r} of {a.name} has no lyapunov candidate")
    result = _mlf.check_run(ctx.compiled, trace, opts)
    v = result.violation
    if v is None:
        return result
    lines = [f"MLF condition violated in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"{v.describe()}",
             f"  mode {v.mode}, {v.kind} at t = {v.t:.17g} s: V = {v.value:.17g}, "
             f"reference {v.reference:.17g} (t = {v.t_reference:.17g} s), allowed up "
             f"to {v.limit:.17g}",
             f"  relax {opts.relax:g}, tolerance {opts.rtol:g}*(1+|V|) + {opts.atol:g}; "
             f"run status {trace.status.value} at t = {trace.t_final:.6g} s",
             _replay_text(run, automaton, "mlf")]
    raise AssertionError("\n".join(lines))


# ====================================================================== zeno
def assert_no_zeno(run, automaton=None, *, window: float | None = None,
                   min_jumps: int | None = None, allow_undecided: bool = False):
    """Assert that a run shows no Zeno accumulation, chatter or instant loop
    (:func:`verify.zeno.analyze_run`), nor -- unless ``allow_undecided`` -- a stop
    at ``max_jumps`` without a recognised pattern.

    ``window`` and ``min_jumps`` default to the file's ``checks.zeno``.  Returns the
    :class:`verify.zeno.ZenoRun`.
    """
    from . import zeno as _zeno
    trace, ctx, horizon = _run_parts(run, automaton)
    base = _plan(ctx.automaton, "zeno")
    opts = replace(base, horizon=horizon, structural=False,
                   window=window if window is not None else base.window,
                   min_jumps=min_jumps if min_jumps is not None else base.min_jumps)
    zr = _zeno.analyze_run(ctx.compiled, trace, opts)
    bad = {"zeno", "chatter", "zeno_instant"} | (set() if allow_undecided
                                                 else {"undecided"})
    if zr.kind not in bad:
        return zr
    lines = [f"{zr.kind.replace('_', ' ')} in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"{trace.n_jumps} jumps, status {trace.status.value} at "
             f"t = {trace.t_final:.6g} s"]
    if zr.kind == "zeno" and zr.accumulation is not None:
        acc = zr.accumulation
        lines.append(f"  jump times contract geometrically (ratio {acc.ratio:.4g} per "
                     f"jump over {acc.jumps} jumps in [{acc.t_first:.6g}, "
                     f"{acc.t_last:.10g}] s): accumulation at t_Z = "
                     f"{acc.zeno_time:.10g} +- {acc.zeno_time_error:.2g} s")
    elif zr.kind == "chatter" and zr.chatter is not None:
        ch = zr.chatter
        lines.append(f"  {ch.jumps} jumps {' <-> '.join(ch.modes)} "
                     f"({', '.join(ch.transitions)}) in [{ch.t_start:.6g}, "
                     f"{ch.t_end:.6g}] s, mean dwell {ch.mean_dwell:.3g} s"
                     + (", sliding" if ch.sliding else ""))
    elif zr.kind == "zeno_instant" and zr.instant is not None:
        lines.append(f"  transitions kept firing at t = {zr.instant.t:.10g} s: "
                     f"{' -> '.join(zr.instant.cycle)}")
    elif getattr(zr, "reason", None) and "max_jumps" not in str(trace.status):
        lines.append(f"  undecided: {zr.reason}")
    else:
        lines.append(f"  the run stopped at max_jumps without a recognised pattern: "
                     f"{trace.message}")
    lines.append(_replay_text(run, automaton, "zeno"))
    raise AssertionError("\n".join(lines))


# ====================================================================== convergence
def assert_converges(run, mode: str, target: str, bound: float, automaton=None, *,
                     hold: bool = False) -> list[float | None]:
    """Assert that after each entry into ``mode`` the ``target`` condition (one
    comparison, e.g. ``"d <= dmin"``) holds within ``bound`` seconds.

    Times are measured in the run itself (:func:`verify.convergence.collect_entries`,
    on the dense output).  An entry that stays in the mode longer than ``bound``
    without reaching the target fails; one that leaves the mode (or whose run ends)
    sooner is not decided by the run -- unless ``hold``: then it is re-simulated with
    the mode held active (exact event location, as the convergence check does) for
    ``bound`` seconds.  Returns the time of each entry (None: undecided).
    """
    from . import convergence as _conv
    trace, ctx, horizon = _run_parts(run, automaton)
    a = ctx.automaton
    a.mode_index(mode)
    guard = parse_guard(target, a.symbols)
    if guard.either:
        raise ValueError(f"target={target!r}: `==` is a surface, not a set a run can "
                         "be in; expected one comparison with < <= > >=")
    key = ("target", target)
    if key not in ctx.cache:
        ctx.cache[key] = _batch(a, guard.function)
    opts = _conv.ConvergenceOptions(mode=mode, target=target, samples=1,
                                    horizon=horizon)
    record = _conv.collect_entries(ctx.compiled, trace, opts, ctx.cache[key],
                                   guard.strict)
    times: list[float | None] = []
    failure = None
    for k, e in enumerate(record.entries):
        if e.reached is not None:
            times.append(e.reached)
            if e.reached > bound + TIME_TOL:
                failure = failure or (k, e, f"the target holds only {e.reached:.10g} s "
                                            f"after the entry")
            continue
        if e.stay > bound + TIME_TOL:
            times.append(None)
            failure = failure or (k, e, f"the run stayed {e.stay:.10g} s in {mode} "
                                        f"without reaching the target (left by "
                                        f"{e.left_by})")
            continue
        if hold:
            held = replace(opts, horizon=float(bound) + TIME_TOL)
            obs = _conv.observe_times(a, [e], held)[0]
            times.append(obs.time)
            if obs.time is None or obs.time > bound + TIME_TOL:
                failure = failure or (k, e, f"with {mode} held from the entry the "
                                            f"target is not reached within {bound:g} s "
                                            f"({obs.status})")
            continue
        times.append(None)
    if failure is None:
        return times
    k, e, why = failure
    point = dict(zip(a.state, map(float, e.x)))
    lines = [f"convergence bound exceeded in {_where(ctx)} ({_seed_text(run, ctx)}): "
             f"entry {k + 1} into {mode} at t = {e.t:.10g} s: {why}; bound "
             f"{bound:g} s for {target!r}",
             f"  state at the entry: {_fmt_point(point)}",
             _replay_text(run, automaton, "convergence")]
    raise AssertionError("\n".join(lines))
