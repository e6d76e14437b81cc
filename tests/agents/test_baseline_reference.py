"""The baseline's reference caps (moving bodies, contested ball), the range-dependent margin
and the constant-velocity obstacle memory."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from agents.baseline import OLD_BASELINE, BaselineConfig, ObstacleConverter, ObstacleMemory
from agents.baseline.reference import contest_zone, near_caps, timed_reference
from planners.trajectory import TrajectoryConfig

PROFILE = TrajectoryConfig(speed_profile=True, max_speed=2.0, max_accel=1.5, lateral_speed=0.6)
STRAIGHT = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0], [6.0, 0.0]])


def test_a_moving_body_caps_like_a_standing_one_lookahead_times_its_speed_nearer():
    cfg = BaselineConfig(near_speed=1.0, near_distance=1.0, moving_lookahead=0.5)
    moving = np.array([[2.0, 2.0, 1.0]])  # 1 m clear of waypoint 1, walking at 1 m/s
    standing = np.array([[2.0, 1.5, 1.0]])  # 0.5 m clear of it
    got = near_caps(STRAIGHT, moving, cfg, 2.0, speeds=np.array([1.0]))
    want = near_caps(STRAIGHT, standing, cfg, 2.0)
    np.testing.assert_allclose(got[1], want[1])
    assert got[1] == pytest.approx(1.5)  # halfway between near_speed and max_speed
    still = near_caps(STRAIGHT, moving, cfg, 2.0, speeds=np.array([0.0]))
    assert still[1] == np.inf  # at rest it is near_distance away: no cap
    off = near_caps(STRAIGHT, moving, dataclasses.replace(cfg, moving_lookahead=0.0), 2.0, [1.0])
    np.testing.assert_array_equal(off, still)


def test_contested_ball_caps_the_last_stretch_with_an_inserted_vertex():
    cfg = BaselineConfig(contest_distance=1.0, contest_speed=0.6)
    near_ball = np.array([[6.3, 0.8, 0.7]])  # its boundary 0.06 m from the ball at (6, 0)
    caps = np.array([np.inf, 1.5, 1.2, 0.9])
    wp, vcaps, seg = contest_zone(STRAIGHT, caps, near_ball, cfg)
    np.testing.assert_allclose(wp, [[0, 0], [2, 0], [4, 0], [5, 0], [6, 0]])
    np.testing.assert_array_equal(vcaps, [np.inf, 1.5, 1.2, 0.9, 0.9])
    np.testing.assert_array_equal(seg, [np.inf, np.inf, np.inf, 0.6])
    wp, _, seg = contest_zone(
        STRAIGHT, None, near_ball, dataclasses.replace(cfg, contest_distance=3.0)
    )
    np.testing.assert_allclose(wp[:, 0], [0, 2, 3, 4, 6])  # split inside segment 1
    np.testing.assert_array_equal(seg, [np.inf, np.inf, 0.6, 0.6])
    far = np.array([[6.0, 3.0, 0.7]])
    same, none, no_seg = contest_zone(STRAIGHT, None, far, cfg)
    assert same is STRAIGHT and none is None and no_seg is None
    off = dataclasses.replace(cfg, contest_distance=0.0)
    assert contest_zone(STRAIGHT, None, near_ball, off)[2] is None
    # In the timed reference the robot walks the last metre at <= 0.6 m/s.
    cfg = dataclasses.replace(cfg, trajectory=PROFILE)
    dt = 0.05
    ref = timed_reference(
        np.zeros(3), STRAIGHT, near_ball, cfg, PROFILE, dt, 200, 2.0, np.zeros(1), True
    )
    last = ref.x[:-1, 0] >= 5.0
    assert last.any() and ref.u[last, 0].max() <= 0.6 + 1e-9
    assert ref.u[:, 0].max() == pytest.approx(2.0)  # full speed before it
    free = timed_reference(np.zeros(3), STRAIGHT, near_ball, cfg, PROFILE, dt, 200, 2.0)
    assert free.u[free.x[:-1, 0] >= 5.0, 0].max() > 1.0  # not at the ball: no contest cap


def test_margin_grows_with_range_and_speeds_follow_the_kept_rows():
    conv = ObstacleConverter(0.3, 0.05, max_range=5.0, margin_per_m=0.04)
    bodies = np.array([[1.0, 0.0, 0.3], [9.0, 0.0, 0.3], [0.0, 3.0, 0.3]])
    out = conv(bodies, np.zeros(3), speeds=np.array([0.5, 1.0, 1.5]))
    np.testing.assert_allclose(out[:, 2], [0.65 + 0.04, 0.65 + 0.12])
    np.testing.assert_array_equal(conv.speeds, [0.5, 1.5])  # the far body dropped with its speed
    conv(bodies, np.zeros(3))
    np.testing.assert_array_equal(conv.speeds, [0.0, 0.0])
    with pytest.raises(ValueError, match="margin_per_m"):
        ObstacleConverter(0.3, 0.1, margin_per_m=-0.1)
    with pytest.raises(ValueError, match="margin_per_m"):
        BaselineConfig(margin_per_m=-0.01)


def test_memory_predicts_a_moving_body_the_perception_reports_stale():
    facing = np.array([0.0, 0.0, 0.0])
    beside = np.array([0.0, 0.0, np.pi / 2])  # the body is out of the 90 degree view
    body = np.array([[2.0, 0.0, 0.3]])

    def run(predict: bool, speed: float) -> tuple[np.ndarray, np.ndarray]:
        mem = ObstacleMemory(horizon=3.0, moving_horizon=3.0, inflation=0.0, predict=predict)
        mem(body, facing, 0.0, velocities=np.array([[speed, 0.0]]), ages=np.zeros(1))
        # The perception's own memory: last position, velocity unknown (0), age 0.2 s.
        stale = mem(body, beside, 0.2, velocities=np.zeros((1, 2)), ages=np.array([0.2]))
        later = mem(np.zeros((0, 3)), beside, 1.0, np.zeros((0, 2)), np.zeros(0))
        return stale, later

    stale, later = run(True, 1.0)
    np.testing.assert_allclose(stale, [[2.2, 0.0, 0.3]])
    np.testing.assert_allclose(later, [[3.0, 0.0, 0.3]])  # 1 s at 1 m/s since last seen
    stale, later = run(False, 1.0)
    np.testing.assert_allclose(later, body)
    _, later = run(True, 0.3)  # below predict_speed: velocity noise, stays put
    np.testing.assert_allclose(later, body)
    mem = ObstacleMemory(predict=True)
    mem(body, facing, 0.0, velocities=np.array([[1.0, 0.0]]))
    np.testing.assert_allclose(mem.speeds, [1.0])


def test_new_options_are_validated_and_the_old_baseline_is_one_setting():
    cfg = BaselineConfig()
    assert (cfg.moving_lookahead, cfg.margin_per_m, cfg.memory_predict) == (0.0, 0.0, False)
    assert cfg.search == "active" and cfg.search_occlusion and cfg.trajectory.speed_profile
    assert cfg.contest_distance == 1.0 and cfg.memory_moving == 0.5
    old = BaselineConfig(**OLD_BASELINE)
    assert old.search == "pattern" and not old.trajectory.speed_profile
    assert old.trajectory == TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5)
    for name, bad in (
        ("moving_lookahead", -1.0),
        ("contest_distance", -0.1),
        ("contest_speed", 0.0),
        ("memory_moving", -1.0),
        ("memory_predict", 1),
        ("search_occlusion", "yes"),
    ):
        with pytest.raises(ValueError, match=name):
            BaselineConfig(**{name: bad})


def test_the_reference_turns_at_the_robots_turn_limit():
    """The default reference turns on the spot at 2.0 rad/s, the default robot's ``omega_max``,
    and never faster than a robot's own limit."""
    from agents.baseline.reference import robot_trajectory
    from soccer_env.config import RobotConfig

    traj = BaselineConfig().trajectory
    assert traj.turn_rate == pytest.approx(RobotConfig().omega_max) == pytest.approx(2.0)
    assert robot_trajectory(traj, RobotConfig()).turn_rate == pytest.approx(2.0)
    assert robot_trajectory(traj, RobotConfig(omega_max=1.2)).turn_rate == pytest.approx(1.2)
    # The old baseline keeps the paper-plain 1.5 rad/s.
    old = BaselineConfig(**OLD_BASELINE).trajectory
    assert robot_trajectory(old, RobotConfig()).turn_rate == pytest.approx(1.5)
