"""Scripted reference controllers: the straight chaser, a potential field and random actions.

All read only the robot's estimate (``info["estimate"]``, ``info["target"]``) and its limits
(``info["robot"]``) from the env's structured ``info_mode="full"`` info
(:func:`agents.base.structured_info`). While the ball has never been seen
(``info["target"] is None``) they head for the same search points as the baseline
(:mod:`agents.baseline.search`), so every controller searches the same way.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from agents.base import Controller, structured_info
from agents.baseline.actions import ActionMapper
from agents.baseline.search import SearchPattern
from planners.geometry import wrap_angle


class _Chaser(Controller):
    """Shared by the chasers: the action mapper for the robot's limits (read at reset) and the
    search pattern they follow until the ball is seen."""

    def __init__(self) -> None:
        self._map = ActionMapper(None)
        self._search = SearchPattern()

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        self._map = ActionMapper(structured_info(info, type(self).__name__).get("robot"))
        self._search.reset()

    def _goal(self, info: dict[str, Any]) -> np.ndarray | None:
        """The ball estimate, else the search pattern's point (None: turn on the spot)."""
        target = info.get("target")
        if target is None:
            return self._search.step(info["estimate"]["pose"], float(info.get("time", 0.0)))
        return np.asarray(target, dtype=float)[:2]


class StraightChaser(_Chaser):
    """Turn toward the target and walk straight at it; avoids nothing (the naive baseline).

    :param heading_gain: omega = gain * bearing error [1/s], > 0.
    :param speed_fraction: fraction of ``vx_max`` used when facing the target, in (0, 1].
    """

    def __init__(self, heading_gain: float = 2.5, speed_fraction: float = 0.6) -> None:
        if not (math.isfinite(heading_gain) and heading_gain > 0):
            raise ValueError(f"heading_gain must be a finite number > 0, got {heading_gain!r}")
        if not (math.isfinite(speed_fraction) and 0 < speed_fraction <= 1):
            raise ValueError(f"speed_fraction must be in (0, 1], got {speed_fraction!r}")
        super().__init__()
        self.heading_gain = float(heading_gain)
        self.speed_fraction = float(speed_fraction)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        pose = structured_info(info, "StraightChaser")["estimate"]["pose"]
        goal = self._goal(info)
        if goal is None:
            return self._map(0.0, 0.0, self._search.omega)
        # (wrap_angle of a float is a float: float() only tells the type checker)
        bearing = float(
            wrap_angle(math.atan2(goal[1] - pose[1], goal[0] - pose[0]) - float(pose[2]))
        )
        r = self._map.robot
        speed = self.speed_fraction * r.vx_max * max(0.0, math.cos(bearing)) ** 2
        return self._map(speed, 0.0, self.heading_gain * bearing)


class PotentialField(_Chaser):
    """Classic artificial potential field (Khatib): attraction to the target, repulsion from each
    perceived body within ``influence`` of its edge, the resulting world-frame velocity turned
    into a body-frame command while the robot turns to face it.

    :param attraction: attractive gain [1/s], > 0 (speed = gain * distance, saturated).
    :param repulsion: repulsive gain [m^2/s], >= 0.
    :param influence: edge-to-edge distance beyond which a body does not repel [m], > 0.
    :param speed_fraction: speed cap as a fraction of ``vx_max``, in (0, 1].
    """

    def __init__(
        self,
        attraction: float = 1.0,
        repulsion: float = 0.6,
        influence: float = 1.0,
        speed_fraction: float = 0.6,
        heading_gain: float = 2.5,
    ) -> None:
        for name, value, ok, allowed in (
            ("attraction", attraction, attraction > 0, "> 0 1/s"),
            ("repulsion", repulsion, repulsion >= 0, ">= 0 m^2/s"),
            ("influence", influence, influence > 0, "> 0 m"),
            ("speed_fraction", speed_fraction, 0 < speed_fraction <= 1, "in (0, 1]"),
            ("heading_gain", heading_gain, heading_gain > 0, "> 0 1/s"),
        ):
            if not (math.isfinite(value) and ok):
                raise ValueError(f"{name} must be finite and {allowed}, got {value!r}")
        self.attraction, self.repulsion, self.influence = attraction, repulsion, influence
        super().__init__()
        self.speed_fraction, self.heading_gain = speed_fraction, heading_gain

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        est = structured_info(info, "PotentialField")["estimate"]
        pose = np.asarray(est["pose"], dtype=float)
        r = self._map.robot
        goal = self._goal(info)
        if goal is None:
            return self._map(0.0, 0.0, self._search.omega)
        v = self.attraction * (goal - pose[:2])
        bodies = np.asarray(est["obstacles"], dtype=float).reshape(-1, 3)
        if bodies.shape[0]:
            d = pose[:2] - bodies[:, :2]
            centre = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-6)
            gap = np.maximum(centre - bodies[:, 2] - r.radius, 1e-3)
            near = (gap < self.influence) & np.isfinite(gap)
            # Gradient of 0.5 k (1/gap - 1/influence)^2, pointing away from the body.
            mag = self.repulsion * (1.0 / gap - 1.0 / self.influence) / gap**2
            v = v + np.sum(np.where(near, mag, 0.0)[:, None] * d / centre[:, None], axis=0)
        cap = self.speed_fraction * r.vx_max
        speed = float(np.hypot(v[0], v[1]))
        if speed > cap:
            v *= cap / speed
        c, s = math.cos(pose[2]), math.sin(pose[2])
        vx, vy = c * v[0] + s * v[1], -s * v[0] + c * v[1]
        bearing = math.atan2(v[1], v[0]) - float(pose[2]) if speed > 1e-9 else 0.0
        return self._map(vx, vy, self.heading_gain * float(wrap_angle(bearing)))


class RandomController(Controller):
    """Uniform random actions in ``[-1, 1]^4`` (kick included), drawn from a generator seeded by
    :meth:`reset`'s ``seed``: the same seed gives the same action sequence."""

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        self._rng = np.random.default_rng(seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self._rng.uniform(-1.0, 1.0, 4).astype(np.float32)
