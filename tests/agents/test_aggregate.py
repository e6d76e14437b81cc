"""rliable aggregates over tasks: time-score normalisation, pairing, IQM, probability of
improvement, deterministic seeding that leaves numpy's global RNG alone."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy import stats

from agents.evaluation.aggregate import (
    _rliable,
    aggregate,
    aggregate_markdown,
    score_table,
    time_score,
)

FAST = {"reps": 100, "poi_reps": 40}


def rec(controller, scenario, episode, ttb, lb=2.0, collisions=0, status="ok", limit=10.0):
    m = {"collisions": collisions, "success": ttb is not None, "time_to_ball": ttb}
    if lb is not None:
        m["time_to_ball_lower_bound"] = lb
    return {
        "type": "episode",
        "suite": "generalisation",
        "controller": controller,
        "scenario": scenario,
        "episode": episode,
        "status": status,
        "time_limit": limit,
        "metrics": m if status == "ok" else None,
    }


def test_time_score_is_the_lower_bound_over_the_time_and_zero_on_a_timeout():
    assert time_score(rec("a", "f", 0, 4.0, lb=2.0)) == 0.5
    assert time_score(rec("a", "f", 0, 1.5, lb=2.0)) == 1.0  # no later than the bound
    assert time_score(rec("a", "f", 0, None, lb=2.0)) == 0.0  # never reached
    assert time_score(rec("a", "f", 0, 4.0, lb=None), "time_limit") == pytest.approx(0.6)
    assert time_score(rec("a", "f", 0, None, lb=None), "time_limit") == 0.0


def test_missing_lower_bounds_fall_back_to_the_time_limit_for_the_whole_table():
    recs = [rec(c, "f", e, 4.0, lb=None if e == 1 else 2.0) for c in "ab" for e in range(3)]
    table = score_table(recs, "generalisation")
    assert table.normalisation == "time_limit"
    assert np.allclose(table.scores["time_score"]["a"], 0.6)
    assert any("time_to_ball_lower_bound missing" in n for n in table.notes)
    full = score_table([rec(c, "f", e, 4.0) for c in "ab" for e in range(3)], "generalisation")
    assert full.normalisation == "lower_bound" and not full.notes
    assert np.allclose(full.scores["time_score"]["a"], 0.5)


def test_pairing_keeps_only_episodes_every_controller_has_and_equalises_run_counts():
    recs = [rec(c, t, e, 3.0) for c in "ab" for t in ("f", "g") for e in range(4)]
    recs = [
        r
        for r in recs
        if not (r["controller"] == "b" and r["scenario"] == "f" and r["episode"] == 2)
    ]
    recs.append(rec("a", "g", 9, 3.0))  # only a ran it
    recs = [
        rec("a", "g", 1, None, status="failed")
        if (r["controller"], r["scenario"], r["episode"]) == ("a", "g", 1)
        else r
        for r in recs
    ]
    table = score_table(recs, "generalisation")
    # f: 0, 1, 3 paired (b lacks 2); g: 0, 2, 3 (a failed 1, 9 only for a): 3 runs each.
    assert table.tasks == ["f", "g"] and table.runs == [[0, 1, 3], [0, 2, 3]]
    assert table.scores["success"]["a"].shape == (3, 2)
    assert any("left out" in n for n in table.notes)
    # Unequal counts: g keeps its first 2 by episode index when f has only 2.
    fewer = [r for r in recs if not (r["scenario"] == "f" and r["episode"] == 3)]
    t2 = score_table(fewer, "generalisation")
    assert t2.runs == [[0, 1], [0, 2]] and t2.n_runs == 2
    assert any("unequal paired run counts (f: 2, g: 3)" in n for n in t2.notes)
    # Other suites' records are not part of this suite's table.
    lib = dict(recs[0], suite="library", scenario="paper_fig10")
    assert score_table([*recs, lib], "generalisation").tasks == ["f", "g"]


def _scored(seed=0):
    """Three controllers on three families x 8 instances, time scores drawn at random."""
    rng = np.random.default_rng(seed)
    recs = []
    for c, scale in (("fast", 0.9), ("mid", 0.5), ("slow", 0.2)):
        for t in ("crowd", "open_field", "sudden"):
            for e in range(8):
                s = float(np.clip(scale + rng.normal(0, 0.05), 0.05, 1.0))
                recs.append(rec(c, t, e, 2.0 / s, lb=2.0, collisions=int(c == "fast" and e < 3)))
    return recs


def test_iqm_is_the_quarter_trimmed_mean_and_a_dominating_controller_improves_with_p_1():
    table = score_table(_scored(), "generalisation")
    agg = aggregate(table, **FAST)
    for c in table.controllers:
        flat = table.scores["time_score"][c].ravel()
        iqm = agg["iqm"]["time_score"][c]
        assert iqm["value"] == pytest.approx(stats.trim_mean(flat, 0.25))
        assert iqm["low"] <= iqm["value"] <= iqm["high"]
        assert agg["mean"]["time_score"][c]["value"] == pytest.approx(flat.mean())
    assert agg["mean"]["collisions"]["fast"]["value"] == pytest.approx(3 / 8)
    assert agg["mean"]["collision_free"]["fast"]["value"] == pytest.approx(5 / 8)
    pairs = {(p["x"], p["y"]): p for p in agg["probability_of_improvement"]["time_score"]}
    assert set(pairs) == {("fast", "mid"), ("fast", "slow")}  # the first one is the reference
    fast_slow = pairs[("fast", "slow")]
    assert (fast_slow["value"], fast_slow["low"], fast_slow["high"]) == (1.0, 1.0, 1.0)
    cf = {(p["x"], p["y"]): p["value"] for p in agg["probability_of_improvement"]["collision_free"]}
    assert cf[("fast", "mid")] == pytest.approx(5 / 16)
    other = aggregate(table, **FAST, reference="mid")
    cf = {
        (p["x"], p["y"]): p["value"] for p in other["probability_of_improvement"]["collision_free"]
    }
    assert set(cf) == {("mid", "fast"), ("mid", "slow")} and cf[("mid", "slow")] == 0.5
    assert cf[("mid", "fast")] == pytest.approx(11 / 16)  # P(Y > X) = 1 - P(X > Y)
    with pytest.raises(ValueError, match="reference 'nobody'"):
        aggregate(table, **FAST, reference="nobody")
    text = aggregate_markdown(agg)
    iqm_fast = agg["iqm"]["time_score"]["fast"]["value"]
    assert f"| fast | {iqm_fast:.2f} [" in text
    assert "| fast | slow | 1.00 [1.00, 1.00] |" in text


def test_aggregates_are_seeded_and_leave_the_global_rng_as_they_found_it():
    recs = _scored(1)
    np.random.seed(123)  # noqa: NPY002  (the test sets the global state it then checks)
    before = np.random.get_state()  # noqa: NPY002
    a = aggregate(score_table(recs, "generalisation"), **FAST)
    after = np.random.get_state()  # noqa: NPY002
    assert before[0] == after[0] and np.array_equal(before[1], after[1]) and before[2] == after[2]
    np.random.seed(7)  # noqa: NPY002
    b = aggregate(score_table(list(reversed(recs)), "generalisation"), **FAST)
    assert a == b
    # A controller's intervals do not depend on which others are evaluated with it.
    two = aggregate(score_table(recs, "generalisation", ["fast", "slow"]), **FAST)
    assert two["iqm"]["time_score"]["slow"] == a["iqm"]["time_score"]["slow"]
    assert two["probability_of_improvement"] == {
        k: [p for p in v if p["y"] == "slow"] for k, v in a["probability_of_improvement"].items()
    }


def test_missing_rliable_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "rliable", None)
    with pytest.raises(ImportError, match=r"'eval' extra"):
        _rliable()
