"""Clopper-Pearson intervals and percentiles against known values."""

import math

import numpy as np
import pytest
import scipy.stats

from drake_quad.campaigns.statistics import (
    clopper_pearson, distribution_summary, rate_summary)


def test_edge_cases_have_closed_forms():
    # k = 0: upper = 1 - (alpha/2)^(1/n); k = n: lower = (alpha/2)^(1/n).
    for n in (1, 10, 300):
        lo, hi = clopper_pearson(0, n)
        assert lo == 0.0
        assert hi == pytest.approx(1 - 0.025 ** (1 / n), rel=1e-10)
        lo, hi = clopper_pearson(n, n)
        assert hi == 1.0
        assert lo == pytest.approx(0.025 ** (1 / n), rel=1e-10)
    # 300/300 successes proves >= 98.78 % at 95 % (the 300-run target).
    assert clopper_pearson(300, 300)[0] == pytest.approx(0.98778, abs=1e-5)


def test_published_value():
    # 5 of 10: the textbook exact interval (0.1871, 0.8129).
    lo, hi = clopper_pearson(5, 10)
    assert lo == pytest.approx(0.1871, abs=1e-4)
    assert hi == pytest.approx(0.8129, abs=1e-4)


@pytest.mark.parametrize("k,n", [(1, 7), (3, 20), (97, 100), (290, 300)])
def test_interval_ends_are_where_the_binomial_tails_are_alpha_over_2(k, n):
    # The definition, checked with the binomial distribution itself.
    lo, hi = clopper_pearson(k, n)
    assert scipy.stats.binom.sf(k - 1, n, lo) == pytest.approx(0.025, rel=1e-6)
    assert scipy.stats.binom.cdf(k, n, hi) == pytest.approx(0.025, rel=1e-6)


def test_rate_summary_and_bad_input():
    s = rate_summary(8, 8)
    assert s["rate"] == 1.0 and s["ci_low"] == pytest.approx(0.025 ** (1 / 8))
    for bad in [(-1, 5), (6, 5), (1, 0), (1.5, 5), (True, 5)]:
        with pytest.raises(ValueError):
            clopper_pearson(*bad)
    with pytest.raises(ValueError, match="confidence"):
        clopper_pearson(1, 5, confidence=1.5)


def test_distribution_summary_ignores_missing_values():
    v = list(range(1, 101)) + [math.nan, None, math.inf]
    s = distribution_summary(v)
    assert s["count"] == 100
    assert s["p50"] == pytest.approx(50.5)
    assert s["p95"] == pytest.approx(np.percentile(np.arange(1, 101), 95))
    assert s["max"] == 100.0
    empty = distribution_summary([math.nan])
    assert empty["count"] == 0 and math.isnan(empty["p50"])
