"""Per-robot episode metrics from ground truth: collisions, time to ball, path, clearance, goals."""

from __future__ import annotations

from typing import Any

import numpy as np

from soccer_env.collisions import COLLISION_TYPES
from soccer_env.state import WorldState


def ball_gap(state: WorldState, ball_radius: float) -> np.ndarray:
    """Edge-to-edge distance (m) from every robot to the ball, ``(n_r,)``."""
    d = state.robot_pose[:, :2] - state.ball_position
    return np.sqrt(np.einsum("ij,ij->i", d, d)) - state.robot_radius - ball_radius


def clearances(
    state: WorldState, bodies: np.ndarray | None = None, active: np.ndarray | None = None
) -> np.ndarray:
    """Smallest edge-to-edge distance (m) from each robot to any other active body (inf if none;
    negative when overlapping). ``bodies``/``active`` may be passed if already computed."""
    bodies = state.bodies() if bodies is None else bodies
    active = state.body_active() if active is None else active
    n = state.n_robots
    if not active.all():
        bodies = bodies.copy()
        bodies[~active, :2] = np.inf
    diff = state.robot_pose[:, None, :2] - bodies[None, :, :2]
    gap = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff)) - bodies[:, 2]
    gap.flat[:: gap.shape[1] + 1] = np.inf  # a robot is not its own obstacle
    if gap.shape[1] <= 1:
        return np.full(n, np.inf)
    return gap.min(axis=1) - state.robot_radius


class EpisodeMetrics:
    """Accumulates the metrics of every robot over one episode."""

    def __init__(self, ball_radius: float, reach_distance: float) -> None:
        self.ball_radius = ball_radius
        self.reach_distance = reach_distance

    def reset(self, state: WorldState, teams: tuple[str, ...]) -> None:
        n = state.n_robots
        self.teams = teams
        self.prev_xy = state.robot_pose[:, :2].copy()
        self._self_inf: np.ndarray | None = None  # (n, n_bodies): inf where a robot is itself
        self.path_length = np.zeros(n)
        self.min_clearance = clearances(state)
        self.time_to_ball: list[float | None] = [None] * n
        self.goals = {"blue": 0, "red": 0}
        self.collisions = np.zeros((n, len(COLLISION_TYPES)), dtype=np.int64)
        self._mark_reached(state, ball_gap(state, self.ball_radius))

    def _mark_reached(self, state: WorldState, gap: np.ndarray) -> None:
        reach, ttb = self.reach_distance, self.time_to_ball
        for i, g in enumerate(gap.tolist()):
            if g <= reach and ttb[i] is None:
                ttb[i] = float(state.time)

    def update(
        self,
        state: WorldState,
        collisions: np.ndarray,
        bodies: np.ndarray | None = None,
        active: np.ndarray | None = None,
    ) -> np.ndarray:
        """Fold in one control step; returns each robot's ball gap (m).

        One distance matrix from every robot to every body, the ball and every robot's previous
        position serves the clearance, the ball gap and the path length (this runs every step).
        """
        bodies = state.bodies() if bodies is None else bodies
        active = state.body_active() if active is None else active
        xy = state.robot_pose[:, :2]
        n, nb = xy.shape[0], bodies.shape[0]
        pts = np.empty((nb + 1 + n, 2))
        pts[:nb] = bodies[:, :2]
        pts[nb] = state.ball_position
        pts[nb + 1 :] = self.prev_xy
        diff = xy[:, None, :] - pts[None, :, :]
        sq = diff * diff
        # dx^2 + dy^2 as two ufunc calls: the same sums as einsum("ijk,ijk->ij"), without its
        # subscript parsing (this runs every step).
        dist = np.sqrt(sq[:, :, 0] + sq[:, :, 1])
        self.path_length += dist[:, nb + 1 :].diagonal()
        self.prev_xy = xy
        self_inf = self._self_inf
        if self_inf is None or self_inf.shape != (n, nb):
            self_inf = self._self_inf = np.where(np.eye(n, nb, dtype=bool), np.inf, 0.0)
        # d - r, and inf where a robot is its own obstacle (inf - r = inf; 0 - r = -r exactly).
        gap = dist[:, :nb] + (self_inf - bodies[:, 2])
        if not np.logical_and.reduce(active):
            gap[:, ~active] = np.inf
        if nb > 1:
            np.minimum(
                self.min_clearance,
                np.minimum.reduce(gap, 1) - state.robot_radius,
                out=self.min_clearance,
            )
        self.collisions = collisions.copy()
        ball = dist[:, nb] - state.robot_radius - self.ball_radius
        self._mark_reached(state, ball)
        return ball

    def score(self, team: str) -> None:
        self.goals[team] += 1

    def result(self, i: int, success: bool) -> dict[str, Any]:
        """The ``episode_metrics`` dict of robot ``i``."""
        team = self.teams[i]
        other = "red" if team == "blue" else "blue"
        clearance = float(self.min_clearance[i])
        return {
            "collisions": int(self.collisions[i].sum()),
            "collisions_by_type": {
                k: int(v) for k, v in zip(COLLISION_TYPES, self.collisions[i], strict=True)
            },
            "time_to_ball": self.time_to_ball[i],
            "success": bool(success),
            "path_length": float(self.path_length[i]),
            "min_clearance": clearance if np.isfinite(clearance) else None,
            "goals": int(self.goals[team]),
            "goals_conceded": int(self.goals[other]),
        }
