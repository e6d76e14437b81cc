"""Backing off after a contact (``BaselineConfig.bump_retreat``, ``bump_distance``,
``bump_sideways``, ``bump_margin``; all off by default, docs/baseline.md, fourth pass).

The contact signal is the robot's own: ``info["rewards"]["collision"]``, negative on a step with
a new contact (a pair counts again once it has been apart for 0.25 s, so a robot that bounces
back into a body is counted again). A humanoid feels such a bump; no ground truth is read.
Which way to step: away from the nearest body the robot knows of (its detections and memory,
:class:`~agents.baseline.obstacles.ObstacleMemory`) when one is within ``reach`` of the robot's
edge (``sideways``: out of a walking body's way); with none known, no back-off (``blind``: back
against the direction it was walking). Or, instead of a goal, :meth:`BumpGuard.grown` widens the
circles at hand for the same window.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["BumpGuard", "bumped"]

MOVING = 0.3  # m/s: the memory's moving speed (a standing body reads ~0.2 m/s of noise)


def bumped(info: dict[str, Any]) -> bool:
    """True on a step the robot had a new contact (the env's ``collision`` reward term)."""
    rewards = info.get("rewards")
    if not isinstance(rewards, dict):
        return False
    value = rewards.get("collision", 0.0)
    return isinstance(value, (int, float)) and value < 0.0


class BumpGuard:
    """After a contact, a goal ``distance`` [m] away from the body for ``duration`` [s].

    :param duration: how long the back-off goal holds after the last contact [s] (0: off).
    :param distance: how far from the robot's place at the contact the goal is [m].
    :param reach: a known body whose edge is within this of the robot's edge is the one
        touched [m].
    """

    def __init__(
        self,
        duration: float,
        distance: float,
        reach: float = 0.3,
        blind: bool = False,
        sideways: bool = False,
    ) -> None:
        self.duration = float(duration)
        self.distance = float(distance)
        self.reach = float(reach)
        self.blind = bool(blind)
        self.sideways = bool(sideways)
        self.reset()

    def reset(self) -> None:
        self.until = -np.inf  # s: the back-off holds while now < until
        self.felt_until = -np.inf  # s: the last contact's window, direction known or not
        self.goal: np.ndarray | None = None
        self.count = 0  # contacts felt this episode

    def __call__(
        self,
        info: dict[str, Any],
        pose: np.ndarray,
        bodies: np.ndarray,
        radius: float,
        last_vx: float,
        now: float,
        velocities: np.ndarray | None = None,
    ) -> np.ndarray | None:
        """The back-off goal (2,) world [m] while it holds, else None. ``bodies`` (k, 3) the
        known bodies ``(x, y, r)``, ``radius`` the robot's [m], ``last_vx`` the last forward
        command [m/s], ``now`` the env time [s]."""
        if self.duration <= 0.0:
            return None
        if bumped(info):
            self.count += 1
            self.felt_until = now + self.duration
            away = self._away(pose, bodies, radius, last_vx, velocities)
            if away is not None:
                self.goal = pose[:2] + self.distance * away
                self.until = now + self.duration
        if now >= self.until or self.goal is None:
            self.goal = None
            return None
        return self.goal

    def _away(
        self,
        pose: np.ndarray,
        bodies: np.ndarray,
        radius: float,
        last_vx: float,
        velocities: np.ndarray | None,
    ) -> np.ndarray | None:
        if len(bodies):
            rel = pose[None, :2] - bodies[:, :2]
            dist = np.hypot(rel[:, 0], rel[:, 1])
            gap = dist - bodies[:, 2] - radius
            j = int(np.argmin(gap))
            if np.isfinite(gap[j]) and gap[j] < self.reach and dist[j] > 1e-6:
                away = rel[j] / dist[j]
                v = np.zeros(2)
                if velocities is not None and len(velocities) > j:
                    v = np.asarray(velocities[j], dtype=float)
                speed = float(np.hypot(*v))
                if self.sideways and speed > MOVING:  # step out of its way, not ahead of it
                    side = np.array([-v[1], v[0]]) / speed
                    side = side if side @ away >= 0.0 else -side
                    away = away + 2.0 * side
                    away = away / float(np.hypot(*away))
                return away
        if not self.blind:
            return None
        heading = np.array([np.cos(pose[2]), np.sin(pose[2])])
        return -heading if last_vx >= 0.0 else heading

    def grown(
        self, keep_out: np.ndarray, pose: np.ndarray, margin: float, now: float
    ) -> np.ndarray:
        """``keep_out`` (k, 3) with the circles whose boundary is within ``reach`` of the robot's
        centre grown by ``margin`` [m] while the last contact's window lasts (a copy; the
        input when nothing changes)."""
        if now >= self.felt_until or not len(keep_out) or margin <= 0.0:
            return keep_out
        gap = np.hypot(keep_out[:, 0] - pose[0], keep_out[:, 1] - pose[1]) - keep_out[:, 2]
        near = gap < self.reach
        if not near.any():
            return keep_out
        out = keep_out.copy()
        out[near, 2] += margin
        return out
