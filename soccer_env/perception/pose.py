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
"""

from __future__ import annotations

import math

import numpy as np

from soccer_env.perception.config import PerceptionConfig


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap to [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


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
        self._noisy = bool(
            np.any(self._bias_step)
            or np.any(self._white)
            or (self._p_jump > 0 and np.any(self._jump))
        )

    def reset(self, n_robots: int, rng: np.random.Generator) -> None:
        self.rng = rng
        self.n = n_robots
        self.phase = rng.uniform(0.0, 2.0 * np.pi, n_robots)
        self.bias = np.zeros((n_robots, 3))
        self.jumps = 0  # relocalisation events so far (diagnostic)
        k = self.config.latency_steps
        self._pose_hist = np.zeros((k + 1, n_robots, 3))
        self._vel_hist = np.zeros((k + 1, n_robots, 3))
        self._head = 0
        self._primed = False

    def step(self, time: float, pose: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray, ...]:
        """Advance one control step; returns (estimated pose, estimated velocity, current error).

        The returned error is the undelayed one added at this step (diagnostics and tests)."""
        n = self.n
        c = self.config
        err = np.zeros((n, 3))
        if c.sway_lateral or c.sway_heading:
            arg = self._omega_gait * time + self.phase
            lat = c.sway_lateral * np.sin(arg)
            th = pose[:, 2]
            err[:, 0] = -np.sin(th) * lat
            err[:, 1] = np.cos(th) * lat
            err[:, 2] = c.sway_heading * np.cos(arg)
        vel = velocity.astype(float, copy=True)
        if self._noisy or self._vel_noisy:
            z = self.rng.standard_normal((4, n, 3))
            if self._noisy:
                self.bias *= self._decay
                self.bias += self._bias_step * z[0]
                if self._p_jump > 0.0:
                    jump = self.rng.random(n) < self._p_jump
                    if jump.any():
                        self.jumps += int(jump.sum())
                        self.bias[jump] += self._jump * z[1][jump]
                err += self.bias + self._white * z[2]
            if self._vel_noisy:
                vel += self._vel_noise * z[3]
        est = pose + err
        est[:, 2] = wrap_angle(est[:, 2])
        if self.config.latency_steps == 0:
            return est, vel, err
        if not self._primed:
            # Before the first k steps exist, the robot believes its first estimate.
            self._pose_hist[:] = est
            self._vel_hist[:] = vel
            self._primed = True
        m = self._pose_hist.shape[0]
        self._pose_hist[self._head] = est
        self._vel_hist[self._head] = vel
        self._head = (self._head + 1) % m
        # After the write, the slot at head is the oldest: exactly k steps old.
        return self._pose_hist[self._head].copy(), self._vel_hist[self._head].copy(), err
