"""verify.stats: exact Clopper-Pearson bounds and Wald's SPRT."""
import math

import pytest
from hypothesis import given, settings, strategies as st
from scipy import stats

from verify.stats import (SPRT, clopper_pearson_interval, clopper_pearson_lower,
                          clopper_pearson_upper, sprt_decide)


@pytest.mark.parametrize("n", [1, 2, 10, 100, 1000, 10000])
@pytest.mark.parametrize("c", [0.9, 0.95, 0.99])
def test_upper_bound_with_no_violation_is_the_closed_form(n, c):
    assert clopper_pearson_upper(0, n, c) == pytest.approx(1 - (1 - c) ** (1 / n),
                                                           rel=1e-12)
    assert clopper_pearson_upper(0, n, c) == pytest.approx(stats.beta.ppf(c, 1, n),
                                                           rel=1e-9)


@pytest.mark.parametrize("n", [2, 7, 50, 1000])
@pytest.mark.parametrize("c", [0.8, 0.95, 0.999])
def test_upper_bound_is_the_beta_quantile(n, c):
    for k in sorted({1, 2, n // 3, n // 2, n - 1}):
        if 0 < k < n:
            assert clopper_pearson_upper(k, n, c) == pytest.approx(
                stats.beta.ppf(c, k + 1, n - k), rel=1e-12)


def test_all_violating_and_empty_campaigns_bound_one():
    assert clopper_pearson_upper(5, 5) == 1.0
    assert clopper_pearson_upper(0, 0) == 1.0


def test_the_paper_numbers_three_in_a_thousand():
    # 0 of 1000 at 95 %: the "rule of three", 3/N.
    assert clopper_pearson_upper(0, 1000, 0.95) == pytest.approx(0.002991, abs=2e-6)


@given(st.integers(1, 400), st.data(), st.floats(0.5, 0.999))
@settings(max_examples=60, deadline=None)
def test_exact_coverage_definition(n, data, c):
    """At p = p_U the probability of seeing <= k violations is exactly 1 - c."""
    k = data.draw(st.integers(0, n - 1))
    p = clopper_pearson_upper(k, n, c)
    assert stats.binom.cdf(k, n, p) == pytest.approx(1 - c, rel=1e-6, abs=1e-12)
    # Monotone: more violations, larger bound; more runs, smaller bound.
    if k + 1 < n:
        assert clopper_pearson_upper(k + 1, n, c) > p
    assert clopper_pearson_upper(k, n + 1, c) < p


def test_lower_bound_and_interval():
    assert clopper_pearson_lower(0, 10) == 0.0
    lo, hi = clopper_pearson_interval(3, 20, 0.95)
    assert lo == pytest.approx(stats.beta.ppf(0.025, 3, 18))
    assert hi == pytest.approx(stats.beta.ppf(0.975, 4, 17))
    assert clopper_pearson_lower(20, 20, 0.95) == pytest.approx(0.05 ** (1 / 20))


@pytest.mark.parametrize("args", [(-1, 5, 0.9), (6, 5, 0.9), (1, 5, 1.0), (1, 5, 0.0)])
def test_bad_arguments(args):
    with pytest.raises(ValueError):
        clopper_pearson_upper(*args)


def test_sprt_accepts_below_target_after_the_predicted_number_of_clean_runs():
    test = SPRT(target=0.01)                 # p0 = 0.005, p1 = 0.015
    low, _ = test.bounds
    step = math.log((1 - test.p1) / (1 - test.p0))
    predicted = math.ceil(low / step)
    d = sprt_decide(test, [False] * 5000)
    assert d.decision == "below_target" and d.runs == predicted and d.violations == 0


def test_sprt_accepts_above_target_when_violations_are_frequent():
    d = sprt_decide(SPRT(target=0.01, alpha=0.01, beta=0.01), [True, False] * 50)
    assert d.decision == "above_target" and d.runs < 20


def test_sprt_undecided_and_validation():
    assert sprt_decide(SPRT(target=0.2), [False, True]).decision == "undecided"
    with pytest.raises(ValueError):
        SPRT(target=0.01, indifference=0.02)
    with pytest.raises(ValueError):
        SPRT(target=1.5)
