"""The defaults and tolerances of the testing helpers, and the size of their caches."""
from __future__ import annotations

__all__ = ["DEFAULT_HALF_WIDTH", "LYAPUNOV_TOL", "MAX_SEED", "TIME_TOL", "REPLAY_RTOL",
           "CACHE_SIZE"]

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
