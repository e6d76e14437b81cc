"""Across-seed aggregates: the runs are the seeds, the tasks the families; IQM against scipy's
trimmed mean, CIs that bracket the point, determinism, and clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from agents.rl.seed_aggregate import seed_aggregate, seed_matrices
from agents.rl.seed_cli import main

TASKS = ("open_field", "crowd", "sudden", "inside")


def _records(rng: np.random.Generator) -> list[dict]:
    recs = []
    for ctrl, p in (("a0", 0.9), ("a1", 0.7), ("a2", 0.8), ("b0", 0.4), ("b1", 0.5), ("b2", 0.3)):
        for task in TASKS:
            for ep in range(6):
                ok = bool(rng.random() < p)
                recs.append(
                    {
                        "type": "episode",
                        "controller": ctrl,
                        "suite": "generalisation",
                        "scenario": task,
                        "episode": ep,
                        "status": "ok",
                        "metrics": {
                            "success": ok,
                            "collisions": int(rng.integers(0, 3)),
                            "time_to_ball": float(rng.uniform(3, 9)) if ok else None,
                            "time_to_ball_lower_bound": 2.5,
                        },
                    }
                )
    return recs


RECIPES = {"A": ["a0", "a1", "a2"], "B": ["b0", "b1", "b2"]}


def test_matrices_are_seed_by_task_means():
    recs = _records(np.random.default_rng(0))
    mats, tasks, _ = seed_matrices(recs, "generalisation", RECIPES)
    assert sorted(tasks) == sorted(TASKS)
    a = mats["success"]["A"]
    assert a.shape == (3, len(TASKS))
    for i, c in enumerate(RECIPES["A"]):
        for j, t in enumerate(tasks):
            eps = [r for r in recs if r["controller"] == c and r["scenario"] == t]
            assert a[i, j] == pytest.approx(np.mean([r["metrics"]["success"] for r in eps]))


def test_aggregate_matches_oracles_and_is_deterministic():
    recs = _records(np.random.default_rng(1))
    mats, _, _ = seed_matrices(recs, "generalisation", RECIPES)
    agg = seed_aggregate(recs, "generalisation", RECIPES, reps=300)
    for label in RECIPES:
        ts = mats["time_score"][label]
        iqm = agg["iqm"]["time_score"][label]
        assert iqm["value"] == pytest.approx(stats.trim_mean(ts.ravel(), 0.25))
        assert iqm["low"] <= iqm["value"] <= iqm["high"]
        assert agg["mean"]["success"][label]["value"] == pytest.approx(
            mats["success"][label].mean()
        )
        seeds = agg["per_seed"][label]
        assert list(seeds) == RECIPES[label]
        for i, c in enumerate(RECIPES[label]):
            assert seeds[c]["min_task_success"] == pytest.approx(mats["success"][label][i].min())
    assert agg["mean"]["success"]["A"]["value"] > agg["mean"]["success"]["B"]["value"]
    np.random.seed(123)  # noqa: NPY002 - the aggregate must neither read nor move the global RNG
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    again = seed_aggregate(recs, "generalisation", RECIPES, reps=300)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    assert json.dumps(again, sort_keys=True) == json.dumps(agg, sort_keys=True)


def test_errors_name_the_problem():
    recs = _records(np.random.default_rng(2))
    with pytest.raises(ValueError, match="no records for controller"):
        seed_aggregate(recs, "generalisation", {"A": ["a0", "zz"]})
    with pytest.raises(ValueError, match="more than one recipe"):
        seed_aggregate(recs, "generalisation", {"A": ["a0"], "B": ["a0"]})
    with pytest.raises(ValueError, match="names no controller"):
        seed_aggregate(recs, "generalisation", {"A": []})


def test_cli_writes_tables(tmp_path, capsys):
    recs = _records(np.random.default_rng(3))
    path = tmp_path / "r.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in recs))
    out, js = tmp_path / "t.md", tmp_path / "t.json"
    argv = ["--records", str(path), "--recipe", "A=a0,a1,a2", "--recipe", "B=b0,b1,b2"]
    assert main([*argv, "--out", str(out), "--json", str(js), "--reps", "200"]) == 0
    text = out.read_text()
    assert "| A | 3 |" in text and "`b2`" in text
    assert set(json.loads(js.read_text())["iqm"]["time_score"]) == {"A", "B"}
    with pytest.raises(SystemExit, match="no records for controller"):
        main(["--records", str(path), "--recipe", "A=a0,nope"])
    with pytest.raises(SystemExit):
        main(["--recipe", "bad"])
