"""The timed reference the cf-MPC tracks: the DAVG path timed by :mod:`planners.trajectory`,
with the speed profile's caps near bodies and at a contested ball (``BaselineConfig``'s
``near_speed``, ``near_distance``, ``moving_lookahead``, ``contest_distance``,
``contest_speed``)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from agents.baseline.config import BaselineConfig
from planners.trajectory import Reference, TrajectoryConfig, sample_path


def robot_trajectory(trajectory: TrajectoryConfig, robot: Any) -> TrajectoryConfig:
    """``trajectory`` with the profile's speed, acceleration and lateral speed within the
    robot's ``vx_max``, ``ax_max`` and ``vy_max``, and its turn rate within ``omega_max``
    (``robot``: an :class:`~agents.baseline.actions.ActionMapper`'s robot config)."""
    t = trajectory
    return dataclasses.replace(
        t,
        max_speed=min(t.max_speed, robot.vx_max),
        max_accel=min(t.max_accel, robot.ax_max),
        lateral_speed=min(t.lateral_speed, robot.vy_max),
        turn_rate=min(t.turn_rate, robot.omega_max),
    )


def near_caps(
    waypoints: np.ndarray,
    keep_out: np.ndarray,
    config: BaselineConfig,
    max_speed: float,
    speeds: np.ndarray | None = None,
) -> np.ndarray | None:
    """(m,) speed caps at the waypoints [m/s]: ``near_speed`` on a keep-out boundary, rising
    linearly to no cap (``inf``) ``near_distance`` away from it; a circle whose body moves at
    ``speeds`` [m/s] counts ``speed * moving_lookahead`` nearer. None when nothing is capped by
    construction (no circles, or ``near_speed >= max_speed``)."""
    if not len(keep_out) or config.near_speed >= max_speed:
        return None
    radius = keep_out[:, 2]
    if speeds is not None and config.moving_lookahead > 0 and len(speeds) == len(keep_out):
        radius = radius + config.moving_lookahead * speeds
    d = np.hypot(
        waypoints[:, None, 0] - keep_out[None, :, 0],
        waypoints[:, None, 1] - keep_out[None, :, 1],
    )
    clear = np.clip((d - radius).min(axis=1) / config.near_distance, 0.0, 1.0)
    caps = config.near_speed + (max_speed - config.near_speed) * clear
    caps[clear >= 1.0] = np.inf
    return caps


def contest_zone(
    waypoints: np.ndarray,
    caps: np.ndarray | None,
    keep_out: np.ndarray,
    config: BaselineConfig,
    ball: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """The path, its vertex caps and segment caps with the last ``contest_distance`` before the
    ball capped at ``contest_speed`` when a keep-out circle comes within ``contest_distance`` of
    it; a vertex is inserted where that stretch starts. ``ball``: where the ball is when the
    goal is a point short of it (its free side): the stretch is shorter by the goal's distance
    from the ball (None: the goal is the ball)."""
    reach = config.contest_distance
    if reach <= 0 or not len(keep_out) or len(waypoints) < 2:
        return waypoints, caps, None
    goal = waypoints[-1] if ball is None else ball
    gap = np.hypot(keep_out[:, 0] - goal[0], keep_out[:, 1] - goal[1]) - keep_out[:, 2]
    if ball is not None:
        reach -= float(np.hypot(*(waypoints[-1] - ball)))
        if reach <= 0:
            return waypoints, caps, None
    if gap.min() >= reach:
        return waypoints, caps, None
    d = np.diff(waypoints, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    to_goal = np.concatenate((np.cumsum(seg[::-1])[::-1], [0.0]))  # (m,) path left [m]
    i = int(np.argmax(to_goal < reach))  # first vertex inside the stretch (>= 1)
    if i > 0 and to_goal[i - 1] > reach:  # the stretch starts inside segment i - 1: split it
        f = (to_goal[i - 1] - reach) / seg[i - 1]
        start = waypoints[i - 1] + f * d[i - 1]
        waypoints = np.insert(waypoints, i, start, axis=0)
        if caps is not None:
            caps = np.insert(caps, i, min(caps[i - 1], caps[i]))
    else:
        i = max(i - 1, 0)  # a vertex exactly at the start of the stretch
    seg_caps = np.full(len(waypoints) - 1, np.inf)
    seg_caps[i:] = config.contest_speed
    return waypoints, caps, seg_caps


def timed_reference(
    pose: np.ndarray,
    waypoints: np.ndarray,
    keep_out: np.ndarray,
    config: BaselineConfig,
    trajectory: TrajectoryConfig,
    dt: float,
    horizon: int,
    start_speed: float,
    speeds: np.ndarray | None = None,
    at_ball: bool = False,
    ball: np.ndarray | None = None,
) -> Reference:
    """The reference over the MPC horizon (``dt`` [s], ``horizon`` steps); with the speed
    profile it starts at ``start_speed`` (the last commanded forward speed [m/s]), is capped
    near bodies (:func:`near_caps`, ``speeds`` of the keep-out circles' bodies [m/s]) and, when
    the goal is the ball (``at_ball``), on the approach to a contested ball
    (:func:`contest_zone`; ``ball``: the ball when the goal is short of it)."""
    if not trajectory.speed_profile:
        return sample_path(waypoints, float(pose[2]), dt, horizon, trajectory)
    caps = near_caps(waypoints, keep_out, config, trajectory.max_speed, speeds)
    seg_caps = None
    if at_ball:
        waypoints, caps, seg_caps = contest_zone(waypoints, caps, keep_out, config, ball)
    return sample_path(
        waypoints,
        float(pose[2]),
        dt,
        horizon,
        trajectory,
        start_speed=start_speed,
        speed_limits=caps,
        segment_limits=seg_caps,
    )


def turn_reference(pose: np.ndarray, omega: float, dt: float, horizon: int) -> Reference:
    """A turn on the spot as a reference: standing at ``pose``, the heading ramping at ``omega``
    [rad/s] (unwrapped), sampled every ``dt`` [s] over ``horizon`` steps."""
    t = dt * np.arange(horizon + 1)
    x = np.empty((horizon + 1, 3))
    x[:, 0], x[:, 1] = pose[0], pose[1]
    x[:, 2] = pose[2] + omega * t
    u = np.zeros((horizon, 3))
    u[:, 2] = omega
    return Reference(t, x, u)
