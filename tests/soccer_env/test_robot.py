"""The motion model without the env: speed and acceleration limits, free-space integration."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.sim.robot import (
    KinematicRobots,
    MotionLimits,
    body_to_world,
    clip_command,
    limit_acceleration,
    world_to_body,
)
from soccer_env.sim.world import World

LIMITS = MotionLimits.from_config(RobotConfig())
finite = st.floats(-10.0, 10.0, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.tuples(finite, finite, finite), min_size=1, max_size=40))
def test_rate_limiter_respects_acceleration_and_speed_limits(commands):
    dt = 0.01
    v = np.zeros(3)
    for c in commands:
        new = limit_acceleration(v, np.array(c), LIMITS, dt)
        assert np.all(np.abs(new - v) <= LIMITS.a_max * dt + 1e-12)
        assert np.all(new >= LIMITS.v_min - 1e-12) and np.all(new <= LIMITS.v_max + 1e-12)
        v = new


def test_limits_are_the_papers_defaults():
    assert LIMITS.v_min.tolist() == [-0.6, -0.6, -2.0]
    assert LIMITS.v_max.tolist() == [2.0, 0.6, 2.0]
    assert clip_command(np.array([5.0, -5.0, 9.0]), LIMITS).tolist() == [2.0, -0.6, 2.0]


def test_frame_rotation_roundtrip():
    rng = np.random.default_rng(0)
    theta = rng.uniform(-math.pi, math.pi, 10)
    v = rng.normal(size=(10, 3))
    np.testing.assert_allclose(world_to_body(theta, body_to_world(theta, v)), v, atol=1e-12)
    # Forward at heading pi/2 is +y in the world.
    np.testing.assert_allclose(
        body_to_world(np.array([math.pi / 2]), np.array([[1.0, 0.0, 0.3]])),
        [[0, 1, 0.3]],
        atol=1e-12,
    )


def test_straight_line_reaches_top_speed_after_ramp():
    robots = KinematicRobots(np.zeros((1, 3)), LIMITS)
    dt = 0.01
    for _ in range(300):  # 3 s: 1.33 s ramp to 2 m/s at 1.5 m/s^2, then cruise
        robots.step(np.array([[5.0, 0.0, 0.0]]), dt)
    ramp = 2.0 / 1.5
    expected = 0.5 * 1.5 * ramp**2 + 2.0 * (3.0 - ramp)
    assert robots.v_body[0, 0] == 2.0
    assert abs(robots.pose[0, 0] - expected) < 0.03
    assert robots.pose[0, 1] == 0.0


def test_world_free_motion_follows_the_model():
    """The pymunk world matches the kinematic oracle in free space (one substep of lag)."""
    pose0 = np.array([[0.0, 0.0, 0.3]])
    world = World(FieldConfig(), RobotConfig(), PhysicsConfig(), ("blue_0",), ("blue",), [])
    world.reset(pose0, np.zeros((0, 2)), np.array([6.0, 4.0]))
    oracle = KinematicRobots(pose0, LIMITS)
    cmd = np.array([[1.5, 0.3, 0.8]])
    speeds = []
    for _ in range(40):
        world.command_robots(cmd)
        world.step()
        for _ in range(world.substeps):
            oracle.step(cmd, world.dt)
        speeds.append(np.hypot(*world.state().robot_velocity[0, :2]))
    pose = world.state().robot_pose[0]
    assert np.linalg.norm(pose[:2] - oracle.pose[0, :2]) < 0.03  # one substep at <= 1.5 m/s
    assert abs(pose[2] - oracle.pose[0, 2]) < 1e-9
    accel = np.diff(speeds) / 0.05
    assert np.all(accel <= math.hypot(1.5, 1.0) + 1e-6)
    assert max(speeds) <= math.hypot(1.5, 0.3) + 1e-6
