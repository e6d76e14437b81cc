"""Learning curves across seeds: mean and bootstrap CI on a common grid, steps or wall-clock."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.seed_curves import plot_seed_curves, seed_curve


def run(scale: float, stop: float = 1e6, wall_per_step: float = 1e-3) -> dict[str, np.ndarray]:
    t = np.linspace(1e5, stop, 10)
    return {
        "timesteps": t,
        "return": scale * t / 1e6,
        "wall_time": t * wall_per_step,
        "success_rate": np.full(10, 0.5),
    }


def test_mean_over_seeds_on_the_overlap_with_a_ci_that_contains_it():
    runs = [run(1.0), run(2.0), run(3.0, stop=8e5)]
    c = seed_curve(runs, "return", points=8)
    assert c["x"][0] == 1e5 and c["x"][-1] == 8e5  # stops at the shortest run
    np.testing.assert_allclose(c["mean"], 2.0 * c["x"] / 1e6)  # linear curves: exact average
    assert np.all(c["low"] <= c["mean"]) and np.all(c["mean"] <= c["high"])
    assert np.all(c["high"] - c["low"] > 0) and int(c["seeds"]) == 3
    again = seed_curve(runs, "return", points=8)
    np.testing.assert_array_equal(again["low"], c["low"])  # seeded bootstrap


def test_identical_seeds_have_a_point_interval_and_wall_clock_is_an_axis():
    c = seed_curve([run(1.0, wall_per_step=2e-3)] * 3, "success_rate", axis="wall_time")
    np.testing.assert_allclose(c["low"], c["high"])
    assert c["x"][-1] == pytest.approx(2000.0)


def test_errors_name_what_is_missing():
    old = run(1.0)
    del old["wall_time"]
    with pytest.raises(ValueError, match="no 'wall_time'"):
        seed_curve([old], axis="wall_time")
    with pytest.raises(ValueError, match="axis must be one of"):
        seed_curve([run(1.0)], axis="episodes")
    with pytest.raises(ValueError, match="do not overlap"):
        a, b = run(1.0, stop=2e5), run(1.0)
        b["timesteps"] = b["timesteps"] + 5e6
        seed_curve([a, b])


def test_plot_writes_one_png_per_metric(tmp_path, monkeypatch):
    import agents.rl.seed_curves as sc

    monkeypatch.setattr(sc, "load_curves", lambda d: run(float(str(d)[-1])))
    paths = plot_seed_curves({"PPO": ["s1", "s2"], "SAC": ["s3"]}, tmp_path, metrics=("return",))
    assert [p.name for p in paths] == ["seeds_return.png"] and paths[0].stat().st_size > 5000
