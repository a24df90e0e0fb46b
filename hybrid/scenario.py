"""Scenario draws: initial states and parameters of Monte-Carlo runs.

Run ``seed`` draws its values from ``numpy.random.default_rng(seed)``, parameters
first then state variables, each in file order; so a campaign with base seed S runs
seeds S, S+1, ..., and any single run is replayed from its seed alone
(``verify simulate FILE --seed SEED``).
"""
from __future__ import annotations

__all__ = ["ScenarioDraw", "sample_scenario", "simulate_scenario"]

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import sympy

from .compile import CompiledAutomaton, compile_automaton
from .model import Distribution, HybridAutomaton, symbol
from .simulate import simulate
from .trace import BatchResult


@dataclass(frozen=True)
class ScenarioDraw:
    """Draws of n runs: ``parameters`` name -> (n,), ``state`` (n, d), ``seeds`` (n,)."""

    seeds: tuple[int, ...]
    parameters: dict[str, np.ndarray]
    state: np.ndarray


def _numeric_args(dist: Distribution, values: dict) -> tuple[float, ...]:
    return tuple(float(sympy.N(a.xreplace(values))) for a in dist.args)


def _draw(kind: str, args: tuple[float, ...], rng: np.random.Generator) -> float:
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    if kind == "choice":
        return float(args[int(rng.integers(len(args)))])
    return float(args[0])


def sample_scenario(model: HybridAutomaton | CompiledAutomaton,
                    seeds: Sequence[int]) -> ScenarioDraw:
    """Draw the file's ``scenario`` for each seed.

    Parameters
    ----------
    model : HybridAutomaton or CompiledAutomaton
    seeds : sequence of int, one per run

    Returns
    -------
    ScenarioDraw
    """
    compiled = model if isinstance(model, CompiledAutomaton) else compile_automaton(model)
    a = compiled.automaton
    seeds = tuple(int(s) for s in seeds)
    n = len(seeds)
    nominal = {symbol(k): v for k, v in a.parameter_dict.items()}
    drawn = {name: np.empty(n) for name, _ in a.scenario.parameters}
    state_draws = {name: np.empty(n) for name, _ in a.scenario.state}
    # Distribution arguments are expressions of the nominal parameters: once.
    plan = [(drawn[name], d.kind, _numeric_args(d, nominal))
            for name, d in a.scenario.parameters]
    plan += [(state_draws[name], d.kind, _numeric_args(d, nominal))
             for name, d in a.scenario.state]
    for r, seed in enumerate(seeds):
        rng = np.random.default_rng(seed)
        for out, kind, args in plan:
            out[r] = _draw(kind, args, rng)
    P = compiled.parameter_matrix(n, drawn or None)
    X = compiled.initial_state(P)
    for name, values in state_draws.items():
        X[a.state.index(name)] = values
    return ScenarioDraw(seeds=seeds, parameters=drawn, state=X.T.copy())


def simulate_scenario(model: HybridAutomaton | CompiledAutomaton, seeds: Sequence[int],
                      **options) -> BatchResult:
    """Simulate the runs of ``seeds`` (keyword options as :func:`hybrid.simulate`)."""
    compiled = model if isinstance(model, CompiledAutomaton) else compile_automaton(model)
    draw = sample_scenario(compiled, seeds)
    return simulate(compiled, initial_state=draw.state, parameters=draw.parameters,
                    seeds=draw.seeds, **options)
