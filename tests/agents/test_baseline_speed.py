"""The baseline's speed profile in the env: free-field approaches faster than the straight
chaser's, and faster than the old constant 1.2 m/s reference, without collisions."""

from __future__ import annotations

import statistics

import pytest

import agents
import soccer_env  # noqa: F401  (registers the envs)
from planners.trajectory import TrajectoryConfig
from tests.agents.eval_helpers import family_episode

INSTANCES = range(8)  # open_field train


def _time_to_ball(ctrl, index: int, perception: str) -> tuple[float, int]:
    m = family_episode(ctrl, "open_field", index, perception)
    return (m["time_to_ball"] if m["time_to_ball"] is not None else 40.0), m["collisions"]


# Measured means (8 instances): ground truth 5.2 s vs chaser 5.9 s and old reference 6.5 s (the
# first turn on the spot dominates there); default perception, where the search counts too, the
# chaser takes > 1.25x as long.
@pytest.mark.parametrize(("perception", "vs_chaser"), [("none", 0.95), ("default", 0.8)])
def test_free_field_time_to_ball_beats_the_straight_chaser_and_the_old_reference(
    perception, vs_chaser
):
    old = TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5)  # the paper's constant speed
    profile = TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5, speed_profile=True)
    ctrls = {
        "baseline": agents.make("davg_lmpc", search="active", trajectory=profile),
        "old_speed": agents.make("davg_lmpc", search="active", trajectory=old),
        "chaser": agents.make("straight_chaser"),
    }
    # With noise the search decides; the old reference gets the active search too, so the
    # comparison there is the speed profile alone.
    runs = {k: [_time_to_ball(c, i, perception) for i in INSTANCES] for k, c in ctrls.items()}
    ttb = {k: [t for t, _ in v] for k, v in runs.items()}
    mean = {k: statistics.mean(v) for k, v in ttb.items()}
    assert all(c == 0 for _, c in runs["baseline"])
    assert mean["baseline"] < vs_chaser * mean["chaser"], mean
    assert mean["baseline"] < 0.9 * mean["old_speed"], mean
    wins = sum(b <= c for b, c in zip(ttb["baseline"], ttb["chaser"], strict=True))
    assert wins > len(INSTANCES) / 2, ttb  # measured 5 of 8 (ground truth), 8 of 8 (default)
