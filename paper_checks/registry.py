"""Every check of the paper, in the paper's order, with its recorded expected status.

``python -m paper_checks`` exits 0 exactly when every check's status equals the
``expected`` recorded here.  An expected ``DOES NOT HOLD`` is a finding about the paper
(a statement wrong as written); an unexpected status means that the toolkit, the
sims or this package changed behaviour.
"""
from __future__ import annotations

__all__ = ["Check", "Result", "REGISTRY", "select", "run_check", "run_checks"]

import time
import traceback
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

from . import equations as eq
from . import montecarlo as mc
from . import simulations as sim
from .outcome import DOES_NOT_HOLD, FAIL, PASS, CheckOutcome


@dataclass(frozen=True)
class Check:
    """One registered check: a short ``key`` (for ``--only``), the function and the
    status it is recorded to give."""

    key: str
    func: Callable
    expected: str

    @property
    def number(self) -> str:
        return self.func.number

    @property
    def claim(self) -> str:
        return self.func.claim


@dataclass(frozen=True)
class Result:
    """A check, what it gave, and how long it took [s]."""

    check: Check
    outcome: CheckOutcome
    seconds: float

    @property
    def as_expected(self) -> bool:
        return self.outcome.status == self.check.expected


REGISTRY: tuple[Check, ...] = (
    # Section II: the model and the elementary controllers
    Check("eq1", eq.check_eq1, PASS),
    Check("eq2", eq.check_eq2, PASS),
    Check("tt-asymptotic", eq.check_tt_asymptotic, PASS),
    Check("circular", sim.check_circular, PASS),
    # Section III-B: go-to-goal
    Check("eq5", eq.check_eq5, PASS),
    Check("eq6", eq.check_eq6, PASS),
    Check("eq6-sims", eq.check_eq6_sims, PASS),
    Check("vgg", eq.check_vgg, PASS),
    # Section III-A and III-C: MLF and the finite time
    Check("tt-only", sim.check_tt_only, DOES_NOT_HOLD),
    Check("norm-bound", eq.check_norm_bound, DOES_NOT_HOLD),
    Check("delta-t1", eq.check_delta_t1, PASS),
    Check("exp-phase", eq.check_exponential_phase, PASS),
    Check("eq7", eq.check_eq7, PASS),
    Check("eq8", eq.check_eq8, PASS),
    Check("delta-t2-worst", eq.check_delta_t2_worst, PASS),
    Check("tf-bound", sim.check_tf_bound, PASS),
    Check("tf-paper", sim.check_tf_paper_estimate, DOES_NOT_HOLD),
    # Section IV: simulations, Figs. 6-9
    Check("fig6", sim.check_fig6_chatter, PASS),
    Check("fig7-decrease", sim.check_fig7_decrease, PASS),
    Check("fig7-mlf", sim.check_fig7_mlf, PASS),
    Check("fig8-no-chatter", sim.check_fig8_no_chatter, PASS),
    Check("fig8-directions", sim.check_fig8_directions, PASS),
    Check("fig9a", sim.check_fig9a_decrease, PASS),
    Check("fig9b", sim.check_fig9b_switch_values, DOES_NOT_HOLD),
    Check("fig9c", sim.check_fig9c_indicator, PASS),
    Check("fig9de", sim.check_fig9de_errors, PASS),
    Check("tf-much-smaller", sim.check_tf_much_smaller, PASS),
    # typos and inconsistencies
    Check("typo-eq1", eq.check_typo_eq1, DOES_NOT_HOLD),
    Check("typo-eq3", eq.check_typo_eq3, DOES_NOT_HOLD),
    Check("typo-eq4", eq.check_typo_eq4, DOES_NOT_HOLD),
    Check("typo-eq6", eq.check_typo_eq6, DOES_NOT_HOLD),
    Check("typo-delta", eq.check_typo_delta, DOES_NOT_HOLD),
    Check("typo-notation", eq.check_typo_notation, DOES_NOT_HOLD),
    # beyond the paper: Monte-Carlo
    Check("mc-chatter", mc.check_mc_chatter, PASS),
    Check("mc-mlf", mc.check_mc_mlf, PASS),
    Check("mc-relaxation", mc.check_mc_relaxation, PASS),
    Check("mc-tf", mc.check_mc_tf, PASS),
)


def select(keys: Iterable[str] | None = None) -> tuple[Check, ...]:
    """The registered checks whose key is in ``keys`` (all when None), in order.

    Raises
    ------
    ValueError
        For an unknown key (the message lists the known ones).
    """
    if keys is None:
        return REGISTRY
    keys = list(keys)
    known = {c.key for c in REGISTRY}
    unknown = [k for k in keys if k not in known]
    if unknown:
        raise ValueError(f"unknown check(s) {', '.join(unknown)}; known: "
                         f"{', '.join(c.key for c in REGISTRY)}")
    return tuple(c for c in REGISTRY if c.key in keys)


def run_check(check: Check, ctx) -> Result:
    """Run one check; an exception becomes a FAIL outcome with the error in ``found``."""
    t0 = time.perf_counter()
    try:
        outcome = check.func(ctx)
    except Exception as exc:  # noqa: BLE001 - a broken check is a FAIL, never a crash
        where = traceback.extract_tb(exc.__traceback__)[-1]
        outcome = CheckOutcome(check.number, check.claim,
                               f"error: {type(exc).__name__}: {exc} (at {where.filename}:"
                               f"{where.lineno})", FAIL)
    return Result(check, outcome, time.perf_counter() - t0)


def run_checks(ctx, checks: Sequence[Check] = REGISTRY, progress: Callable | None = None
               ) -> list[Result]:
    """Run ``checks`` in order; ``progress(result)`` is called after each."""
    results = []
    for check in checks:
        r = run_check(check, ctx)
        results.append(r)
        if progress is not None:
            progress(r)
    return results
