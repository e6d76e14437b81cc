"""Camera detections of bodies and the ball, vectorised over (observer, body) pairs.

Geometry is evaluated in each observer's *true* camera frame (what the camera really sees), and the
measured relative positions are then expressed in the observer's *estimated* world frame, as a real
robot does with its localisation: ``p_hat = x_hat + R(theta_hat) R(theta)^T (p - x) + noise``. So a
pose error shifts and rotates everything the robot sees, and a robot whose estimate has drifted
into an obstacle really does "see" itself inside it (the paper's hard case).

Per step and per (observer, body) pair, in this order:

1. visible if active, not the observer itself, centre within ``fov / 2`` of the true heading and
   within ``max_range``;
2. occluded (optional) if its centre bearing lies inside the angular shadow ``asin(r_k / d_k)`` of
   a nearer active body ``k``;
3. a two-state Markov flicker chain per pair (``p_flicker_off`` on->off, ``p_flicker_on`` off->on,
   advanced every step whether or not the body is in view) must be "on";
4. an independent miss with probability ``p_miss``;
5. a detection's position gets isotropic Gaussian noise of std
   ``detection_noise + detection_noise_per_m * range``; its velocity gets
   ``velocity_noise_obstacle``.

Track memory: a body last detected ``age <= memory`` seconds ago and not detected now is still
reported at its last estimated position, with zero velocity (unknown) and its radius inflated by
``memory_inflation * age`` (the decay: growing uncertainty). Ghosts (false positives) arrive as a
Poisson process of rate ``ghost_rate`` per observer, uniform in bearing over the FOV and in range
over [0.5 m, min(range limit, 20 m)], radius ``ghost_radius``; they last one step and are never
remembered.

Implementation: planar vectors are complex numbers (a rotation is one multiply) and the ball is
an extra target column, so one step is a few dozen numpy calls whatever the body count.

The ball follows steps 1, 2, 4 (``p_miss_ball``) and 5; its last estimate is kept indefinitely
with its age, as :class:`~soccer_env.state.Percept` requires.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from soccer_env.perception.config import PerceptionConfig

_GHOST_MIN_RANGE = 0.5  # m: nearer than this a humanoid's camera sees only its own feet
_GHOST_MAX_RANGE = 20.0  # m: beyond the pitch diagonal; caps 'unlimited' ranges


@dataclass
class Detections:
    """One step's output for every observer (rows) and body (columns)."""

    report: np.ndarray  # (n_r, n_b) bool: body is in the observer's percept (fresh or remembered)
    fresh: np.ndarray  # (n_r, n_b) bool: detected at this step
    position: np.ndarray  # (n_r, n_b) complex x + iy estimated world position (where report)
    radius: np.ndarray  # (n_r, n_b)
    velocity: np.ndarray  # (n_r, n_b) complex vx + i vy
    ghosts: list[np.ndarray]  # per observer (g, 3) rows x, y, r
    ball: np.ndarray  # (n_r, 2) last ball estimate (NaN if never seen)
    ball_visible: np.ndarray  # (n_r,) bool
    ball_age: np.ndarray  # (n_r,) s


class DetectionModel:
    """Per-episode detection state: flicker chains, track memory, last ball estimate."""

    def __init__(self, config: PerceptionConfig, dt: float) -> None:
        self.config = config
        self.dt = dt
        self._lam_ghost = config.ghost_rate * dt
        self._half_fov = config.fov / 2.0
        self._cos_half_fov = math.cos(self._half_fov)
        self._full_view = config.fov >= 2.0 * math.pi
        self._noisy = (
            config.detection_noise > 0.0
            or config.detection_noise_per_m > 0.0
            or config.velocity_noise_obstacle > 0.0
        )
        # Poisson(lam) CDF up to where the remaining tail is below 1e-12.
        lam, k, pmf, cdf = self._lam_ghost, 0, math.exp(-self._lam_ghost), []
        total = pmf
        while lam > 0.0 and 1.0 - total > 1e-12 and k < 1000:
            cdf.append(total)
            k += 1
            pmf *= lam / k
            total += pmf
        cdf.append(total)
        self._ghost_cdf = np.array(cdf)

    def reset(self, n_robots: int, n_bodies: int, rng: np.random.Generator) -> None:
        self.rng = rng
        self.n_r, self.n_b = n_robots, n_bodies
        c = self.config
        # Start the flicker chains in their stationary distribution (no start-up transient).
        denom = c.p_flicker_off + c.p_flicker_on
        p_on = 1.0 if denom == 0.0 else c.p_flicker_on / denom
        self.flicker_on = (
            rng.random((n_robots, n_bodies)) < p_on
            if p_on < 1.0
            else np.ones((n_robots, n_bodies), dtype=bool)
        )
        self.last_seen = np.full((n_robots, n_bodies), -np.inf)
        self.last_pos = np.zeros((n_robots, n_bodies), dtype=complex)
        self.last_radius = np.zeros((n_robots, n_bodies))
        self.ball = np.full(n_robots, np.nan + 1j * np.nan)
        self.ball_seen = np.full(n_robots, -np.inf)
        # Observer i never sees itself (body row i); the last column is the ball.
        self._valid_template = ~np.eye(n_robots, n_bodies + 1, dtype=bool)
        self._ghost_range = min(c.max_range, _GHOST_MAX_RANGE)

    def step(
        self,
        time: float,
        true_pose: np.ndarray,
        est_pose: np.ndarray,
        bodies: np.ndarray,
        body_velocity: np.ndarray,
        active: np.ndarray,
        ball: np.ndarray,
    ) -> Detections:
        # Planar vectors as complex numbers: rotations become one multiply, and the ball rides
        # along as an extra target column (index n_b) that casts no shadow.
        c = self.config
        rng = self.rng
        n_r, n_b = self.n_r, self.n_b
        xy = np.ascontiguousarray(true_pose[:, :2], dtype=float).view(complex)[:, 0]
        theta = true_pose[:, 2]
        targets = np.concatenate((bodies[:, :2], ball[None, :]), dtype=float).view(complex)[:, 0]
        rel = targets[None, :] - xy[:, None]  # (n_r, n_b + 1)
        dist = np.abs(rel)
        valid = self._valid_template.copy()
        valid[:, :n_b] &= active[None, :]
        seen = valid & (dist <= c.max_range)
        if not self._full_view:
            # |bearing| <= fov/2  <=>  cos(bearing) >= cos(fov/2): no angles, no wrapping.
            forward = (rel * np.exp(-1j * theta)[:, None]).real
            seen &= forward >= dist * self._cos_half_fov
        if c.occlusion and n_b > 0:
            # Target j is in the shadow of nearer body k when the angle between them is below
            # asin(r_k / d_k), i.e. rel_j . rel_k > d_j * sqrt(d_k^2 - r_k^2) (observer inside
            # k: a half-plane shadow, the sqrt clamps to 0).
            d_b = dist[:, :n_b]
            rel_b = rel[:, :n_b]
            dot = (rel[:, :, None] * rel_b.conj()[:, None, :]).real
            edge = np.sqrt(np.maximum(d_b * d_b - bodies[None, :, 2] ** 2, 0.0))
            shadow = (dot > dist[:, :, None] * edge[:, None, :]) & (
                d_b[:, None, :] < dist[:, :, None]
            )
            shadow &= valid[:, None, :n_b]  # inactive bodies and the observer cast no shadow
            seen &= ~shadow.any(axis=2)
        u = rng.random((4, n_r, n_b + 1))  # flicker off/on, miss, ghost count (column 0)
        if c.p_flicker_off > 0.0 or c.p_flicker_on < 1.0:
            on = self.flicker_on
            self.flicker_on = np.where(
                on, u[0, :, :n_b] >= c.p_flicker_off, u[1, :, :n_b] < c.p_flicker_on
            )
            seen[:, :n_b] &= self.flicker_on
        if c.p_miss > 0.0:
            seen[:, :n_b] &= u[2, :, :n_b] >= c.p_miss
        if c.p_miss_ball > 0.0:
            seen[:, n_b] &= u[2, :, n_b] >= c.p_miss_ball

        # Frame change true camera -> estimated world: p_hat = p + e + (meas - rel)
        # + (R(dth) - 1) meas; written this way it is bit-for-bit truth when every error is zero.
        e = np.ascontiguousarray(est_pose[:, :2], dtype=float).view(complex)[:, 0] - xy
        # exp(i dth) is periodic: no wrapping of the heading error needed.
        rot_m1 = (np.exp(1j * (est_pose[:, 2] - theta)) - 1.0)[:, None]
        pos = targets[None, :] + e[:, None]
        # One draw for position (n_b + 1 columns) and velocity (n_b columns) noise.
        z = (
            rng.standard_normal((n_r, 2 * n_b + 1, 2)).view(complex)[..., 0]
            if self._noisy
            else None
        )
        if c.detection_noise > 0.0 or c.detection_noise_per_m > 0.0:
            noise = (c.detection_noise + c.detection_noise_per_m * dist) * z[:, : n_b + 1]
            meas = rel + noise
            pos += noise
        else:
            meas = rel
        pos += rot_m1 * meas
        vel = np.ascontiguousarray(body_velocity, dtype=float).view(complex)[:, 0][None, :]
        if c.velocity_noise_obstacle > 0.0:
            vel = vel + c.velocity_noise_obstacle * z[:, n_b + 1 :]
        vel = vel * (1.0 + rot_m1)

        # Track memory (the updated last position is also this step's reported position).
        fresh = seen[:, :n_b]
        self.last_seen = np.where(fresh, time, self.last_seen)
        self.last_pos = position = np.where(fresh, pos[:, :n_b], self.last_pos)
        self.last_radius = np.where(fresh, bodies[None, :, 2], self.last_radius)
        # Clipped so never-seen pairs (last_seen = -inf) give no inf * 0 below.
        age = np.minimum(time - self.last_seen, 1e9)
        report = fresh | (age <= c.memory + 1e-9)
        radius = (
            self.last_radius + c.memory_inflation * age if c.memory_inflation else self.last_radius
        )
        velocity = np.where(fresh, vel, 0.0)

        ball_seen = seen[:, n_b]
        self.ball[ball_seen] = pos[ball_seen, n_b]
        self.ball_seen[ball_seen] = time
        ball_age = np.where(ball_seen, 0.0, time - self.ball_seen)

        ghosts = self._ghosts(est_pose, u[3, :, 0])
        return Detections(
            report=report,
            fresh=fresh,
            position=position,
            radius=radius,
            velocity=velocity,
            ghosts=ghosts,
            ball=self.ball.view(float).reshape(n_r, 2).copy(),
            ball_visible=ball_seen,
            ball_age=ball_age,
        )

    def _ghosts(self, est_pose: np.ndarray, u: np.ndarray) -> list[np.ndarray]:
        n_r = self.n_r
        empty = np.zeros((0, 3))
        if self._lam_ghost <= 0.0:
            return [empty] * n_r
        # Poisson counts by inverting the CDF with one uniform per observer (cheaper than a
        # generator call; exact up to the tabulated tail).
        counts = np.searchsorted(self._ghost_cdf, u, side="right")
        total = int(counts.sum())
        if total == 0:
            return [empty] * n_r
        owner = np.repeat(np.arange(n_r), counts)
        u = self.rng.random((total, 2))
        bearing = (2.0 * u[:, 0] - 1.0) * self._half_fov
        rng_ = _GHOST_MIN_RANGE + u[:, 1] * max(0.0, self._ghost_range - _GHOST_MIN_RANGE)
        # Placed in the true FOV, then expressed in the estimated world frame like any detection.
        ang = est_pose[owner, 2] + bearing  # = true heading + heading error + bearing
        rows = np.column_stack(
            [
                est_pose[owner, 0] + rng_ * np.cos(ang),
                est_pose[owner, 1] + rng_ * np.sin(ang),
                np.full(total, self.config.ghost_radius),
            ]
        )
        split = np.cumsum(counts)[:-1]
        return np.split(rows, split)
