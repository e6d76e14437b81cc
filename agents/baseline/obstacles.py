"""Perceived bodies -> circular keep-out regions for DAVG and cf-MPC.

A body seen at ``(x, y)`` with radius ``r`` becomes the circle ``(x, y, r + robot_radius + margin)``
around which the robot's *centre* must stay (configuration space of a disc robot). The margin
absorbs what the perception and the tracker get wrong: estimate noise, latency, and the chord
between MPC samples.
"""

from __future__ import annotations

import numpy as np

from planners.geometry import wrap_angle


class ObstacleConverter:
    """Reusable converter (one output buffer per size, no per-tick allocation beyond the first).

    :param robot_radius: own radius [m], > 0 (``info["robot"]["radius"]``).
    :param margin: safety margin added to every keep-out radius [m], >= 0.
    :param max_range: bodies farther than this from the robot centre are dropped [m], > 0.
    """

    def __init__(self, robot_radius: float, margin: float, max_range: float = np.inf) -> None:
        if not np.isfinite(robot_radius) or robot_radius <= 0:
            raise ValueError(f"robot_radius must be a finite number > 0 m, got {robot_radius!r}")
        if not np.isfinite(margin) or margin < 0:
            raise ValueError(f"margin must be a finite number >= 0 m, got {margin!r}")
        if not max_range > 0:
            raise ValueError(f"max_range must be > 0 m, got {max_range!r}")
        self.robot_radius = float(robot_radius)
        self.margin = float(margin)
        self.max_range = float(max_range)
        self._empty = np.zeros((0, 3))

    def __call__(self, bodies: np.ndarray | None, position: np.ndarray) -> np.ndarray:
        """Keep-out circles ``(k, 3)`` for perceived ``bodies`` ``(k, 3)`` rows ``(x, y, r)``.

        Rows with non-finite entries (a detection the perception could not place) are dropped,
        because one NaN would poison the whole plan.
        """
        if bodies is None or len(bodies) == 0:
            return self._empty
        b = np.asarray(bodies, dtype=float).reshape(-1, 3)
        keep = np.isfinite(b).all(axis=1)
        if np.isfinite(self.max_range):
            d2 = (b[:, 0] - position[0]) ** 2 + (b[:, 1] - position[1]) ** 2
            keep &= d2 <= self.max_range**2
        out = b[keep] if not keep.all() else b.copy()
        out[:, 2] = np.maximum(out[:, 2], 0.0) + self.robot_radius + self.margin
        return out


class ObstacleMemory:
    """Short-term memory of bodies that left the camera's view.

    The perception reports only what the head camera sees (a 90 degree cone, with occlusion) and
    forgets after 0.5 s, so a body the robot is walking past drops out exactly when it is beside
    the robot; in the env episodes every baseline collision was with such a body. The memory keeps
    each detection's last position for ``horizon`` seconds, its radius grown by ``inflation`` per
    second of age (it may have moved), and drops it when it is matched by a new detection (the
    detection replaces it) or when its place is inside the current view cone but nothing is
    detected there (it has gone). A body seen moving (speed above ``moving_speed``) is kept only
    ``moving_horizon`` seconds: where it went is a guess, and a stale phantom in the robot's way
    costs more than it saves.

    :param horizon: how long an unseen body is remembered [s], >= 0 (0 disables the memory).
    :param fov: full horizontal field of view of the camera [rad], in (0, 2 pi].
    :param view_range: range within which an absent body would have been seen [m], > 0.
    :param inflation: growth of a remembered radius per second of age [m/s], >= 0.
    :param match_distance: a detection this close to a remembered centre is the same body [m].
    :param moving_speed: speed above which a detection counts as moving [m/s], >= 0.
    :param moving_horizon: memory of a moving body [s], >= 0.
    """

    def __init__(
        self,
        horizon: float = 3.0,
        fov: float = np.deg2rad(90.0),
        view_range: float = 6.0,
        inflation: float = 0.1,
        match_distance: float = 0.5,
        moving_speed: float = 0.3,
        moving_horizon: float = 0.5,
    ) -> None:
        for name, value, ok, allowed in (
            ("horizon", horizon, horizon >= 0, ">= 0 s"),
            ("fov", fov, 0 < fov <= 2 * np.pi, "in (0, 2 pi] rad"),
            ("view_range", view_range, view_range > 0, "> 0 m"),
            ("inflation", inflation, inflation >= 0, ">= 0 m/s"),
            ("match_distance", match_distance, match_distance > 0, "> 0 m"),
            ("moving_speed", moving_speed, moving_speed >= 0, ">= 0 m/s"),
            ("moving_horizon", moving_horizon, moving_horizon >= 0, ">= 0 s"),
        ):
            if not (np.isfinite(value) and ok):
                raise ValueError(f"memory {name} must be finite and {allowed}, got {value!r}")
        self.horizon, self.fov, self.view_range = float(horizon), float(fov), float(view_range)
        self.inflation, self.match_distance = float(inflation), float(match_distance)
        self.moving_speed, self.moving_horizon = float(moving_speed), float(moving_horizon)
        self.reset()

    def reset(self) -> None:
        self._bodies = np.zeros((0, 3))  # x, y, r as last seen
        self._seen = np.zeros(0)  # time last seen [s]
        self._expiry = np.zeros(0)  # memory length of each entry [s]

    def __call__(
        self,
        detections: np.ndarray | None,
        pose: np.ndarray,
        now: float,
        velocities: np.ndarray | None = None,
    ) -> np.ndarray:
        """Current detections ``(k, 3)`` plus the remembered bodies not seen now ``(m, 3)``;
        ``velocities`` ``(k, 2)`` of the detections (world frame) pick their memory length."""
        det = np.zeros((0, 3)) if detections is None else np.asarray(detections, float)
        det = det.reshape(-1, 3)
        good = np.isfinite(det).all(axis=1)
        det = det[good]
        if self.horizon == 0:
            return det
        expiry_new = np.full(det.shape[0], self.horizon)
        if velocities is not None and len(velocities) == len(good):
            v = np.asarray(velocities, float).reshape(-1, 2)[good]
            moving = ~(np.hypot(v[:, 0], v[:, 1]) <= self.moving_speed)  # NaN counts as moving
            expiry_new[moving] = min(self.horizon, self.moving_horizon)
        mem, seen, expiry = self._bodies, self._seen, self._expiry
        keep = (now - seen) <= expiry
        if mem.shape[0] and det.shape[0]:
            d2 = ((mem[:, None, :2] - det[None, :, :2]) ** 2).sum(axis=-1)
            keep &= ~(d2 < self.match_distance**2).any(axis=1)
        if mem.shape[0]:
            rel = mem[:, :2] - pose[:2]
            dist = np.hypot(rel[:, 0], rel[:, 1])
            bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - pose[2])
            in_view = (np.abs(bearing) < 0.5 * self.fov - 0.1) & (dist < self.view_range)
            keep &= ~in_view
        mem, seen, expiry = mem[keep], seen[keep], expiry[keep]
        self._bodies = np.vstack((det, mem))
        self._seen = np.concatenate((np.full(det.shape[0], now), seen))
        self._expiry = np.concatenate((expiry_new, expiry))
        if not mem.shape[0]:
            return det
        grown = mem.copy()
        grown[:, 2] += self.inflation * (now - seen)
        return np.vstack((det, grown))
