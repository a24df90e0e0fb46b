"""The documented maxima that keep every file's time and memory bounded.

Each limit is documented in ``docs/FORMAT.md`` ("Limits"); a file that asks for more
is refused with a :class:`~hybrid.errors.ModelError` naming the field (exit status 2),
and a run that needs more ends with a status (never an exception).  The expression
language's own limits (text length, nesting, exponents) are in :mod:`hybrid.expr.limits`.
"""
from __future__ import annotations

__all__ = ["MAX_SAMPLES", "MAX_JUMPS", "MAX_JUMPS_PER_INSTANT", "MAX_RUN_STEPS",
           "MAX_DEGREE", "MAX_OUTPUT_POINTS"]

#: Largest ``samples`` of a Monte-Carlo check (``checks.*.samples``, ``--samples``):
#: runs of one campaign.
MAX_SAMPLES = 10_000_000
#: Largest ``simulation.max_jumps`` (jumps of one run).
MAX_JUMPS = 1_000_000
#: Largest ``simulation.max_jumps_per_instant`` (jumps at one instant).
MAX_JUMPS_PER_INSTANT = 10_000
#: Work budget of one run: integration steps (accepted or retried) plus jumps.  A run
#: that needs more ends with status ``max_steps``; a file whose ``horizon / max_step``
#: exceeds it is refused at load (``simulation.max_step``).
MAX_RUN_STEPS = 1_000_000
#: Most points of one run written by ``verify simulate`` (``--dt``: uniform samples
#: plus the jumps): ``--dt 1e-9`` over 40 s is refused, not 4e10 rows.
MAX_OUTPUT_POINTS = 10_000_000
#: Largest polynomial degree of an expression after substituting its lets (and the
#: parameters' values in exponents), estimated on the definitions without expanding.
MAX_DEGREE = 1_000
#: (The *size* of an expression with its lets expanded is not limited at load: the
#: compiler computes each let once, so a chain of lets each using the previous one
#: twice, 2**40 nodes expanded, simulates fine; analyzers that expand lets bound it
#: themselves, e.g. verify.lyapunov.)
