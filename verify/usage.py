"""What the ``verify`` commands share: exit statuses, usage errors, ``--set``.

A small module of its own so that :mod:`verify.cli` and :mod:`verify.check` both
import it (and neither imports the other back).
"""
from __future__ import annotations

__all__ = ["EXIT_PASS", "EXIT_FAIL", "EXIT_USAGE", "EXIT_UNKNOWN", "UsageError",
           "parse_set"]

from typing import Sequence

EXIT_PASS, EXIT_FAIL, EXIT_USAGE, EXIT_UNKNOWN = 0, 1, 2, 3


class UsageError(Exception):
    """Bad command-line arguments (exit status 2)."""


def parse_set(items: Sequence[str] | None) -> dict[str, float]:
    """``--set NAME=VALUE`` items as a mapping name -> number."""
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--set {item!r}: expected NAME=VALUE, e.g. --set e=0.5")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise UsageError(f"--set {item!r}: VALUE must be a number, got {value!r}") \
                from None
    return out
