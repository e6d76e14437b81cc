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


def _rec(ep, ttb, sight="missing", limit=10.0, suite=None, scenario="s", controller="c"):
    m = {
        "collisions": 0,
        "collisions_by_type": {},
        "success": ttb is not None,
        "time_to_ball": ttb,
        "path_length": 1.0,
        "min_clearance": 0.1,
    }
    if sight != "missing":
        m["time_to_first_sight"] = sight
    r = {
        "type": "episode",
        "controller": controller,
        "scenario": scenario,
        "episode": ep,
        "status": "ok",
        "time_limit": limit,
        "metrics": m,
    }
    if suite is not None:
        r["suite"] = suite
    return r


def test_first_sight_and_approach_time_are_km_medians_with_censoring_by_hand():
    from agents.evaluation.summary import summarize_cell

    recs = [
        _rec(0, 3.0, sight=1.0),  # approach 2, reached
        _rec(1, None, sight=7.0),  # approach censored at 10 - 7 = 3
        _rec(2, 6.0, sight=2.0),  # approach 4
        _rec(3, 5.0, sight=0.0),  # approach 5
        _rec(4, None, sight=None),  # never seen: no approach; sight censored at 10
        _rec(5, 1.0),  # an old record: no sight metrics at all
    ]
    row = summarize_cell(recs)
    # Approach: 2 (event), 3 (censored), 4, 5. S(2) = 3/4; at 4 two at risk: S = 3/8 <= 1/2.
    # Counting the censored 3 as an event would give 3; the KM median is 4.
    assert row["approach_time"].value == 4.0 and row["approach_time"].n == 4
    # First sight: 0, 1, 2, 7 (events), 10 (censored): S(2) = 2/5 -> 2; the old record is out.
    assert row["time_to_first_sight"].value == 2.0 and row["time_to_first_sight"].n == 5
    # Time to ball is unchanged by the new metrics: all six episodes, timeouts censored at 10.
    t = np.array([3.0, 10.0, 6.0, 5.0, 10.0, 1.0])
    assert row["time_to_ball"] == km_median_ci(t, np.array([1, 0, 1, 1, 0, 1]))


def test_sight_metrics_of_old_records_are_empty_estimates():
    from agents.evaluation.summary import summarize_cell

    row = summarize_cell([_rec(0, 3.0), _rec(1, None)])
    assert row["time_to_first_sight"].n == 0 and math.isnan(row["time_to_first_sight"].value)
    assert row["approach_time"].n == 0
    assert row["time_to_ball"].n == 2


def test_summary_rows_are_tagged_with_their_suite_and_pool_within_it():
    from agents.evaluation.summary import summarize

    recs = [
        _rec(e, 2.0 + e, 0.0, scenario=s, suite=suite)
        for suite, scens in (("generalisation", ("crowd", "sudden")), (None, ("a", "b")))
        for s in scens
        for e in range(3)
    ]
    rows = summarize(recs)
    assert [(r["suite"], r["scenario"]) for r in rows] == [
        ("generalisation", "crowd"),
        ("generalisation", "sudden"),
        ("generalisation", "ALL"),
        ("library", "a"),  # no "suite" in the record: the library
        ("library", "b"),
        ("library", "ALL"),
    ]
    assert rows[2]["episodes"] == 6 and rows[5]["episodes"] == 6
    assert summarize(list(reversed(recs)))[2]["time_to_ball"] == rows[2]["time_to_ball"]
    # Ground-truth perception: first sight 0 everywhere, approach time = time to ball.
    assert rows[0]["time_to_first_sight"].value == 0.0
    assert rows[0]["approach_time"] == rows[0]["time_to_ball"]
