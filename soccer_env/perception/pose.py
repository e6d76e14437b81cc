"""Self-localisation error of bipedal robots, vectorised over robots.

The estimate of robot ``i`` at control step ``n`` is ``truth[n-k] + err[n-k]`` with ``k`` the
latency and::

    err = sway(t) + bias(t) + white
    sway(t): lateral offset a_lat * sin(2 pi f t + phi_i) along the robot's left axis and heading
             offset a_th * cos(2 pi f t + phi_i); phi_i is a random phase per robot (gait phase).
    bias(t): Ornstein-Uhlenbeck per component (time constant tau, diffusion sigma), discretised
             exactly, so its stationary std is sigma * sqrt(tau / 2); it starts at zero.
    jumps:   Poisson(rate * dt) relocalisation events add N(0, jump^2) to the bias, so a jump
             persists and then decays with the bias, as when a localiser snaps to a new mode.

The velocity estimate is the equally delayed true velocity plus white noise (an odometry/IMU-like
signal); it deliberately does not differentiate the swaying estimate, which would give ~0.4 m/s
of gait-frequency ripple and no information a controller could use.

Implementation: nothing but the sway depends on the true state, so the bias, jumps and white
noise are generated :data:`BLOCK` steps at a time (the OU recursion as one matrix product) and
consumed one row per step; a step is then a handful of numpy calls.
"""

from __future__ import annotations

import cmath
import math
from collections import deque

import numpy as np

from soccer_env.perception.config import PerceptionConfig

BLOCK = 128  # control steps of pose noise generated at once
_PI = math.pi
_TWO_PI = 2.0 * math.pi


class PoseEstimator:
    """Per-episode state of every robot's pose-estimate error."""

    def __init__(self, config: PerceptionConfig, dt: float) -> None:
        self.config = config
        self.dt = dt
        c = config
        decay = math.exp(-dt / c.bias_time_constant)
        self._decay = decay
        # Exact OU step: std of the innovation over one dt.
        scale = math.sqrt(max(0.0, (1.0 - decay**2) * c.bias_time_constant / 2.0))
        self._bias_step = np.array([c.bias_drift_xy, c.bias_drift_xy, c.bias_drift_theta]) * scale
        self._white = np.array([c.pose_noise_xy, c.pose_noise_xy, c.pose_noise_theta])
        self._jump = np.array(
            [c.relocalisation_jump_xy, c.relocalisation_jump_xy, c.relocalisation_jump_theta]
        )
        self._p_jump = -math.expm1(-c.relocalisation_rate * dt)
        self._vel_noise = np.array([c.velocity_noise, c.velocity_noise, c.velocity_noise_omega])
        self._vel_noisy = bool(np.any(self._vel_noise))
        self._omega_gait = 2.0 * math.pi * c.step_frequency
        self._sway = bool(c.sway_lateral or c.sway_heading)
        self._noisy = bool(
            np.any(self._bias_step)
            or np.any(self._white)
            or (self._p_jump > 0 and np.any(self._jump))
        )
        # OU over one block as a matrix: bias[k] = decay^(k+1) bias[-1] + sum_j decay^(k-j) in[j]
        # (lower triangular; decay^(k-j) with k - j >= 0 never overflows).
        lag = np.arange(BLOCK)[:, None] - np.arange(BLOCK)[None, :]
        self._ou = np.where(lag >= 0, decay ** np.maximum(lag, 0), 0.0)
        self._ou_carry = decay ** np.arange(1, BLOCK + 1)

    def reset(self, n_robots: int, rng: np.random.Generator) -> None:
        self.rng = rng
        self.n = n_robots
        self.phase = rng.uniform(0.0, 2.0 * np.pi, n_robots)
        # Sway as complex amplitudes: lateral = Im(a_lat e^{i(wt + phi)}), heading = Re(...).
        e_phase = np.exp(1j * self.phase)
        self._sway_lat = self.config.sway_lateral * e_phase
        self._sway_th = self.config.sway_heading * e_phase
        # Both amplitudes in one array: one product with the gait phasor per step.
        self._sway_amp = np.concatenate([self._sway_th, self._sway_lat])
        self.bias = np.zeros((n_robots, 3))
        self._jumps_before = 0  # relocalisation events in earlier blocks
        self._jump_cum = np.zeros(BLOCK, dtype=np.int64)  # cumulative events in this block
        self._k = BLOCK  # next row of the current block; BLOCK = exhausted
        # The last latency_steps estimates, oldest first.
        lat = self.config.latency_steps
        self._hist: deque[tuple[np.ndarray, np.ndarray, np.ndarray]] = deque(maxlen=max(lat, 1))
        self._last: tuple[int, np.ndarray | None, np.ndarray | None] = (0, None, None)
        self._err = np.zeros((BLOCK, n_robots, 3))

    @property
    def jumps(self) -> int:
        """Relocalisation events so far (diagnostic)."""
        k = self._k
        return self._jumps_before + (int(self._jump_cum[k - 1]) if k else 0)

    def _draw_block(self) -> None:
        """The next BLOCK steps of pose error (bias + white) and velocity noise."""
        n, rng = self.n, self.rng
        self._jumps_before += int(self._jump_cum[-1])
        z = rng.standard_normal((4, BLOCK, n, 3))
        if self._noisy:
            innov = self._bias_step * z[0]
            if self._p_jump > 0.0:
                jump = rng.random((BLOCK, n)) < self._p_jump
                innov += jump[:, :, None] * (self._jump * z[1])
                self._jump_cum = np.cumsum(jump.sum(axis=1))
            else:
                self._jump_cum = np.zeros(BLOCK, dtype=np.int64)
            bias = (self._ou @ innov.reshape(BLOCK, 3 * n)).reshape(BLOCK, n, 3)
            bias += self._ou_carry[:, None, None] * self.bias
            self.bias = bias[-1].copy()
            self._err = bias + self._white * z[2]
        else:
            self._jump_cum = np.zeros(BLOCK, dtype=np.int64)
            self._err = np.zeros((BLOCK, n, 3))
        self._vnoise = self._vel_noise * z[3] if self._vel_noisy else None
        self._k = 0

    def step(
        self, time: float, pose: np.ndarray, velocity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance one control step; returns the estimated pose and velocity, ``exp(1j * theta)``
        of the true headings and ``exp(1j * theta_hat)`` of the returned estimate's headings.

        The returned arrays are new every step (never written afterwards). :meth:`last_error`
        gives the undelayed error added at this step (diagnostics and tests)."""
        if self._k >= BLOCK:
            self._draw_block()
        k = self._k
        self._k = k + 1
        est = pose + self._err[k]
        theta = est[:, 2].tolist()
        n = self.n
        if self._sway:
            g = cmath.exp(1j * (self._omega_gait * time))
            sway = self._sway_amp * g
            sway_th = sway[:n].real  # heading offset
            theta = [t + d for t, d in zip(theta, sway_th.tolist(), strict=True)]
        # wrap_angle on a few Python floats: the same operations, without numpy's call overhead.
        wrapped = []
        for t in theta:
            w = (t + _PI) % _TWO_PI - _PI
            wrapped.append(_PI if w == -_PI else w)
        # The true and the new estimated headings as unit complex numbers, in one call.
        rot = np.exp(1j * np.array(pose[:, 2].tolist() + wrapped))
        heading, rot_est = rot[:n], rot[n:]
        if self._sway:
            # Lateral offset along the robot's left axis i * e^{i theta}.
            sway_xy = heading * (1j * sway[n:].imag)
            est[:, :2].view(complex)[:, 0] += sway_xy  # x += Re, y += Im
            self._last = (k, sway_xy, sway_th)
        else:
            self._last = (k, None, None)
        est[:, 2] = wrapped
        vnoise = self._vnoise  # not None exactly when self._vel_noisy (see _draw_block)
        vel = velocity + vnoise[k] if vnoise is not None else velocity.astype(float)
        lat = self.config.latency_steps
        if lat == 0:
            return est, vel, heading, rot_est
        hist = self._hist
        if not hist:
            # Before the first k steps exist, the robot believes its first estimate (copies:
            # every array is handed out once, so returned estimates never share memory).
            hist.extend([(est.copy(), vel.copy(), rot_est.copy()) for _ in range(lat)])
        old_est, old_vel, old_rot = hist.popleft()  # exactly k steps old
        hist.append((est, vel, rot_est))
        return old_est, old_vel, heading, old_rot

    def last_error(self) -> np.ndarray:
        """The undelayed (n, 3) error (sway + bias + white) added at the last step."""
        k, sway_xy, sway_th = self._last
        err = self._err[k].copy()
        if sway_xy is not None:
            err[:, 0] += sway_xy.real
            err[:, 1] += sway_xy.imag
            err[:, 2] += sway_th
        return err
