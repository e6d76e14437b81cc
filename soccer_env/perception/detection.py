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

Implementation: planar vectors are complex numbers (a rotation is one multiply), geometry is done
in each observer's camera frame, the noise is added there (isotropic, so the same in distribution
as world-frame noise) and the estimated pose then places the measurement; the ball is an extra
target column, so one step is a few dozen numpy calls whatever the body count. Nothing
random depends on the state, so the randomness is generated :data:`BLOCK` steps at a time: the
flicker chains are run ahead and folded with the misses into one per-step gate, and the noise,
ghost counts and ghost placements are pre-drawn; a step consumes one row.

The ball follows steps 1, 2, 4 (``p_miss_ball``) and 5; its last estimate is kept indefinitely
with its age, as :class:`~soccer_env.state.Percept` requires. (With ``ball_known`` the percepts
take the ball from :class:`~soccer_env.perception.model.BallModel` instead; this model still
runs unchanged.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from soccer_env.perception.config import PerceptionConfig

BLOCK = 128  # control steps of detection randomness generated at once
_GHOST_MIN_RANGE = 0.5  # m: nearer than this a humanoid's camera sees only its own feet
_GHOST_MAX_RANGE = 20.0  # m: beyond the pitch diagonal; caps 'unlimited' ranges
# "r^2" of a body that casts no shadow (inactive): its shadow edge sqrt(d^2 - r^2) is ~1e150 m,
# so no dot product exceeds it; finite, so products with a zero distance stay 0 (no NaN).
NO_SHADOW = -1e300


@dataclass(slots=True)
class Detections:
    """One step's output for every observer (rows) and body (columns)."""

    report: np.ndarray  # (n_r, n_b) bool: body is in the observer's percept (fresh or remembered)
    fresh: np.ndarray  # (n_r, n_b) bool: detected at this step
    position: np.ndarray  # (n_r, n_b) complex x + iy estimated world position (where report)
    radius: np.ndarray  # (n_r, n_b) (where report)
    velocity: np.ndarray  # (n_r, n_b) complex vx + i vy
    ghosts: list[np.ndarray]  # per observer (g, 3) rows x, y, r
    ball: np.ndarray  # (n_r, 2) last ball estimate (NaN if never seen)
    ball_visible: np.ndarray  # (n_r,) bool
    ball_age: np.ndarray  # (n_r,) s


class StepGrid(NamedTuple):
    """One step on the (n_r, n_b + 1) observer x target grid (ball last); see
    :class:`Detections` for the meaning (``seen`` = ``fresh`` plus the ball column)."""

    seen: np.ndarray
    report: np.ndarray  # False in the ball column
    position: np.ndarray
    radius: np.ndarray  # reported (inflated) radius
    velocity: np.ndarray
    age: np.ndarray
    ghosts: list[np.ndarray]


def run_flicker(on: np.ndarray, stay: np.ndarray, turn: np.ndarray) -> np.ndarray:
    """States after each of ``len(stay)`` steps of two-state chains, vectorised over time.

    Step ``k`` maps a chain's state to ``stay[k]`` if on, else ``turn[k]``. Where the two agree
    the new state is forced to that value; otherwise the step holds (stay on, stay off) or
    toggles. So the state after step ``k`` is the value forced at the latest forcing step
    ``j <= k`` (or the initial state ``on``) flipped once per toggle in between.
    """
    steps = stay.shape[0]
    forced = stay == turn
    toggles = np.cumsum(~stay & turn, axis=0, dtype=np.int32)  # forcing steps never toggle
    index = np.arange(steps).reshape(-1, *([1] * on.ndim))
    last = np.maximum.accumulate(np.where(forced, index, -1), axis=0)
    has = last >= 0
    j = np.maximum(last, 0)
    base = np.where(has, np.take_along_axis(stay, j, axis=0), on)
    before = np.where(has, np.take_along_axis(toggles, j, axis=0), 0)
    return base ^ ((toggles - before) & 1).astype(bool)


class DetectionModel:
    """Per-episode detection state: flicker chains, track memory, last ball estimate."""

    def __init__(self, config: PerceptionConfig, dt: float) -> None:
        self.config = config
        self.dt = dt
        self._lam_ghost = config.ghost_rate * dt
        self._half_fov = config.fov / 2.0
        self._cos_half_fov = math.cos(self._half_fov)
        self._full_view = config.fov >= 2.0 * math.pi
        self._pos_noisy = config.detection_noise > 0.0 or config.detection_noise_per_m > 0.0
        self._vel_noisy = config.velocity_noise_obstacle > 0.0
        self._flicker = config.p_flicker_off > 0.0 or config.p_flicker_on < 1.0
        self._memory = config.memory + 1e-9  # s; the epsilon absorbs accumulated time rounding
        # 0-d arrays: numpy combines them with arrays faster than Python floats (same values).
        self._max_range = np.array(config.max_range)
        self._cos_fov = np.array(self._cos_half_fov)
        self._inflation = np.array(config.memory_inflation)
        self._inflating = config.memory_inflation > 0.0
        self._zero = np.array(0.0)
        self._czero = np.array(0j)
        # Estimates equal the truth (no pose error of any kind, no detection noise): positions
        # are reported bit-for-bit, not re-derived through the (identity) frame change.
        self._exact = not (
            self._pos_noisy
            or self._vel_noisy
            or config.latency_steps
            or config.sway_lateral
            or config.sway_heading
            or config.pose_noise_xy
            or config.pose_noise_theta
            or config.bias_drift_xy
            or config.bias_drift_theta
            or (
                config.relocalisation_rate
                and (config.relocalisation_jump_xy or config.relocalisation_jump_theta)
            )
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
        # Per (observer, target) last detection time and estimated position; column n_bodies
        # is the ball, whose last estimate is kept indefinitely (NaN until first seen).
        self._seen_at = np.full((n_robots, n_bodies + 1), -np.inf)
        self._last = np.zeros((n_robots, n_bodies + 1), dtype=complex)
        self._last[:, n_bodies] = np.nan + 1j * np.nan
        # Radius at the last detection; the ball column is never read (kept for one grid).
        self._last_r = np.zeros((n_robots, n_bodies + 1))
        # Observer i never sees itself (body row i); the last column is the ball.
        self._not_self = ~np.eye(n_robots, n_bodies + 1, dtype=bool)
        self._ghost_range = min(c.max_range, _GHOST_MAX_RANGE)
        # Memory horizon per column: the ball column (-inf) is never reported as an obstacle.
        self._memory_cols = np.full(n_bodies + 1, self._memory)
        self._memory_cols[n_bodies] = -np.inf
        self._occlusion = c.occlusion and n_bodies > 0
        self._k = BLOCK  # next row of the current block; BLOCK = exhausted
        # Per-step work buffers (never handed out) and their broadcast views, made once.
        self._cam = np.empty((n_robots, n_bodies + 1), dtype=complex)
        self._camc = np.empty((n_robots, n_bodies + 1), dtype=complex)
        self._dist = np.empty((n_robots, n_bodies + 1))
        self._edge = np.empty((n_robots, n_bodies + 1))
        self._make_views()

    def _make_views(self) -> None:
        self._cam_j = self._cam[:, :, None]  # target j of every (observer, j, occluder k)
        self._camc_k = self._camc[:, None, :]  # occluder k, conjugated
        self._dist_j = self._dist[:, :, None]
        self._dist_k = self._dist[:, None, :]
        self._edge_k = self._edge[:, None, :]
        self._targets_src: np.ndarray | None = None  # the targets array _observers views

    _VIEWS = ("_cam_j", "_camc_k", "_dist_j", "_dist_k", "_edge_k", "_observers", "_targets_src")

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        for name in self._VIEWS:  # views do not survive pickling: rebuilt on load
            d.pop(name, None)
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        if "_cam" in d:
            self._make_views()

    @property
    def last_radius(self) -> np.ndarray:
        """(n_r, n_b) radius of each body at its last detection."""
        return self._last_r[:, : self.n_b]

    def _draw_block(self) -> None:
        """The randomness of the next BLOCK steps, in a fixed order (deterministic per seed)."""
        c, rng = self.config, self.rng
        n_r, n_b, B = self.n_r, self.n_b, BLOCK
        u = rng.random((3, B, n_r, n_b + 1))  # flicker off/on, miss
        gate = np.empty((B, n_r, n_b + 1), dtype=bool)
        np.greater_equal(u[2, :, :, :n_b], c.p_miss, out=gate[:, :, :n_b])
        np.greater_equal(u[2, :, :, n_b], c.p_miss_ball, out=gate[:, :, n_b])
        if self._flicker:
            stay = u[0, :, :, :n_b] >= c.p_flicker_off
            turn = u[1, :, :, :n_b] < c.p_flicker_on
            self._chain: np.ndarray | None = run_flicker(self.flicker_on, stay, turn)
            chain = self._chain
            gate[:, :, :n_b] &= chain
        else:
            self._chain = None
        gate &= self._not_self
        self._gate = gate
        if self._pos_noisy or self._vel_noisy:
            z = rng.standard_normal((B, n_r, 2 * n_b + 1, 2)).view(complex)[..., 0]
            self._za = c.detection_noise * z[:, :, : n_b + 1]
            self._zb = c.detection_noise_per_m * z[:, :, : n_b + 1]
            # Velocity noise on the whole target grid (zero in the ball column, never read).
            self._zv = np.zeros((B, n_r, n_b + 1), dtype=complex)
            self._zv[:, :, :n_b] = c.velocity_noise_obstacle * z[:, :, n_b + 1 :]
        if self._lam_ghost > 0.0:
            # Poisson counts by inverting the CDF with one uniform per observer and step (exact
            # up to the tabulated tail); placements (bearing, range) pre-drawn for every ghost.
            counts = np.searchsorted(self._ghost_cdf, rng.random((B, n_r)), side="right")
            per_step = counts.sum(axis=1)
            # Arrays, and the same values as Python lists for the scalar _ghosts.
            self._ghost_counts = counts
            self._ghost_counts_list = counts.tolist()
            self._ghost_steps = per_step.tolist()
            self._ghost_start = np.concatenate(([0], np.cumsum(per_step))).tolist()
            self._ghost_u = rng.random((int(per_step.sum()), 2))
            self._ghost_u_list = self._ghost_u.tolist()
        else:
            self._ghost_steps = [0] * B
        self._k = 0

    def step(
        self,
        time: float,
        targets: np.ndarray,
        heading_conj: np.ndarray,
        est_pose: np.ndarray,
        est_heading: np.ndarray,
        radius: np.ndarray,
        shadow_r2: np.ndarray,
        active: np.ndarray | None,
        body_velocity: np.ndarray,
    ) -> StepGrid:
        """Detections of one step, as (n_r, n_b + 1) arrays over observers x targets (the ball
        is the last column); :meth:`detections` packs them as :class:`Detections`.

        :param targets: (n_b + 1,) complex true positions: robots (the observers), humans, ball.
        :param heading_conj: (n_r, 1) complex ``exp(-1j * theta)`` of the observers' true
            headings (world -> true camera frame).
        :param est_pose: (n_r, 3) the observers' pose estimates; ``est_heading``: (n_r, 1)
            complex ``exp(1j * theta_hat)`` of their headings.
        :param radius: (n_b + 1,) body radii (the ball's entry is never read).
        :param shadow_r2: (n_r, n_b + 1) squared radius of each target as an occluder, per
            observer row: :data:`NO_SHADOW` where it casts no shadow (an inactive body, the
            ball).
        :param active: (n_b,) bool, or None when every body is active.
        :param body_velocity: (n_b + 1,) complex true world-frame velocities (the ball's entry
            is never read).
        """
        if self._k >= BLOCK:
            self._draw_block()
        k = self._k
        self._k = k + 1
        n_b = self.n_b
        # Every target relative to every observer, in the observer's true camera frame (into
        # fixed buffers whose broadcast views are made once).
        if targets is not self._targets_src:
            self._targets_src = targets
            self._observers = targets[: self.n_r, None]
        cam = np.multiply(targets - self._observers, heading_conj, out=self._cam)
        dist = np.abs(cam, out=self._dist)
        seen = self._gate[k] & (dist <= self._max_range)  # gate: not self, flicker on, not missed
        if active is not None:
            seen[:, :n_b] &= active
        if not self._full_view:
            # |bearing| <= fov/2  <=>  cos(bearing) >= cos(fov/2): no angles, no wrapping.
            seen &= cam.real >= dist * self._cos_fov
        if self._occlusion:
            # Target j is in the shadow of nearer occluder k when the angle between them is
            # below asin(r_k / d_k), i.e. rel_j . rel_k > d_j * sqrt(d_k^2 - r_k^2) (observer
            # inside k: a half-plane shadow, the sqrt clamps to 0). A k without a shadow has a
            # huge edge (r^2 = NO_SHADOW), the observer itself (rel_k = 0) a zero dot product.
            np.sqrt(np.maximum(dist * dist - shadow_r2, self._zero), out=self._edge)
            np.conjugate(cam, out=self._camc)
            dot = (self._cam_j * self._camc_k).real
            dj = self._dist_j
            shadow = (dot > dj * self._edge_k) & (self._dist_k < dj)
            seen = seen > np.logical_or.reduce(shadow, axis=2)  # seen and not shadowed

        if self._exact:
            # No pose error and no detection noise: exactly the true positions and velocities.
            pos = np.broadcast_to(targets, cam.shape)
            vel = body_velocity
        else:
            # The measurement (camera frame, noisy) placed by the estimated pose:
            # p_hat = x_hat + R(theta_hat) (R(theta)^T (p - x) + noise). The noise is isotropic,
            # so drawing it in the camera frame is the same as in the world frame.
            h_est = est_heading
            meas = cam + (self._za[k] + self._zb[k] * dist) if self._pos_noisy else cam
            pos = est_pose[:, :2].view(complex) + h_est * meas
            vel = body_velocity * heading_conj
            if self._vel_noisy:
                vel = vel + self._zv[k]
            vel = vel * h_est

        # Track memory, bodies and the ball (last column) together; the updated last position
        # is also this step's reported position.
        seen_at = self._seen_at  # internal only: updated in place
        np.copyto(seen_at, time, where=seen)
        self._last = last = np.where(seen, pos, self._last)
        age = time - seen_at  # 0 where seen now, inf where never seen
        report = age <= self._memory_cols  # fresh or remembered (memory + 1e-9 > 0); not ball
        if self._inflating:
            # The reported radius is a new array: the last radii are updated in place.
            np.copyto(self._last_r, radius, where=seen)
            last_r = self._last_r + self._inflation * age
        else:  # reported as they are: a new array
            self._last_r = last_r = np.where(seen, radius, self._last_r)
        if self._chain is not None:
            self.flicker_on = self._chain[k]
        ghosts = self._ghosts(k, est_pose) if self._ghost_steps[k] else []
        velocity = np.where(seen, vel, self._czero)
        self._out = out = StepGrid(seen, report, last, last_r, velocity, age, ghosts)
        return out

    def detections(self) -> Detections:
        """The last :meth:`step` as :class:`Detections` (views of its grid)."""
        g, n_b = self._out, self.n_b
        return Detections(
            report=g.report[:, :n_b],
            fresh=g.seen[:, :n_b],
            position=g.position[:, :n_b],
            radius=g.radius[:, :n_b],
            velocity=g.velocity[:, :n_b],
            ghosts=g.ghosts,
            ball=np.ascontiguousarray(g.position[:, n_b]).view(float).reshape(-1, 2),
            ball_visible=g.seen[:, n_b],
            ball_age=g.age[:, n_b],  # 0 when seen now, inf if never
        )

    def _ghosts(self, k: int, est_pose: np.ndarray) -> list[np.ndarray]:
        """Per observer the (g, 3) ghost rows of step ``k`` (called only when there are any).

        Scalar Python (a step has a ghost or two): ``math.cos``/``math.sin`` return what
        ``np.cos``/``np.sin`` do, the rest is the same arithmetic in the same order."""
        counts = self._ghost_counts_list[k]
        j = self._ghost_start[k]
        u = self._ghost_u_list
        half_fov, span = self._half_fov, max(0.0, self._ghost_range - _GHOST_MIN_RANGE)
        radius = self.config.ghost_radius
        cos, sin = math.cos, math.sin
        out = []
        for i, count in enumerate(counts):
            if not count:
                out.append(np.empty((0, 3)))
                continue
            x, y, th = est_pose[i].tolist()
            rows = []
            for u_bearing, u_range in u[j : j + count]:
                bearing = (2.0 * u_bearing - 1.0) * half_fov
                rng_ = _GHOST_MIN_RANGE + u_range * span
                # Placed in the true FOV, then expressed in the estimated world frame like any
                # detection: angle = true heading + heading error + bearing.
                ang = th + bearing
                rows.append((x + rng_ * cos(ang), y + rng_ * sin(ang), radius))
            j += count
            out.append(np.array(rows))
        return out
