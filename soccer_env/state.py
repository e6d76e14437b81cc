"""Ground-truth world snapshot and per-robot percepts: the contract between the simulator, the
perception layer, scripted behaviours and controllers.

The world (pymunk) produces a :class:`WorldState` once per control step. The perception layer turns
it into one :class:`Percept` per robot. Scripted behaviours and controllers act on percepts; ground
truth is only for metrics and privileged learning.

Frames and units: world frame, origin at the centre spot, x along the field toward the red goal
(blue attacks +x), metres, seconds, radians. Headings are wrapped to (-pi, pi].
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import NamedTuple

import numpy as np


@dataclass(frozen=True)
class FieldGeometry:
    """What perception and behaviours need to know about the pitch (metres)."""

    length: float = 14.0
    width: float = 9.0
    goal_width: float = 2.6

    @property
    def half_length(self) -> float:
        return self.length / 2.0

    @property
    def half_width(self) -> float:
        return self.width / 2.0

    def opponent_goal(self, team: str) -> np.ndarray:
        """Centre of the goal that ``team`` attacks: blue attacks +x, red attacks -x."""
        sign = 1.0 if team == "blue" else -1.0
        return np.array([sign * self.half_length, 0.0])

    def own_goal(self, team: str) -> np.ndarray:
        return -self.opponent_goal(team)


class BodyRows(NamedTuple):
    """Every body of one snapshot as rows (robots first, then humans: the rows of
    :meth:`WorldState.bodies`), and per robot the rows of the other active bodies. The world
    builds it with the snapshot; read-only, shared by perception, task and info."""

    xyr: np.ndarray  # (n_b, 3) x, y, r (inactive humans included, so row indices are stable)
    velocity: np.ndarray  # (n_b, 2) world-frame vx, vy (0 for an inactive human)
    active: np.ndarray  # (n_b,) bool: on the pitch
    others: list[np.ndarray]  # per robot, the rows of every other active body
    gather: np.ndarray | None  # ``np.array(others)`` when every body is active, else None


def other_rows(active: np.ndarray, n_robots: int) -> list[np.ndarray]:
    """Per robot, the row indices of every other active body."""
    out = []
    for i in range(n_robots):
        mask = active.copy()
        mask[i] = False
        out.append(np.flatnonzero(mask))
    return out


@dataclass(frozen=True, slots=True)
class WorldState:
    """Ground truth at one control step. Arrays are read-only views; do not mutate them.

    Robots are indexed 0..n_robots-1 in ``robot_names`` order; humans 0..n_humans-1.
    """

    time: float
    robot_names: tuple[str, ...]
    robot_team: tuple[str, ...]
    robot_pose: np.ndarray  # (n_r, 3): x, y, theta
    robot_velocity: np.ndarray  # (n_r, 3): vx, vy in the world frame (m/s), omega (rad/s)
    robot_radius: np.ndarray  # (n_r,)
    human_position: np.ndarray  # (n_h, 2)
    human_velocity: np.ndarray  # (n_h, 2)
    human_radius: np.ndarray  # (n_h,)
    human_active: np.ndarray  # (n_h,) bool: inactive humans are off the pitch and not collidable
    ball_position: np.ndarray  # (2,)
    ball_velocity: np.ndarray  # (2,)
    field: FieldGeometry
    # The body rows as the world computed them with this snapshot (None: built on demand).
    rows: BodyRows | None = dc_field(default=None, compare=False, repr=False)

    @property
    def n_robots(self) -> int:
        return len(self.robot_names)

    @property
    def n_humans(self) -> int:
        return int(self.human_position.shape[0])

    def bodies(self) -> np.ndarray:
        """All potential obstacles as rows (x, y, r): robots first, then humans (inactive included,
        so row indices are stable; use :meth:`body_active`)."""
        robots = np.column_stack([self.robot_pose[:, :2], self.robot_radius])
        humans = np.column_stack([self.human_position, self.human_radius])
        return np.vstack([robots, humans]) if humans.size else robots

    def body_velocities(self) -> np.ndarray:
        """World-frame (vx, vy) of every row of :meth:`bodies`."""
        return np.vstack([self.robot_velocity[:, :2], self.human_velocity.reshape(-1, 2)])

    def body_active(self) -> np.ndarray:
        return np.concatenate([np.ones(self.n_robots, dtype=bool), self.human_active.astype(bool)])

    def body_rows(self) -> BodyRows:
        """:meth:`bodies`, :meth:`body_velocities` and :meth:`body_active` with the rows each
        robot has around it (shared arrays: do not mutate them)."""
        if self.rows is not None:
            return self.rows
        active = self.body_active()
        others = other_rows(active, self.n_robots)
        gather = np.array(others, dtype=np.intp) if active.all() else None
        return BodyRows(self.bodies(), self.body_velocities(), active, others, gather)


@dataclass(slots=True)
class Percept:
    """What one robot believes at one control step (world frame).

    ``obstacle_ids`` index rows of :meth:`WorldState.bodies`; ``-1`` marks a false positive (ghost).
    """

    pose: np.ndarray  # (3,) estimated own pose
    velocity: np.ndarray  # (3,) estimated own velocity: vx, vy world frame, omega
    ball: np.ndarray  # (2,) estimated ball position (last known); NaN if never seen
    ball_visible: bool  # detected at this step
    ball_age: float  # seconds since the ball was last detected (0 when visible; inf if never)
    obstacles: np.ndarray  # (k, 3) perceived bodies (x, y, r), self excluded
    obstacle_velocity: np.ndarray  # (k, 2) estimated world-frame velocities (0 when unknown)
    obstacle_ids: np.ndarray  # (k,) int, row of WorldState.bodies(); -1 for a ghost
    # (k,) s since the body was last detected: 0 if detected at this step (ghosts too), > 0 for a
    # track-memory echo (its last detected position, radius inflated with this age)
    obstacle_age: np.ndarray
