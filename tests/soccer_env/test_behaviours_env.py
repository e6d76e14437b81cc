"""Behaviours in the real (pymunk) env: the interceptor measurably blocks a go-to-ball robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

import soccer_env
from soccer_env.behaviours.skill import turn_and_run
from soccer_env.config import RobotConfig
from soccer_env.envs.actions import command_to_action
from soccer_env.scenarios import RobotSpec, scenario_from_dict


def blocking_episode(opponent: str, tier: str, seed: int) -> dict:
    """blue_0 runs a straight line to the ball (ground truth, no avoidance); red_0 starts 3 m off
    that line, facing away from blue, and plays ``opponent``."""
    params = {"tier": tier, "target": "blue_0"} if opponent == "interceptor" else {}
    scenario = scenario_from_dict(
        {
            "name": "interceptor_block",
            "ball": [3.0, 0.0],
            "time_limit": 15.0,
            "robots": [
                RobotSpec(team="blue", pose=(-4.0, 0.0, 0.0)),
                RobotSpec(
                    team="red", pose=(1.0, 3.0, -math.pi / 2), behaviour=opponent, params=params
                ),
            ],
        }
    )
    env = soccer_env.parallel_env(info_mode="full", scenario=scenario, perception="default")
    robot = RobotConfig()
    _, info = env.reset(seed=seed)
    for _ in range(400):
        truth = info["blue_0"]["truth"]
        cmd = turn_and_run(truth["pose"], truth["ball"], 1.5, slow_radius=0.1)
        _, _, _, _, info = env.step({"blue_0": command_to_action(cmd, robot)})
        if "episode_metrics" in info["blue_0"]:
            return info["blue_0"]["episode_metrics"]
    raise AssertionError("episode did not end")


@pytest.mark.parametrize("tier", ["medium", "hard"])
def test_interceptor_raises_collisions_and_time_to_ball(tier: str) -> None:
    seeds = (0, 1)
    passive = [blocking_episode("idle", tier, s) for s in seeds]
    blocked = [blocking_episode("interceptor", tier, s) for s in seeds]
    assert all(m["collisions"] == 0 and m["time_to_ball"] is not None for m in passive)
    assert sum(m["collisions"] for m in blocked) >= len(seeds)
    t_passive = np.mean([m["time_to_ball"] for m in passive])
    t_blocked = np.mean([m["time_to_ball"] or 15.0 for m in blocked])
    assert t_blocked > t_passive + 0.2
