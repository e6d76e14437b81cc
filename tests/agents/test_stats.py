"""Bootstrap CIs and the Kaplan-Meier median against a literal product-limit oracle."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.evaluation.stats import km_median, km_median_ci, mean_ci


def km_oracle(times, reached):
    """Literal product-limit estimator: S(t) = prod over event times t_i <= t of (1 - d_i/n_i);
    the median is the smallest event time with S <= 0.5."""
    s = 1.0
    for t in sorted(set(np.asarray(times)[np.asarray(reached, bool)])):
        at_risk = sum(1 for x in times if x >= t)
        events = sum(1 for x, e in zip(times, reached, strict=True) if e and x == t)
        s *= 1.0 - events / at_risk
        if s <= 0.5 + 1e-12:
            return float(t)
    return math.inf


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.tuples(st.integers(1, 30), st.booleans()), min_size=1, max_size=25))
def test_km_median_matches_the_product_limit_oracle(data):
    times = np.array([float(t) for t, _ in data])
    reached = np.array([e for _, e in data])
    assert km_median(times, reached) == km_oracle(times, reached)


def test_km_median_without_censoring_is_the_lower_sample_median_and_censoring_raises_it():
    t = np.array([5.0, 6.0, 7.0, 8.0])
    assert km_median(t, np.ones(4, bool)) == 6.0
    # Two timeouts at 30 s: ignoring them (dropping) would give 6; KM gives a later median.
    t2 = np.array([5.0, 6.0, 7.0, 8.0, 30.0, 30.0])
    assert km_median(t2, np.array([1, 1, 1, 1, 0, 0], bool)) == 7.0
    assert km_median(t2, np.zeros(6, bool)) == math.inf


def test_km_median_ci_brackets_the_estimate_and_is_deterministic():
    rng = np.random.default_rng(0)
    t = rng.uniform(3, 20, 30)
    reached = t < 15
    t[~reached] = 15.0
    a, b = km_median_ci(t, reached), km_median_ci(t, reached)
    assert a == b
    assert a.low <= a.value <= a.high


def test_mean_ci_covers_the_mean_and_handles_degenerate_samples():
    x = np.array([0, 1, 0, 2, 1, 0, 0, 3, 1, 0], float)
    e = mean_ci(x)
    assert e.low <= x.mean() <= e.high and e.low < e.high and e.n == 10
    z = mean_ci(np.zeros(8))
    assert (z.value, z.low, z.high) == (0.0, 0.0, 0.0)
    one = mean_ci([2.0])
    assert one.value == 2.0 and math.isnan(one.low)
    assert mean_ci([]).n == 0
    assert mean_ci([1.0, float("nan"), 3.0]).n == 2  # undefined values are skipped


def test_mean_ci_coverage_on_normal_samples_is_near_95_percent():
    rng = np.random.default_rng(1)
    hits = sum(
        (lambda e: e.low <= 1.0 <= e.high)(mean_ci(rng.normal(1.0, 1.0, 40), seed=k))
        for k in range(60)
    )
    assert 48 <= hits <= 60
