"""Time to first sight of the ball, the time-to-ball lower bound and the ``ball_known`` option."""

from __future__ import annotations

import math

import numpy as np
import pytest

import soccer_env
from soccer_env.config import RobotConfig
from soccer_env.envs.actions import command_to_action
from soccer_env.scenarios import scenario_from_dict

TURN = np.array([0.0, 0.0, 1.0, 0.0], np.float32)  # turn on the spot at omega_max
STAND = np.zeros(4, np.float32)
SEEN_NO_MISS = {"preset": "default", "p_miss_ball": 0.0}


def behind(time_limit: float = 4.0, **extra) -> soccer_env.scenarios.Scenario:
    """blue_0 at (-4, 0) facing +x with the ball 2 m behind it at (-6, 0); blue_1 2 m from the
    ball, facing it."""
    robots = [
        {"team": "blue", "pose": [-4.0, 0.0, 0.0]},
        {"team": "blue", "pose": [-6.0, 2.0, -math.pi / 2]},
    ]
    return scenario_from_dict(
        {"name": "behind", "robots": robots, "ball": [-6.0, 0.0], "time_limit": time_limit, **extra}
    )


def run(env, seed: int, actions: dict[str, np.ndarray]):
    """Roll out fixed per-agent actions; per step (reset included): time, percepts, infos."""
    _, infos = env.reset(seed=seed)
    steps = [(env.world_state.time, list(env.percepts), infos)]
    metrics: dict[str, dict] = {}
    while env.agents:
        _, _, _, _, infos = env.step({a: actions[a] for a in env.agents})
        steps.append((env.world_state.time, list(env.percepts), infos))
        for agent, info in infos.items():
            if "episode_metrics" in info:
                metrics[agent] = info["episode_metrics"]
    return steps, metrics


def test_ground_truth_sees_the_ball_at_reset() -> None:
    for seed in range(3):
        env = soccer_env.parallel_env(info_mode="full", scenario=behind(time_limit=0.5))
        _, metrics = run(env, seed, {"blue_0": TURN, "blue_1": STAND})
        assert set(metrics) == {"blue_0", "blue_1"}
        for m in metrics.values():
            assert m["time_to_first_sight"] == 0.0


def test_first_sight_is_the_first_step_whose_percept_shows_the_ball() -> None:
    env = soccer_env.parallel_env(info_mode="full", scenario=behind(), perception=SEEN_NO_MISS)
    steps, metrics = run(env, 0, {"blue_0": TURN, "blue_1": STAND})
    for _, percepts, infos in steps:
        for agent, info in infos.items():  # info publishes the percept's flag
            assert info["estimate"]["ball_visible"] == percepts[env._index[agent]].ball_visible
    first = next(t for t, percepts, _ in steps if percepts[0].ball_visible)
    assert first > 0.5  # it had to turn more than 90 degrees first
    assert metrics["blue_0"]["time_to_first_sight"] == first
    # blue_1 faces the ball from the start: robots are tracked separately, by index
    assert steps[0][1][1].ball_visible
    assert metrics["blue_1"]["time_to_first_sight"] == 0.0


def test_never_seen_is_none() -> None:
    env = soccer_env.parallel_env(
        info_mode="full", scenario=behind(time_limit=1.0), perception=SEEN_NO_MISS
    )
    steps, metrics = run(env, 0, {"blue_0": STAND, "blue_1": STAND})
    assert len(steps) == 21  # reset + 1 s at 20 Hz
    assert not any(percepts[0].ball_visible for _, percepts, _ in steps)
    assert metrics["blue_0"]["time_to_first_sight"] is None
    assert metrics["blue_1"]["time_to_first_sight"] == 0.0


def ball_known_runs(seed: int, base: dict):
    """The same seed and actions with and without ``ball_known`` (a person stands in front of
    blue_0, so there are obstacles to compare)."""
    sc = behind(time_limit=5.0, humans=[{"position": [-2.5, 0.3]}])
    acts = {"blue_0": STAND, "blue_1": STAND}
    off = run(soccer_env.parallel_env(info_mode="full", scenario=sc, perception=base), seed, acts)
    known = {**base, "ball_known": True}
    on = run(soccer_env.parallel_env(info_mode="full", scenario=sc, perception=known), seed, acts)
    return off, on


def test_ball_known_reports_the_true_ball_with_zero_range_noise() -> None:
    (off_steps, off_m), (on_steps, on_m) = ball_known_runs(4, {"preset": "default"})
    assert on_m["blue_0"]["time_to_first_sight"] == 0.0
    assert off_m["blue_0"]["time_to_first_sight"] is None  # the camera alone never sees it
    errors = []
    for (t, p_off, _), (t_on, p_on, _) in zip(off_steps, on_steps, strict=True):
        assert t == t_on
        for q in p_on:
            assert q.ball_visible and q.ball_age == 0.0
            errors.append(q.ball - np.array([-6.0, 0.0]))  # the ball stays where it is
        # what the design guarantees: the pose and obstacle streams are untouched
        for a, b in zip(p_off, p_on, strict=True):
            np.testing.assert_array_equal(a.pose, b.pose)
            np.testing.assert_array_equal(a.velocity, b.velocity)
            np.testing.assert_array_equal(a.obstacles, b.obstacles)
            np.testing.assert_array_equal(a.obstacle_ids, b.obstacle_ids)
            np.testing.assert_array_equal(a.obstacle_velocity, b.obstacle_velocity)
            np.testing.assert_array_equal(a.obstacle_age, b.obstacle_age)
    assert any(p[0].obstacles.shape[0] for _, p, _ in on_steps)  # the person was compared
    err = np.array(errors)
    assert np.abs(err).max() < 0.15  # 5 sigma of detection_noise (0.03 m)
    assert 0.024 < err.std() < 0.036  # noisy, with the zero-range std, not the 2 m one
    assert abs(err.mean()) < 0.01
    # per robot and step its own draw
    assert not np.array_equal(on_steps[3][1][0].ball, on_steps[3][1][1].ball)


def test_ball_known_is_reproducible_and_exact_without_detection_noise() -> None:
    (_, _), (a, _) = ball_known_runs(2, {"preset": "default"})
    (_, _), (b, _) = ball_known_runs(2, {"preset": "default"})
    for (_, pa, _), (_, pb, _) in zip(a, b, strict=True):
        for qa, qb in zip(pa, pb, strict=True):
            np.testing.assert_array_equal(qa.ball, qb.ball)
    (_, _), (exact, _) = ball_known_runs(2, {"preset": "default", "detection_noise": 0.0})
    for _, percepts, infos in exact:
        for q in percepts:
            np.testing.assert_array_equal(q.ball, [-6.0, 0.0])
        assert all(i["estimate"]["ball_visible"] for i in infos.values())


def test_lower_bound_hand_computed() -> None:
    robots = [
        {"team": "blue", "pose": [-4.0, 0.0, 2.0]},  # heading does not matter
        {"team": "blue", "pose": [-1.0, 0.5, 0.0]},  # within reach of the ball at the start
    ]
    sc = scenario_from_dict(
        {"name": "lb", "robots": robots, "ball": [-1.0, 0.0], "time_limit": 0.2}
    )
    acts = {"blue_0": STAND, "blue_1": STAND}
    _, m = run(soccer_env.parallel_env(info_mode="full", scenario=sc), 0, acts)
    # gap 3 - 0.3 (robot) - 0.11 (ball) = 2.59 m, minus reach 0.15 m, at 2 m/s
    assert m["blue_0"]["time_to_ball_lower_bound"] == pytest.approx(1.22)
    assert m["blue_1"]["time_to_ball_lower_bound"] == 0.0  # gap 0.09 m <= reach
    _, slow = run(
        soccer_env.parallel_env(info_mode="full", scenario=sc, robot={"vx_max": 1.0}), 0, acts
    )
    assert slow["blue_0"]["time_to_ball_lower_bound"] == pytest.approx(2.44)


def straight(info: dict, robot: RobotConfig) -> np.ndarray:
    """Turn toward the ball and walk at it (ground truth: the estimate is the truth)."""
    pose, ball = info["estimate"]["pose"], info["estimate"]["ball"]
    bearing = math.atan2(ball[1] - pose[1], ball[0] - pose[0]) - pose[2]
    bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
    speed = robot.vx_max * max(0.0, math.cos(bearing)) ** 2
    return command_to_action(np.array([speed, 0.0, 2.5 * bearing, 0.0]), robot)


def test_lower_bound_is_below_straight_runs_time_to_ball() -> None:
    sc = scenario_from_dict(
        {
            "name": "open_pitch",
            "robots": [{"team": "blue", "region": [-6.0, -2.0, -3.5, 3.5]}],
            "ball_region": [-1.0, 5.0, -3.0, 3.0],
        }
    )
    env = soccer_env.parallel_env(info_mode="full", scenario=sc)
    robot = env.config.robot
    for seed in range(6):
        _, infos = env.reset(seed=seed)
        while env.agents:
            _, _, _, _, infos = env.step({"blue_0": straight(infos["blue_0"], robot)})
        m = infos["blue_0"]["episode_metrics"]
        assert m["success"]
        assert 0.5 < m["time_to_ball_lower_bound"] <= m["time_to_ball"]
        assert m["time_to_ball"] < m["time_to_ball_lower_bound"] + 4.0  # a bound that is close
