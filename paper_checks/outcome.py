"""The result of one check of the paper: :class:`CheckOutcome`.

A check compares a statement of the paper (an equation, a claim about a figure) with
what the toolkit finds.  Its status is one of

* ``PASS`` -- the statement holds (possibly with conditions, which ``found`` names);
* ``DOES NOT HOLD`` -- the statement is wrong *as written*; ``found`` gives the
  counterexample and, where there is one, what holds instead.  This is a finding, and
  the registry records it as the expected status;
* ``FAIL`` -- the check could not confirm what it expected (or raised an error):
  something in the toolkit, the sims or this package has changed.
"""
from __future__ import annotations

__all__ = ["PASS", "FAIL", "DOES_NOT_HOLD", "STATUSES", "CheckOutcome", "statement", "verdict"]

from dataclasses import dataclass

#: The statement holds.
PASS = "PASS"
#: The check could not confirm what it expected.
FAIL = "FAIL"
#: The statement of the paper is wrong as written (with a counterexample).
DOES_NOT_HOLD = "DOES NOT HOLD"
#: Every status, in report order.
STATUSES = (PASS, DOES_NOT_HOLD, FAIL)


@dataclass(frozen=True)
class CheckOutcome:
    """What one check found.

    Parameters
    ----------
    number : str
        Where the statement is in the paper, e.g. ``"eq. (2)"`` or ``"Fig. 9(b)"``.
    claim : str
        The statement, quoted from the paper.
    found : str
        What the toolkit found: values, expressions, counterexamples.
    status : str
        One of :data:`PASS`, :data:`DOES_NOT_HOLD`, :data:`FAIL`.
    """

    number: str
    claim: str
    found: str
    status: str

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status={self.status!r}: expected one of {STATUSES}")


def statement(number: str, claim: str):
    """Decorate a check: ``fn(ctx) -> (found, status)`` becomes ``fn(ctx) -> CheckOutcome``.

    Parameters
    ----------
    number : str
        Where the statement is in the paper (``"eq. (6)"``).
    claim : str
        The statement, quoted.

    Returns
    -------
    callable
        The decorator; the decorated function keeps ``number`` and ``claim`` as
        attributes (so the registry can list checks without running them).
    """
    def decorate(fn):
        def check(ctx=None) -> CheckOutcome:
            found, status = fn(ctx)
            return CheckOutcome(number, claim, found, status)
        check.number = number
        check.claim = claim
        check.__name__ = fn.__name__
        check.__qualname__ = fn.__qualname__
        check.__doc__ = fn.__doc__
        check.__module__ = fn.__module__
        return check
    return decorate


def verdict(ok: bool, otherwise: str = FAIL) -> str:
    """:data:`PASS` if ``ok`` else ``otherwise``."""
    return PASS if ok else otherwise
