"""Statistics of Monte-Carlo campaigns: exact binomial bounds and Wald's SPRT.

A campaign of N independent runs drawn from the file's ``scenario`` distribution
that shows k runs with a property violation gives the one-sided Clopper-Pearson
upper bound p_U on the violation probability p: P(p <= p_U) >= c over repeated
campaigns, exactly (no normal approximation).  With k = 0 it has the closed form
1 - (1 - c)^(1/N); with k = N it is 1.

Sequential stopping uses Wald's sequential probability ratio test between
H0: p <= p0 and H1: p >= p1 (p0 < target < p1, the indifference region), with error
probabilities alpha (rejecting H0 when it holds) and beta (accepting H0 when H1
holds).  The runs are consumed in seed order, so the decision and the number of runs
it took do not depend on how the campaign was chunked or parallelised.
"""
from __future__ import annotations

__all__ = ["clopper_pearson_upper", "clopper_pearson_lower", "clopper_pearson_interval",
           "SPRT", "SPRTDecision", "sprt_decide", "DEFAULT_CONFIDENCE"]

import math
from dataclasses import dataclass
from typing import Iterable


#: Confidence level of the bounds when none is given.
DEFAULT_CONFIDENCE = 0.95


def _check(k: int, n: int, confidence: float) -> None:
    if not (isinstance(n, (int,)) or float(n).is_integer()) or n < 0:
        raise ValueError(f"n={n!r}: expected a number of runs >= 0")
    if not 0 <= k <= n:
        raise ValueError(f"k={k!r}: expected 0 <= k <= n={n}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence!r}: expected 0 < confidence < 1")


def clopper_pearson_upper(k: int, n: int, confidence: float = DEFAULT_CONFIDENCE
                          ) -> float:
    """One-sided Clopper-Pearson upper bound on a binomial probability.

    Parameters
    ----------
    k : int
        Number of "successes" (here: runs violating the property), 0 <= k <= n.
    n : int
        Number of independent runs.
    confidence : float
        Confidence level c in (0, 1).

    Returns
    -------
    float
        p_U with P_p(K <= k) = 1 - c at p = p_U, i.e. ``beta.ppf(c, k + 1, n - k)``;
        1 - (1 - c)**(1/n) when k = 0; 1 when k = n (or n = 0).
    """
    _check(k, n, confidence)
    if n == 0 or k == n:
        return 1.0
    if k == 0:
        # Closed form, and exact where the beta quantile would lose digits.
        return -math.expm1(math.log1p(-confidence) / n)
    from scipy import stats as _stats  # noqa: PLC0415 - slow import, only when needed
    return float(_stats.beta.ppf(confidence, k + 1, n - k))


def clopper_pearson_lower(k: int, n: int, confidence: float = DEFAULT_CONFIDENCE
                          ) -> float:
    """One-sided Clopper-Pearson lower bound (0 when k = 0): ``beta.ppf(1-c, k, n-k+1)``."""
    _check(k, n, confidence)
    if k == 0:
        return 0.0
    if k == n:
        return math.exp(math.log1p(-confidence) / n)
    from scipy import stats as _stats  # noqa: PLC0415
    return float(_stats.beta.ppf(1 - confidence, k, n - k + 1))


def clopper_pearson_interval(k: int, n: int, confidence: float = DEFAULT_CONFIDENCE
                             ) -> tuple[float, float]:
    """Two-sided Clopper-Pearson interval at level ``confidence`` (each tail (1-c)/2)."""
    _check(k, n, confidence)
    tail = (1 - confidence) / 2
    return (clopper_pearson_lower(k, n, 1 - tail) if k else 0.0,
            clopper_pearson_upper(k, n, 1 - tail) if k < n else 1.0)


@dataclass(frozen=True)
class SPRT:
    """Wald's sequential probability ratio test for a Bernoulli probability.

    Parameters
    ----------
    target : float
        The probability p* the violation probability should stay below.
    indifference : float
        Half-width delta of the indifference region: H0 is p <= p0 = target - delta,
        H1 is p >= p1 = target + delta.  Default (None): target / 2.
    alpha, beta : float
        Error probabilities of the test (type I: deciding "above target" when
        p <= p0; type II: deciding "below target" when p >= p1).
    """

    target: float
    indifference: float | None = None
    alpha: float = 0.05
    beta: float = 0.05

    def __post_init__(self) -> None:
        if not 0 < self.target < 1:
            raise ValueError(f"target={self.target!r}: expected 0 < target < 1")
        if not (0 < self.alpha < 0.5 and 0 < self.beta < 0.5):
            raise ValueError("alpha and beta: expected values in (0, 0.5)")
        p0, p1 = self.p0, self.p1
        if not 0 < p0 < p1 < 1:
            raise ValueError(f"indifference={self.indifference!r}: expected "
                             f"0 < target - indifference < target + indifference < 1")

    @property
    def delta(self) -> float:
        return self.target / 2 if self.indifference is None else float(self.indifference)

    @property
    def p0(self) -> float:
        return self.target - self.delta

    @property
    def p1(self) -> float:
        return self.target + self.delta

    @property
    def bounds(self) -> tuple[float, float]:
        """(accept-H0, accept-H1) thresholds on the log likelihood ratio."""
        return (math.log(self.beta / (1 - self.alpha)),
                math.log((1 - self.beta) / self.alpha))

    def log_ratio(self, k: int, n: int) -> float:
        """log L1/L0 after k violations in n runs."""
        return (k * math.log(self.p1 / self.p0)
                + (n - k) * math.log((1 - self.p1) / (1 - self.p0)))

    def to_dict(self) -> dict:
        return {"target": self.target, "p0": self.p0, "p1": self.p1,
                "alpha": self.alpha, "beta": self.beta}


@dataclass(frozen=True)
class SPRTDecision:
    """Outcome of an SPRT over a sequence of runs.

    ``decision`` is "below_target" (H0 accepted), "above_target" (H1 accepted) or
    "undecided"; ``runs`` the number of runs consumed (the decision index, or all);
    ``violations`` the violations among them; ``log_ratio`` the final statistic.
    """

    decision: str
    runs: int
    violations: int
    log_ratio: float


def sprt_decide(test: SPRT, outcomes: Iterable[bool]) -> SPRTDecision:
    """Run ``test`` over Bernoulli ``outcomes`` (True = violation) in order.

    Stops at the first run where the log likelihood ratio leaves
    (log(beta/(1-alpha)), log((1-beta)/alpha)).
    """
    low, high = test.bounds
    up = math.log(test.p1 / test.p0)
    down = math.log((1 - test.p1) / (1 - test.p0))
    llr, n, k = 0.0, 0, 0
    for bad in outcomes:
        n += 1
        if bad:
            k += 1
            llr += up
        else:
            llr += down
        if llr <= low:
            return SPRTDecision("below_target", n, k, llr)
        if llr >= high:
            return SPRTDecision("above_target", n, k, llr)
    return SPRTDecision("undecided", n, k, llr)
