"""Hypothesis strategies (:func:`states`, :func:`scenarios`, :func:`seeded_scenarios`,
:func:`runs`), the box states are drawn from, and settings for tests that simulate.
"""
from __future__ import annotations

__all__ = ["states", "scenarios", "seeded_scenarios", "runs", "simulate_run",
           "state_domain", "simulation_settings"]

from typing import Mapping, Sequence

import numpy as np
import sympy
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from hybrid import HybridAutomaton, sample_scenario, simulate
from hybrid.model import symbol

from .cache import _context, _Context, load_automaton
from .evaluation import _point_arrays
from .tuning import DEFAULT_HALF_WIDTH, MAX_SEED
from .values import NamedValues, Run, ScenarioValues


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
    from .. import lyapunov as _lyap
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
