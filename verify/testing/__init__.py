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

The package has one module per part: :mod:`.values` (what is drawn), :mod:`.cache`
(files and automata loaded and compiled once), :mod:`.strategies`, :mod:`.evaluation`
(V and V-dot at a point), :mod:`.assertions`, :mod:`.replay` (the commands that
replay a run) and :mod:`.tuning` (defaults and tolerances).
"""
from __future__ import annotations

__all__ = [
    "ScenarioValues", "Run", "NamedValues", "states", "scenarios", "seeded_scenarios",
    "runs", "simulate_run", "assert_lyapunov_decrease", "assert_mlf", "assert_no_zeno",
    "assert_converges", "lyapunov_rate", "state_domain", "load_automaton",
    "compile_cached", "replay_commands", "simulation_settings", "DEFAULT_HALF_WIDTH",
    "LYAPUNOV_TOL", "MAX_SEED",
]

from .assertions import (assert_converges, assert_lyapunov_decrease, assert_mlf,
                         assert_no_zeno)
from .cache import compile_cached, load_automaton
from .evaluation import lyapunov_rate
from .replay import replay_commands
from .strategies import (runs, scenarios, seeded_scenarios, simulate_run,
                         simulation_settings, state_domain, states)
from .tuning import DEFAULT_HALF_WIDTH, LYAPUNOV_TOL, MAX_SEED
from .values import NamedValues, Run, ScenarioValues

# Importable from here as before the split (not in __all__).
from .tuning import CACHE_SIZE, REPLAY_RTOL, TIME_TOL  # noqa: F401
