"""The goal at a contested ball: the nearest reachable point of the ball's free side.

The robot has reached the ball when its centre is within ``reach`` of the ball's centre (its
radius, the ball's and the env's reach gap), so it need not stand on the ball. When opponents
gather at the ball their keep-out circles cover it; planning to the ball's centre then ends the
path inside a circle (DAVG's goal-inside entry, Fig. 5), and the MPC's slack walks the robot into
the cluster. The paper's goal-inside exit wants the robot to arrive from the free side: here the
goal is the point nearest the robot of the ball's reach disc that lies outside every keep-out
polygon (the planner's). When the whole disc is covered and a moving body (an opponent) covers
the ball, the goal is the point nearest the ball outside them: the robot waits at the cluster's
edge for the ball to come out rather than pushing in. A ball covered only by standing bodies
(a ball against a person's feet) is walked to as before, entering the polygon at the end
(Fig. 5): standing bodies do not move into the robot, and the ball will not come out.
"""

from __future__ import annotations

import math

import numpy as np

from planners.davg import DAVGConfig
from soccer_env.config import PhysicsConfig

BALL_RADIUS = PhysicsConfig().ball_radius  # m, the pitch's ball (a robot knows its ball)
# m/s: a body perceived faster than this moves (the memory's threshold; a standing body's
# perceived speed exceeds 0.3 m/s with p ~0.14 under the default noise, 0.5 m/s with p ~0.004).
MOVING_SPEED = 0.5
N_ANGLES = 24  # directions around the ball (15 degrees apart)
N_RINGS = 4  # rings inside the reach disc, the centre included
OUTER_RINGS = (0.25, 0.5, 1.0)  # m beyond the reach disc, when it is all covered


def free_side_goal(
    ball: np.ndarray,
    robot_xy: np.ndarray,
    keep_out: np.ndarray,
    reach: float,
    planned: np.ndarray,
    previous: np.ndarray | None = None,
    stickiness: float = 0.5,
    moving: np.ndarray | None = None,
) -> np.ndarray | None:
    """The goal [m] for a ball at ``ball`` when a keep-out circle covers it, else None (the ball
    itself is free: walk to it).

    :param keep_out: (k, 3) keep-out circles (x, y, r) [m].
    :param reach: ball centre to robot centre distance that reaches the ball [m], > 0.
    :param planned: (k,) radii the planner keeps out of (its polygons' circumradii) [m].
    :param previous: the last goal chosen here; a candidate is charged ``stickiness`` times its
        distance from it, so the goal does not hop between two sides of the ball each tick.
    :param moving: (k,) which circles' bodies move (None: none); only then is a goal outside
        the reach disc chosen.
    """
    if not len(keep_out):
        return None
    b = np.asarray(ball, dtype=float)[:2]
    centres = keep_out[:, :2]
    covers = np.hypot(*(centres - b).T) < planned
    if not covers.any():
        return None
    waits = moving is not None and bool(np.asarray(moving)[covers].any())
    angles = 2.0 * math.pi * np.arange(N_ANGLES) / N_ANGLES
    ring = np.column_stack((np.cos(angles), np.sin(angles)))
    inner = np.linspace(reach / (N_RINGS - 1), reach, N_RINGS - 1)
    for radii in (inner, reach + np.asarray(OUTER_RINGS)) if waits else (inner,):
        pts = (b + radii[:, None, None] * ring[None, :, :]).reshape(-1, 2)
        d = np.hypot(pts[:, None, 0] - centres[None, :, 0], pts[:, None, 1] - centres[None, :, 1])
        free = (d >= planned[None, :]).all(axis=1)
        if not free.any():
            continue
        pts = pts[free]
        cost = np.hypot(*(pts - robot_xy[:2]).T)
        if radii is not inner:  # outside the reach disc: as near the ball as possible first
            cost = cost + 10.0 * np.hypot(*(pts - b).T)
        if previous is not None:
            cost = cost + stickiness * np.hypot(*(pts - previous[:2]).T)
        return pts[int(np.argmin(cost))]
    return None


def covered_ball_goal(
    ball: np.ndarray,
    pose: np.ndarray,
    keep_out: np.ndarray,
    davg: DAVGConfig,
    reach_gap: float,
    previous: np.ndarray | None = None,
    speeds: np.ndarray | None = None,
) -> np.ndarray | None:
    """:func:`free_side_goal` for the controller: the planner's polygons are DAVG's (``davg``,
    its inflation included), the reach disc's radius is ``reach_gap`` (robot radius + the
    config's gap [m]) + the ball's radius, and circles whose bodies move at ``speeds`` above
    :data:`MOVING_SPEED` [m/s] may make the robot wait (None: never)."""
    planned = (keep_out[:, 2] + davg.inflation) / math.cos(math.pi / davg.n_sides)
    moving = None if speeds is None else np.asarray(speeds) > MOVING_SPEED
    return free_side_goal(
        ball, pose[:2], keep_out, reach_gap + BALL_RADIUS, planned, previous, moving=moving
    )
