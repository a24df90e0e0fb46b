"""Rigorous interval arithmetic over sympy expressions, vectorised over many boxes.

An expression is compiled once into a :class:`Program` (its distinct sub-expressions in
evaluation order); the program then evaluates

* :meth:`Program.interval`: an enclosure ``[lo, hi]`` of the expression over each of
  ``N`` boxes at once (arrays of shape ``(N, n)``), with **outward rounding**;
* :meth:`Program.numeric`: plain float values at ``N`` points (sampling, optimisation);
* :meth:`Program.mp`: one value with mpmath at a chosen precision (re-evaluation of a
  counterexample).

Rounding model
--------------
Every bound of ``+ - * /`` is moved one float outward with :func:`numpy.nextafter`
(IEEE operations are correctly rounded, so the true bound lies between).  Results
that are exact (a sum or product with an exact zero operand, a function at the point
where its value is exactly representable, e.g. ``sin(0)``) are not moved, so that
``-k*theta**2`` encloses ``[.., 0]`` and not ``[.., 5e-324]``.  Library functions
(``exp``, ``sin``, ``tanh``, ...) are not correctly rounded; their bounds are moved
:data:`LIBRARY_ULPS` floats outward (numpy's libm and SVML are accurate to 4 ulp) and
clipped to the function's range.  Anything undefined on part of a box (``log`` of a
non-positive number, division by an interval containing 0, an unknown branch) gives
``[-inf, inf]``: a proof then fails, it never succeeds wrongly.

Custom functions: ``sinc`` (sympy's or :class:`hybrid.expr.sinc`), its derivatives
:class:`sinc_d`, and ``wrap`` (by class name) are supported.

The package has one module per part: :mod:`.rounding` (outward rounding),
:mod:`.arithmetic` (``+ - * /`` and powers of intervals), :mod:`.functions` (library
functions), :mod:`.sinc` and :mod:`.wrap` (the custom functions), :mod:`.booleans`
(comparisons) and :mod:`.program` (:class:`Program`, compiling and evaluating).
"""
from __future__ import annotations

__all__ = [
    "LIBRARY_ULPS", "PI_LO", "PI_HI", "UnsupportedExpression", "sinc_d", "Program",
    "compile_program", "normalize_functions", "interval_of", "is_sinc", "is_wrap",
    "add_intervals", "mul_intervals", "round_down", "round_up",
]

from .arithmetic import add_intervals, mul_intervals
from .program import Program, UnsupportedExpression, compile_program, interval_of
from .rounding import LIBRARY_ULPS, PI_HI, PI_LO, round_down, round_up
from .sinc import is_sinc, normalize_functions, sinc_d
from .wrap import is_wrap
