"""The cf-MPC's obstacle rows of the baseline: the keep-out circles (a circle the robot is
already inside cut for the MPC, ``inside_push``), the walls (``walls``) and, for moving circles
(``moving_circles``), each row's velocity."""

from __future__ import annotations

import numpy as np

from agents.baseline.config import BaselineConfig
from agents.baseline.obstacles import wall_rows


def mpc_rows(
    pose: np.ndarray, keep_out: np.ndarray, cfg: BaselineConfig, robot_radius: float
) -> np.ndarray:
    """The cf-MPC's keep-out rows: ``keep_out`` (a circle the robot is already inside cut
    to its distance + ``inside_push``) plus the walls within ``wall_range``
    (``BaselineConfig.walls``; DAVG plans without them)."""
    if cfg.inside_push > 0.0 and len(keep_out):
        near = np.hypot(keep_out[:, 0] - pose[0], keep_out[:, 1] - pose[1])
        inside = near < keep_out[:, 2]
        if inside.any():
            keep_out = keep_out.copy()
            keep_out[inside, 2] = np.minimum(keep_out[inside, 2], near[inside] + cfg.inside_push)
    if cfg.walls is None:
        return keep_out
    walls = wall_rows(pose, cfg.walls, robot_radius + cfg.wall_margin, cfg.wall_range)
    return np.vstack((keep_out, walls)) if len(walls) else keep_out


def circle_velocities(
    velocities: np.ndarray, bodies: np.ndarray, planned: np.ndarray, kept: np.ndarray
) -> np.ndarray | None:
    """Velocities (k, 2) [m/s] of the keep-out circles built from ``planned`` (``bodies`` plus
    :func:`~agents.baseline.obstacles.with_predicted`'s copies of the moving ones, in order)
    whose input rows ``kept`` the converter kept (:attr:`ObstacleConverter.kept`):
    ``velocities`` (the memory's, one per body: 0 unless seen faster than its
    ``predict_speed``), the same for a body's copy. None when they do not line up."""
    vel = np.asarray(velocities, dtype=float).reshape(-1, 2)
    if len(vel) != len(bodies):
        return None
    if len(planned) > len(bodies):  # with_predicted's copies of the moving bodies
        moving = np.flatnonzero(np.hypot(vel[:, 0], vel[:, 1]) > 0.0)
        vel = np.vstack((vel, vel[moving]))
    if len(vel) != len(planned):
        return None
    return vel[kept]


def row_velocities(keep_vel: np.ndarray | None, n_rows: int) -> np.ndarray | None:
    """The cf-MPC's velocities (n_rows, 2) for rows that are the keep-out circles with
    velocities ``keep_vel`` first, then walls (velocity 0); None when there are none."""
    if keep_vel is None or not len(keep_vel):
        return None
    out = np.zeros((n_rows, 2))
    out[: len(keep_vel)] = keep_vel
    return out
