"""The Lyapunov analyzer: V-dot per mode, sound proofs or real counterexamples, LaSalle.

For every checked mode q with a candidate V_q (from the file, from the check's error
coordinates, or synthesized), :func:`check_lyapunov` computes V-dot = grad V . f with
sympy (lets expanded, registers and parameters replaced by their values), simplifies it
and decides, on the mode's domain box around the declared equilibrium,

* whether V is positive definite (V(x*) = 0, V > 0 elsewhere);
* whether V-dot is negative definite (V-dot < 0 away from the equilibrium) or negative
  semidefinite (V-dot <= 0), and for the latter whether LaSalle's largest invariant
  set in {V-dot = 0} is the equilibrium.

Methods, cheapest first, each result re-checked before it counts:

1. ``sign``: symbolic sign analysis of the terms (negated squares, x*tanh(k x), factors of
   known sign on the domain by interval arithmetic) and of their common zero set;
2. ``quadratic``: an exact quadratic-form (LMI) test in rational arithmetic;
3. ``falsify``: sampling plus local optimisation for a violating point; a point only
   counts after re-evaluation with mpmath at :data:`CONFIRM_DPS` digits;
4. ``sos``: a sum-of-squares certificate (cvxpy + Clarabel) for polynomial and
   trigonometric-polynomial V-dot, rounded to rationals and re-verified exactly;
5. ``interval``: rigorous branch-and-bound with outward rounding
   (:mod:`verify.interval`), a small box around the equilibrium closed by the interval
   Hessian being negative definite there (Rohn's test).

Verdicts are ``proved`` only with a re-checked certificate, ``falsified`` only with a
re-evaluated counterexample, and ``unknown`` otherwise (with what was tried).

The check options (``checks.lyapunov`` in the file) are documented in docs/lyapunov.md.

The package has one module per concern: :mod:`.options` (the file's options),
:mod:`.problem` (a mode ready for the provers), :mod:`.coordinates` (error
coordinates), :mod:`.evaluation` (certain values, counterexamples), one module per
method (:mod:`.sign`, :mod:`.quadratic`, :mod:`.falsify`, :mod:`.sos`,
:mod:`.branch_and_bound`), :mod:`.lasalle`, :mod:`.switched` (synthesis, common and
multiple quadratic functions) and :mod:`.analysis` (the driver).
"""
from __future__ import annotations

__all__ = [
    "DEFAULT_HALF_WIDTH", "DEFAULT_SECONDS", "DEFAULT_MAX_BOXES", "DEFAULT_SAMPLES",
    "CONFIRM_DPS", "METHODS", "CoordinateSpec", "LyapunovOptions", "LyapunovResult",
    "ModeProblem", "lyapunov_options", "check_lyapunov", "build_problem",
    "lie_derivative", "evaluate_exact", "certain_value", "exact_parameters",
    "tree_size", "polynomial_degree_bound", "SmoothnessTest",
]

from .analysis import check_lyapunov
from .branch_and_bound import SmoothnessTest
from .evaluation import certain_value, evaluate_exact
from .options import CoordinateSpec, LyapunovOptions, lyapunov_options
from .problem import ModeProblem, build_problem, exact_parameters
from .result import LyapunovResult
from .simplify import lie_derivative, polynomial_degree_bound, tree_size
from .tuning import (CONFIRM_DPS, DEFAULT_HALF_WIDTH, DEFAULT_MAX_BOXES, DEFAULT_SAMPLES,
                     DEFAULT_SECONDS, METHODS)
