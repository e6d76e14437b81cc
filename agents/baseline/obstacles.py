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
    :param margin_per_m: added to the margin per metre of range to the body's centre [m/m],
        >= 0 (detection noise grows with range; see ``BaselineConfig.margin_per_m``).
    :param speed_margin: added to the margin per m/s of a body's perceived speed [s], >= 0
        (``BaselineConfig.speed_margin``); only speeds above ``speed_floor`` [m/s] count.
    """

    def __init__(
        self,
        robot_radius: float,
        margin: float,
        max_range: float = np.inf,
        margin_per_m: float = 0.0,
        speed_margin: float = 0.0,
        speed_floor: float = 0.3,
    ) -> None:
        if not np.isfinite(robot_radius) or robot_radius <= 0:
            raise ValueError(f"robot_radius must be a finite number > 0 m, got {robot_radius!r}")
        if not np.isfinite(margin) or margin < 0:
            raise ValueError(f"margin must be a finite number >= 0 m, got {margin!r}")
        if not max_range > 0:
            raise ValueError(f"max_range must be > 0 m, got {max_range!r}")
        if not np.isfinite(margin_per_m) or margin_per_m < 0:
            raise ValueError(f"margin_per_m must be a finite number >= 0, got {margin_per_m!r}")
        if not np.isfinite(speed_margin) or speed_margin < 0:
            raise ValueError(f"speed_margin must be a finite number >= 0 s, got {speed_margin!r}")
        self.margin_per_m = float(margin_per_m)
        self.speed_margin, self.speed_floor = float(speed_margin), float(speed_floor)
        self.robot_radius = float(robot_radius)
        self.margin = float(margin)
        self.max_range = float(max_range)
        self._empty = np.zeros((0, 3))
        #: (k,) speeds [m/s] of the last call's circles (0 where none were given).
        self.speeds = np.zeros(0)
        #: indices of the last call's input rows that became its circles, in order.
        self.kept = np.zeros(0, dtype=np.intp)

    def __call__(
        self, bodies: np.ndarray | None, position: np.ndarray, speeds: np.ndarray | None = None
    ) -> np.ndarray:
        """Keep-out circles ``(k, 3)`` for perceived ``bodies`` ``(k, 3)`` rows ``(x, y, r)``;
        ``speeds`` ``(k,)`` of the bodies [m/s] are kept for the same rows in :attr:`speeds`.

        Rows with non-finite entries (a detection the perception could not place) are dropped,
        because one NaN would poison the whole plan.
        """
        if bodies is None or len(bodies) == 0:
            self.speeds = np.zeros(0)
            self.kept = np.zeros(0, dtype=np.intp)
            return self._empty
        b = np.asarray(bodies, dtype=float).reshape(-1, 3)
        keep = np.isfinite(b).all(axis=1)
        if np.isfinite(self.max_range):
            d2 = (b[:, 0] - position[0]) ** 2 + (b[:, 1] - position[1]) ** 2
            keep &= d2 <= self.max_range**2
        every = keep.all()
        self.kept = np.flatnonzero(keep)
        out = b[keep] if not every else b.copy()
        out[:, 2] = np.maximum(out[:, 2], 0.0) + self.robot_radius + self.margin
        if self.margin_per_m > 0.0:
            out[:, 2] += self.margin_per_m * np.hypot(
                out[:, 0] - position[0], out[:, 1] - position[1]
            )
        if speeds is None or len(speeds) != len(b):
            self.speeds = np.zeros(len(out))
        else:
            self.speeds = np.asarray(speeds, dtype=float) if every else speeds[keep]
            if self.speed_margin > 0.0:
                v = np.nan_to_num(self.speeds)
                out[:, 2] += self.speed_margin * np.where(v > self.speed_floor, v, 0.0)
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
    :param predict: a remembered body moves on at its last perceived velocity (constant
        velocity); off: it stays where it was last seen.
    :param predict_speed: predict only bodies seen faster than this [m/s], >= 0 (0.5: the
        default perception's velocity noise is 0.15 m/s per axis, so a standing body reads
        above 0.5 m/s with p ~0.004 per detection, above 0.3 m/s with p ~0.14).
    :param stale_rows: a row the perception reports from its own memory (``ages`` > 0, velocity
        reported 0) is remembered from when it was last seen (``now - age``, not now) with the
        speed and memory length of the entry it continues (off: as a fresh sighting of a
        standing body, so a body that walked out of view stayed a standing phantom at its old
        place for ``horizon`` seconds after the perception dropped it).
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
        predict: bool = False,
        predict_speed: float = 0.5,
        stale_rows: bool = False,
    ) -> None:
        for name, value, ok, allowed in (
            ("horizon", horizon, horizon >= 0, ">= 0 s"),
            ("fov", fov, 0 < fov <= 2 * np.pi, "in (0, 2 pi] rad"),
            ("view_range", view_range, view_range > 0, "> 0 m"),
            ("inflation", inflation, inflation >= 0, ">= 0 m/s"),
            ("match_distance", match_distance, match_distance > 0, "> 0 m"),
            ("moving_speed", moving_speed, moving_speed >= 0, ">= 0 m/s"),
            ("moving_horizon", moving_horizon, moving_horizon >= 0, ">= 0 s"),
            ("predict_speed", predict_speed, predict_speed >= 0, ">= 0 m/s"),
        ):
            if not (np.isfinite(value) and ok):
                raise ValueError(f"memory {name} must be finite and {allowed}, got {value!r}")
        self.horizon, self.fov, self.view_range = float(horizon), float(fov), float(view_range)
        self.inflation, self.match_distance = float(inflation), float(match_distance)
        self.moving_speed, self.moving_horizon = float(moving_speed), float(moving_horizon)
        self.predict, self.predict_speed = bool(predict), float(predict_speed)
        self.stale_rows = bool(stale_rows)
        self.reset()

    def reset(self) -> None:
        self._bodies = np.zeros((0, 3))  # x, y, r as last seen
        self._seen = np.zeros(0)  # time last seen [s]
        self._expiry = np.zeros(0)  # memory length of each entry [s]
        self._speed = np.zeros(0)  # speed last seen [m/s] (0 when unknown)
        self._velocity = np.zeros((0, 2))  # velocity last seen [m/s] (0 when unknown)
        #: (k + m,) speeds [m/s] of the last call's bodies, in the same order.
        self.speeds = np.zeros(0)
        #: (k + m, 2) velocities [m/s] of the last call's bodies: 0 unless seen faster than
        #: ``predict_speed`` (a standing body's perceived velocity is noise).
        self.velocities = np.zeros((0, 2))

    def __call__(
        self,
        detections: np.ndarray | None,
        pose: np.ndarray,
        now: float,
        velocities: np.ndarray | None = None,
        ages: np.ndarray | None = None,
    ) -> np.ndarray:
        """Current detections ``(k, 3)`` plus the remembered bodies not seen now ``(m, 3)``;
        ``velocities`` ``(k, 2)`` of the detections (world frame) pick their memory length, and
        their speeds (a remembered body's: as last seen; NaN: 0) are left in :attr:`speeds`.

        With ``predict``, ``ages`` ``(k,)`` [s] mark the perception's own remembered rows (age
        > 0: reported where last seen, velocity unknown): such a row takes the velocity of the
        entry it continues and is moved on by ``velocity * age``."""
        det = np.zeros((0, 3)) if detections is None else np.asarray(detections, float)
        det = det.reshape(-1, 3)
        good = np.isfinite(det).all(axis=1)
        det = det[good]
        speed_new = np.zeros(det.shape[0])
        vel_new = np.zeros((det.shape[0], 2))
        moving = None
        if velocities is not None and len(velocities) == len(good):
            v = np.asarray(velocities, float).reshape(-1, 2)[good]
            speed = np.hypot(v[:, 0], v[:, 1])
            moving = ~(speed <= self.moving_speed)  # NaN counts as moving
            speed_new = np.nan_to_num(speed)
            # Only a body seen clearly moving is moved on: a standing one's velocity is noise,
            # which integrated over seconds would walk it off its place.
            vel_new = np.where((speed > self.predict_speed)[:, None], np.nan_to_num(v), 0.0)
        if self.horizon == 0:
            self.speeds, self.velocities = speed_new, vel_new
            return det
        expiry_new = np.full(det.shape[0], self.horizon)
        if moving is not None:
            expiry_new[moving] = min(self.horizon, self.moving_horizon)
        mem, seen, expiry = self._bodies, self._seen, self._expiry
        seen_new = np.full(det.shape[0], now)
        raw = det
        if self.predict and ages is not None and len(ages) == len(good) and mem.shape[0]:
            det, seen_new = self._continue(det, np.asarray(ages, float)[good], now, vel_new)
            speed_new = np.hypot(vel_new[:, 0], vel_new[:, 1])
            moved = speed_new > self.moving_speed
            expiry_new[moved] = min(self.horizon, self.moving_horizon)
        if self.stale_rows and ages is not None and len(ages) == len(good) and mem.shape[0]:
            age = np.nan_to_num(np.asarray(ages, float)[good])
            stale = np.flatnonzero(age > 0.0)
            if len(stale):
                # A row from the perception's own memory was seen ``age`` ago, at the speed of
                # the entry it continues: remember it from then, as moving if that one was.
                d2 = ((det[stale, None, :2] - mem[None, :, :2]) ** 2).sum(axis=-1)
                j = np.argmin(d2, axis=1)
                hit = d2[np.arange(len(stale)), j] < self.match_distance**2
                rows, j = stale[hit], j[hit]
                speed_new[rows] = np.maximum(speed_new[rows], self._speed[j])
                seen_new[stale] = np.minimum(seen_new[stale], now - age[stale])
                seen_new[rows] = np.minimum(seen_new[rows], self._seen[j])
                expiry_new[rows] = np.minimum(expiry_new[rows], self._expiry[j])
        keep = (now - seen) <= expiry
        where = mem[:, :2]
        if self.predict and mem.shape[0]:
            where = where + self._velocity * (now - seen)[:, None]
        if mem.shape[0] and det.shape[0]:
            d2 = ((where[:, None, :] - det[None, :, :2]) ** 2).sum(axis=-1)
            keep &= ~(d2 < self.match_distance**2).any(axis=1)
        if mem.shape[0]:
            rel = where - pose[:2]
            dist = np.hypot(rel[:, 0], rel[:, 1])
            bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - pose[2])
            in_view = (np.abs(bearing) < 0.5 * self.fov - 0.1) & (dist < self.view_range)
            keep &= ~in_view
        mem, seen, expiry, where = mem[keep], seen[keep], expiry[keep], where[keep]
        mem_speed, mem_vel = self._speed[keep], self._velocity[keep]
        self._bodies = np.vstack((raw, mem))
        self._seen = np.concatenate((seen_new, seen))
        self._expiry = np.concatenate((expiry_new, expiry))
        self._speed = self.speeds = np.concatenate((speed_new, mem_speed))
        self._velocity = self.velocities = np.vstack((vel_new, mem_vel))
        if not mem.shape[0]:
            return det
        grown = mem.copy()
        grown[:, :2] = where
        grown[:, 2] += self.inflation * (now - seen)
        return np.vstack((det, grown))

    def _continue(
        self, det: np.ndarray, ages: np.ndarray, now: float, vel: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows the perception reports from its own memory (``ages`` > 0) continued at the
        velocity of the stored entry at their place (``vel`` is updated in place): the moved
        rows and the times they were last seen."""
        stale = np.flatnonzero(ages > 0.0)
        seen_new = np.full(det.shape[0], now)
        if not len(stale):
            return det, seen_new
        mem = self._bodies
        d2 = ((det[stale, None, :2] - mem[None, :, :2]) ** 2).sum(axis=-1)
        j = np.argmin(d2, axis=1)
        hit = d2[np.arange(len(stale)), j] < self.match_distance**2
        rows, j = stale[hit], j[hit]
        out = det.copy()
        vel[rows] = self._velocity[j]
        seen_new[rows] = self._seen[j]
        out[rows, :2] += vel[rows] * (now - seen_new[rows])[:, None]
        return out, seen_new


def with_predicted(
    bodies: np.ndarray, speeds: np.ndarray, velocities: np.ndarray, horizon: float
) -> tuple[np.ndarray, np.ndarray]:
    """``bodies`` (k, 3) and their ``speeds`` (k,), plus each body with a nonzero velocity
    (``velocities`` (k, 2) [m/s], e.g. :attr:`ObstacleMemory.velocities`) where it will be after
    ``horizon`` [s] at that velocity (constant velocity; ``BaselineConfig.predict_horizon``), so
    DAVG and the cf-MPC keep out of where a walking body is going, not only of where it is."""
    if horizon <= 0 or len(velocities) != len(bodies) or not len(bodies):
        return bodies, speeds
    moving = np.flatnonzero(np.hypot(velocities[:, 0], velocities[:, 1]) > 0.0)
    if not len(moving):
        return bodies, speeds
    ahead = bodies[moving].copy()
    ahead[:, :2] += horizon * velocities[moving]
    return np.vstack((bodies, ahead)), np.concatenate((speeds, speeds[moving]))


#: A wall as a keep-out circle this large [m]: its tangent plane facing the robot is the wall's
#: line (sag 4.5 mm 3 m along the wall).
WALL_RADIUS = 1000.0


def wall_rows(
    position: np.ndarray,
    half_extents: tuple[float, float],
    clearance: float,
    reach: float,
    *,
    no_closer: bool = True,
) -> np.ndarray:
    """Keep-out circles ``(k, 3)`` for the walls of the area ``|x| <= hx, |y| <= hy`` nearer than
    ``reach`` [m] to ``position``: each a circle of radius ``WALL_RADIUS + clearance`` centred on
    the robot's perpendicular to the wall, so its tangent plane is the wall moved in by
    ``clearance`` [m]. With ``no_closer`` a robot already within ``clearance`` of a wall gets
    the row "no closer" (the radius shrunk to its distance), which keeps the row feasible
    (``BaselineConfig.walls``); without it (the shield's backup) the full clearance."""
    hx, hy = half_extents
    x, y = float(position[0]), float(position[1])
    big = WALL_RADIUS
    rows = [
        (hx + big, y, hx - x),
        (-hx - big, y, x + hx),
        (x, hy + big, hy - y),
        (x, -hy - big, y + hy),
    ]

    def radius(gap: float) -> float:
        return big + (min(clearance, max(gap, 0.0)) if no_closer else clearance)

    out = [(cx, cy, radius(gap)) for cx, cy, gap in rows if gap < reach]
    return np.array(out, dtype=float).reshape(-1, 3)
