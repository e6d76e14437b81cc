"""The convergence test of the learning curves: flat noise is a plateau, a real rise is not."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.curves import trend


def _curves(slope_per_m: float, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(1, 41) * 25_000.0
    y = 10.0 + slope_per_m * t / 1e6 + rng.normal(0.0, 0.8, t.size)
    return {"timesteps": t, "return": y, "collisions": np.full(t.size, np.nan)}


def test_flat_noise_is_a_plateau_and_a_rise_is_not():
    flat = [trend(_curves(0.0, s), window=500_000)["return"]["plateau"] for s in range(40)]
    # 95 % intervals: about 2 of 40 flat curves may show a spurious trend, not more than 6.
    assert sum(flat) >= 34
    rising = trend(_curves(8.0, 0), window=500_000)["return"]
    assert rising["plateau"] == 0.0 and rising["slope_per_m"] - rising["ci95"] > 0
    assert rising["n"] == 21  # the evaluations within 500 k steps of the last one


def test_slope_is_exact_on_a_line():
    t = np.arange(10) * 1e5
    r = trend({"timesteps": t, "return": 3.0 - 2.0 * t / 1e6}, window=1e6)["return"]
    assert r["slope_per_m"] == pytest.approx(-2.0) and r["ci95"] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"window": 0.0}, "window must be > 0"),
        ({"window": 1e5, "metrics": ("speed",)}, "metric 'speed' is not in the curves"),
        ({"window": 1e5, "metrics": ("collisions",)}, "need 3"),
    ],
)
def test_bad_arguments_name_the_problem(kwargs, message):
    with pytest.raises(ValueError, match=message):
        trend(_curves(0.0, 1), **kwargs)
