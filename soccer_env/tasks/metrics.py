"""Per-robot episode metrics: collisions, time to ball (and its lower bound), path, clearance,
goals from ground truth; time to first sight of the ball from the robot's own percepts."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from soccer_env.sim.collisions import COLLISION_TYPES
from soccer_env.state import Percept, WorldState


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
    """Accumulates the metrics of every robot over one episode.

    The per-step update is scalar Python over a handful of robots and bodies (numpy's per-call
    overhead would dominate); it computes exactly what :func:`clearances` and :func:`ball_gap`
    do, operation for operation (``sqrt(dx * dx + dy * dy)``, then ``- r``).
    """

    def __init__(self, ball_radius: float, reach_distance: float, top_speed: float) -> None:
        """:param top_speed: the robots' top forward speed (m/s), for the time-to-ball bound."""
        self.ball_radius = ball_radius
        self.reach_distance = reach_distance
        self.top_speed = top_speed

    def reset(self, state: WorldState, teams: tuple[str, ...]) -> None:
        n = state.n_robots
        self.teams = teams
        self.prev_xy = state.robot_pose[:, :2].tolist()
        self.path_length = [0.0] * n
        self.min_clearance = clearances(state).tolist()
        #: the last update's (or the reset's) edge-to-edge gap of each robot to the nearest body
        self.last_clearance: list[float] = list(self.min_clearance)
        self.time_to_ball: list[float | None] = [None] * n
        self.goals = {"blue": 0, "red": 0}
        self.collisions = np.zeros((n, len(COLLISION_TYPES)), dtype=np.int64)
        self._radius_src: np.ndarray | None = None
        gap = ball_gap(state, self.ball_radius).tolist()
        reach, speed = self.reach_distance, self.top_speed
        # Straight at the ball at top speed from the first instant: no turn, no acceleration.
        self.time_to_ball_lower_bound = [max(0.0, g - reach) / speed for g in gap]
        self.time_to_first_sight: list[float | None] = [None] * n
        self._unseen = n  # robots that have not seen the ball yet
        self._mark_reached(state, gap)

    def _mark_reached(self, state: WorldState, gap: list[float]) -> None:
        reach, ttb = self.reach_distance, self.time_to_ball
        for i, g in enumerate(gap):
            if g <= reach and ttb[i] is None:
                ttb[i] = float(state.time)

    def _mark_sighted(self, time: float, percepts: Sequence[Percept]) -> None:
        first = self.time_to_first_sight
        for i, p in enumerate(percepts):
            if p.ball_visible and first[i] is None:
                first[i] = time
                self._unseen -= 1

    def update(
        self,
        state: WorldState,
        collisions: np.ndarray,
        percepts: Sequence[Percept] | None = None,
    ) -> list[float]:
        """Fold in one control step (``percepts``: the robots' percepts of ``state``, for the
        first sight of the ball); returns each robot's ball gap (m)."""
        if percepts is not None and self._unseen:
            self._mark_sighted(float(state.time), percepts)
        rows = state.body_rows()
        bodies, active = rows.xyr, rows.active
        if self._radius_src is not state.robot_radius:  # shared between snapshots: cached
            self._radius_src = state.robot_radius
            self._robot_radius = state.robot_radius.tolist()
        body_rows = bodies.tolist()
        live = active.tolist()
        others = len(body_rows) > 1
        bx, by = state.ball_position.tolist()
        ball_r = self.ball_radius
        sqrt = math.sqrt
        inf = math.inf
        path, clear, prev = self.path_length, self.min_clearance, self.prev_xy
        xy = state.robot_pose[:, :2].tolist()
        ball = []
        gaps = self.last_clearance = [inf] * len(xy)  # this step's clearance per robot
        for i, ((x, y), (px, py), rr) in enumerate(zip(xy, prev, self._robot_radius, strict=True)):
            dx, dy = x - px, y - py
            path[i] += sqrt(dx * dx + dy * dy)
            if others:
                nearest = inf  # d - r to every other active body
                for j, (ox, oy, r) in enumerate(body_rows):
                    if j != i and live[j]:
                        dx, dy = x - ox, y - oy
                        g = sqrt(dx * dx + dy * dy) - r
                        if g < nearest:
                            nearest = g
                g = nearest - rr
                gaps[i] = g
                if g < clear[i]:
                    clear[i] = g
            dx, dy = x - bx, y - by
            ball.append(sqrt(dx * dx + dy * dy) - rr - ball_r)
        self.prev_xy = xy
        self.collisions = collisions.copy()
        self._mark_reached(state, ball)
        return ball

    def score(self, team: str) -> None:
        self.goals[team] += 1

    def result(self, i: int, success: bool) -> dict[str, Any]:
        """The ``episode_metrics`` dict of robot ``i``.

        ``time_to_ball``: s until the robot's edge is within ``reach_distance`` of the ball's
        (None if never); ``time_to_first_sight``: s until its percept first has
        ``ball_visible`` (None if never); ``time_to_ball_lower_bound``: s, the start gap minus
        ``reach_distance`` (at least 0) covered at ``top_speed`` from the first instant: no
        turn, no acceleration, no obstacle, to normalise time to ball across scenarios. (A bound
        for forward walking to a ball at rest; the box speed limits let a diagonal gait go up to
        ``hypot(vx_max, vy_max)``, ~4% faster by default, and a ball rolling toward the robot
        shortens the way.)
        """
        team = self.teams[i]
        other = "red" if team == "blue" else "blue"
        clearance = float(self.min_clearance[i])
        return {
            "collisions": int(self.collisions[i].sum()),
            "collisions_by_type": {
                k: int(v) for k, v in zip(COLLISION_TYPES, self.collisions[i], strict=True)
            },
            "time_to_ball": self.time_to_ball[i],
            "time_to_first_sight": self.time_to_first_sight[i],
            "time_to_ball_lower_bound": float(self.time_to_ball_lower_bound[i]),
            "success": bool(success),
            "path_length": float(self.path_length[i]),
            "min_clearance": clearance if np.isfinite(clearance) else None,
            "goals": int(self.goals[team]),
            "goals_conceded": int(self.goals[other]),
        }

    def flat(self, i: int, success: bool) -> dict[str, Any]:
        """Robot ``i``'s metrics so far as fixed-key numbers (the ``metrics_*`` entries of the
        default, vector-safe ``info``): what :meth:`result` reports, with every optional value
        replaced by 0.0 plus a flag (``metrics_reached_ball``, ``metrics_ball_seen``,
        ``metrics_min_clearance_known``) and ``collisions_by_type`` spread into one key per
        type. Python scalars only, so Gymnasium's vector envs batch them with their own dtype."""
        team = self.teams[i]
        other = "red" if team == "blue" else "blue"
        counts = self.collisions[i].tolist()
        ttb, first = self.time_to_ball[i], self.time_to_first_sight[i]
        clearance = float(self.min_clearance[i])
        known = math.isfinite(clearance)
        out: dict[str, Any] = {"metrics_collisions": int(sum(counts))}
        for name, count in zip(COLLISION_TYPES, counts, strict=True):
            out[f"metrics_collisions_{name}"] = int(count)
        out.update(
            metrics_time_to_ball=0.0 if ttb is None else float(ttb),
            metrics_reached_ball=ttb is not None,
            metrics_time_to_first_sight=0.0 if first is None else float(first),
            metrics_ball_seen=first is not None,
            metrics_time_to_ball_lower_bound=float(self.time_to_ball_lower_bound[i]),
            metrics_success=bool(success),
            metrics_path_length=float(self.path_length[i]),
            metrics_min_clearance=clearance if known else 0.0,
            metrics_min_clearance_known=known,
            metrics_goals=int(self.goals[team]),
            metrics_goals_conceded=int(self.goals[other]),
        )
        return out
