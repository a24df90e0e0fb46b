"""The limits of the expression language: text length, nesting, sizes of powers.

They keep every accepted text cheap to parse, print and differentiate (docs/FORMAT.md,
Limits); the toolkit's other maxima are in :mod:`hybrid.limits`.
"""
from __future__ import annotations

__all__ = [
    "MAX_LENGTH", "MAX_DEPTH", "MAX_POWER_BITS", "MAX_SYMBOLIC_EXPONENT", "MAX_EXPONENT",
]

#: Longest expression text accepted (characters).
MAX_LENGTH = 10_000
#: Deepest nesting accepted (levels of the syntax tree; a left-associative chain such
#: as ``a + b - c * d`` counts as one level, so long sums and products are fine).
MAX_DEPTH = 100
#: Largest exact number (in bits) a power of numbers may produce, e.g. ``2**14000``
#: is refused: it would take long to compute and print and mean nothing physically.
MAX_POWER_BITS = 14_000
#: Largest exponent of a power of an irrational number (``sqrt(2)**1000``).
MAX_SYMBOLIC_EXPONENT = 1_000
#: Largest magnitude of a numeric exponent of a non-constant base (``x**1000``;
#: ``x**(10**10)`` is refused: expanding or differentiating it would never end).
MAX_EXPONENT = 1_000
