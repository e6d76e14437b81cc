"""The shield's keep-out memory: tracks of perceived bodies, kept while out of view.

The replays of the shielded straight chaser and SAC on the `train` families (docs/shield.md)
found most contacts with bodies the shield had no circle for: standing bodies beside or behind a
robot that had lingered near them longer than the baseline memory's 3 s, and walking bodies that
left the camera's 90 degree cone and were forgotten after 0.5 s. This memory keeps a track per
body instead:

- a **standing** body (perceived slower than ``moving_speed``) that left the view is kept for
  ``static_horizon`` seconds where it was last seen, its radius grown by ``static_growth`` per
  second of age up to ``max_growth`` (the robot's own pose estimate drifts);
- a **walking** body is kept for ``moving_horizon`` seconds, moved on at its last perceived
  velocity for at most ``predict_horizon`` seconds (constant velocity, then it stands), its radius
  grown by ``moving_growth`` per second of age up to ``max_growth``;
- a track whose predicted place is well inside the view cone with nothing reported there is
  dropped (it has gone);
- a row the perception reports from its own memory (``age`` > 0, velocity 0, radius inflated)
  continues the track it belongs to, which keeps its own velocity and radius; an unmatched one
  starts a standing track as seen ``age`` ago.

Pure numpy, deterministic, no per-body Python objects.
"""

from __future__ import annotations

import numpy as np

from planners.geometry import wrap_angle

__all__ = ["TrackMemory"]


class TrackMemory:
    """Keep-out tracks (see the module docstring). All times in s, distances in m.

    :param static_horizon: memory of a standing body out of view [s], >= 0.
    :param moving_horizon: memory of a walking body out of view [s], >= 0.
    :param predict_horizon: a walking track moves on for at most this long [s], >= 0.
    :param static_growth: radius growth of a standing track per second of age [m/s], >= 0.
    :param moving_growth: radius growth of a walking track per second of age [m/s], >= 0.
    :param max_growth: cap of the radius growth [m], >= 0.
    :param fov: camera field of view [rad]; view_range: its range [m].
    :param match_distance: a report this close to a track's predicted place continues it [m].
    :param moving_speed: a body perceived faster than this is walking [m/s] (the perception's
        velocity noise is 0.15 m/s per axis: a standing body reads above 0.5 m/s rarely).
    """

    def __init__(
        self,
        static_horizon: float,
        moving_horizon: float,
        predict_horizon: float,
        static_growth: float,
        moving_growth: float,
        max_growth: float,
        fov: float,
        view_range: float,
        match_distance: float = 0.5,
        moving_speed: float = 0.5,
    ) -> None:
        self.static_horizon, self.moving_horizon = float(static_horizon), float(moving_horizon)
        self.predict_horizon = float(predict_horizon)
        self.static_growth, self.moving_growth = float(static_growth), float(moving_growth)
        self.max_growth = float(max_growth)
        self.fov, self.view_range = float(fov), float(view_range)
        self.match_distance, self.moving_speed = float(match_distance), float(moving_speed)
        self.reset()

    def reset(self) -> None:
        self._p = np.zeros((0, 2))  # place last seen (world)
        self._v = np.zeros((0, 2))  # velocity last seen (0 for a standing body)
        self._r = np.zeros(0)  # radius as last seen fresh
        self._seen = np.zeros(0)  # time last seen
        #: (m, 2) velocities [m/s] of the last call's circles (0: standing).
        self.velocities = np.zeros((0, 2))
        #: (m,) perceived speeds [m/s] of the last call's circles.
        self.speeds = np.zeros(0)
        #: (m,) radius growth [m] of the last call's circles (0 for fresh detections).
        self.growth = np.zeros(0)

    def _nearest(self, q: np.ndarray, ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d2 = ((q[:, None, :] - ref[None, :, :]) ** 2).sum(axis=-1)
        j = np.argmin(d2, axis=1)
        return j, d2[np.arange(len(q)), j] < self.match_distance**2

    def _predicted(self, now: float) -> np.ndarray:
        age = np.minimum(now - self._seen, self.predict_horizon)
        return self._p + self._v * age[:, None]

    def __call__(
        self,
        detections: np.ndarray | None,
        pose: np.ndarray,
        now: float,
        velocities: np.ndarray | None = None,
        ages: np.ndarray | None = None,
    ) -> np.ndarray:
        """Bodies ``(m, 3)`` rows ``(x, y, r)`` where they are expected now (fresh detections,
        then the tracks not seen now); their velocities in :attr:`velocities`."""
        det = np.zeros((0, 3)) if detections is None else np.asarray(detections, float)
        det = det.reshape(-1, 3)
        k = det.shape[0]
        good = np.isfinite(det).all(axis=1)
        vel = np.zeros((k, 2))
        if velocities is not None and len(velocities) == k:
            vel = np.nan_to_num(np.asarray(velocities, float).reshape(-1, 2))
        age = np.zeros(k)
        if ages is not None and len(ages) == k:
            age = np.maximum(np.nan_to_num(np.asarray(ages, float).reshape(-1)), 0.0)
        fresh = good & (age <= 0.0)
        stale = good & (age > 0.0)
        speed = np.hypot(vel[:, 0], vel[:, 1])
        vel = np.where((speed > self.moving_speed)[:, None], vel, 0.0)

        where = self._predicted(now)
        m = where.shape[0]
        replaced = np.zeros(m, dtype=bool)  # by a fresh report (the report is the new state)
        continued = np.zeros(m, dtype=bool)  # by a stale report (the track keeps its state)
        new = fresh.copy()
        if m:
            rows = np.flatnonzero(fresh)
            if len(rows):
                j, hit = self._nearest(det[rows, :2], where)
                replaced[j[hit]] = True
            rows = np.flatnonzero(stale)
            if len(rows):
                # The perception reports a body it lost where it last saw it.
                j, hit = self._nearest(det[rows, :2], self._p)
                continued[j[hit]] = True
                new[rows[~hit]] = True  # unknown to us: a standing track seen ``age`` ago
        else:
            new |= stale
        keep = continued & ~replaced
        if m:
            rel = where - pose[:2]
            dist = np.hypot(rel[:, 0], rel[:, 1])
            bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - pose[2])
            in_view = (np.abs(bearing) < 0.5 * self.fov - 0.1) & (dist < self.view_range)
            moving = np.hypot(self._v[:, 0], self._v[:, 1]) > 0.0
            horizon = np.where(moving, self.moving_horizon, self.static_horizon)
            unseen = ~replaced & ~continued & ~in_view & ((now - self._seen) <= horizon)
            keep |= unseen
        p = np.vstack((det[new, :2], self._p[keep]))
        v = np.vstack((vel[new], self._v[keep]))
        r = np.concatenate((det[new, 2], self._r[keep]))
        seen = np.concatenate((now - age[new], self._seen[keep]))
        self._p, self._v, self._r, self._seen = p, v, r, seen
        out_age = now - seen
        moving = np.hypot(v[:, 0], v[:, 1]) > 0.0
        growth = np.where(moving, self.moving_growth, self.static_growth) * out_age
        out = np.empty((p.shape[0], 3))
        out[:, :2] = self._predicted(now)
        self.growth = np.minimum(growth, self.max_growth)
        out[:, 2] = r + self.growth
        self.velocities = v.copy()
        self.speeds = np.hypot(v[:, 0], v[:, 1])
        return out
