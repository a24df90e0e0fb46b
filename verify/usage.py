"""What the ``verify`` commands share: exit statuses, usage errors, ``--set``.

A small module that imports nothing of :mod:`verify`, so that :mod:`verify.cli`,
:mod:`verify.check` and :mod:`verify.api` all import it without cycles.

A bad argument of :func:`verify.check` (or of the command line, which calls it) is an
:class:`InvalidArgument`: it names the argument and its value, what was expected and
how to fix it, in Python's spelling (``samples=0: ...``) or the command line's
(``--samples 0: ...``).
"""
from __future__ import annotations

__all__ = ["EXIT_PASS", "EXIT_FAIL", "EXIT_USAGE", "EXIT_UNKNOWN", "EXIT_INTERNAL",
           "EXIT_SIGNAL_BASE", "UsageError",
           "InvalidArgument", "integer_argument", "parse_set", "MAX_SEED", "MAX_WORKERS"]

import operator
from typing import Any, Sequence

EXIT_PASS, EXIT_FAIL, EXIT_USAGE, EXIT_UNKNOWN = 0, 1, 2, 3
#: Exit status of an internal error: a bug, or a campaign chunk whose worker process
#: kept dying (verify.campaign.ChunkFailed); never 1, which means "refuted".
EXIT_INTERNAL = 4
#: An interrupted command exits with 128 + the signal: 130 (SIGINT), 143 (SIGTERM).
EXIT_SIGNAL_BASE = 128


class UsageError(Exception):
    """Bad command-line arguments (exit status 2)."""


#: Command-line option of each argument of :func:`verify.check` (for the messages).
OPTION_OF = {"only": "--only", "samples": "--samples", "seed": "--seed",
             "workers": "--workers", "overrides": "--set"}
#: Seeds are ``0 <= seed < MAX_SEED`` (``numpy.random.default_rng`` takes any
#: non-negative integer; the replay commands print it).
MAX_SEED = 2**63
#: Largest ``workers`` (local processes): more is a typo rather than a machine.
MAX_WORKERS = 1024


class InvalidArgument(UsageError, ValueError):
    """A bad argument of :func:`verify.check` or of ``verify check``.

    Parameters
    ----------
    name : str
        The argument (``"samples"``; ``"overrides"`` is ``--set`` on the command line).
    value : object
        The value given (shown with ``repr`` in Python's spelling).
    message : str
        What was expected, e.g. ``"expected an integer from 1 to 10,000,000"``.
    example : object, optional
        A valid value, shown as the fix: ``e.g. samples=1000`` (``e.g. --samples
        1000`` on the command line).
    shown : str, optional
        The value as the command line shows it (default: ``str(value)``).
    """

    def __init__(self, name: str, value: Any, message: str, example: Any = None,
                 shown: str | None = None):
        self.name, self.value, self.message, self.example = name, value, message, example
        self.shown = str(value) if shown is None else shown
        super().__init__(self.__str__())

    @property
    def option(self) -> str:
        return OPTION_OF.get(self.name, "--" + self.name.replace("_", "-"))

    def __str__(self) -> str:
        fix = f"; e.g. {self.name}={self.example!r}" if self.example is not None else ""
        return f"{self.name}={self.value!r}: {self.message}{fix}"

    def command_line(self) -> str:
        """The message in the command line's spelling (``--samples 0: ...``)."""
        example = self.example
        if isinstance(example, dict):          # overrides: --set NAME=VALUE
            example = f" {self.option} ".join(f"{k}={v}" for k, v in example.items())
        fix = f"; e.g. {self.option} {example}" if example is not None else ""
        return f"{self.option} {self.shown}: {self.message}{fix}"


def integer_argument(name: str, value: Any, low: int, high: int, what: str = "an integer",
                     example: Any = None, why: str = "") -> int:
    """``value`` as an int with ``low <= value <= high``, else :class:`InvalidArgument`.

    ``bool`` is refused (an int in Python, never a count or a seed) and so are floats
    with an integral value, as Hypothesis does (``samples=1e3`` is a float: write
    1000); ``__index__`` admits numpy integers.
    """
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise InvalidArgument(name, value, f"expected {what}, got "
                              f"{type(value).__name__}", example)
    number = operator.index(value)
    if not low <= number <= high:
        top = "2**63 - 1" if high == MAX_SEED - 1 else f"{high:,}"
        raise InvalidArgument(name, value, f"expected {what} from {low:,} to {top}"
                              f"{why}", example)
    return int(number)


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
