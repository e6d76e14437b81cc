"""The humanoid motion model (paper section III-A) with speed and acceleration limits.

The paper's discrete model is ``p_{k+1} = p_k + R(theta_k) [vx, vy, omega]^T dt`` with a body-frame
velocity command ``u = (vx, vy, omega)`` bounded by ``u_min <= u <= u_max`` (its Eq. 2). A real
humanoid cannot change its walking velocity instantly, so the simulator also rate-limits the
body-frame velocity toward the command (``|dv/dt| <= a_max`` per axis). Everything here is plain
numpy, vectorised over robots and testable without pymunk or the env.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from soccer_env.config import RobotConfig
from soccer_env.geometry import wrap_angle


@dataclass(frozen=True)
class MotionLimits:
    """Body-frame speed and acceleration bounds as arrays over (vx, vy, omega)."""

    v_min: np.ndarray  # (3,) m/s, m/s, rad/s
    v_max: np.ndarray  # (3,)
    a_max: np.ndarray  # (3,) m/s^2, m/s^2, rad/s^2

    @classmethod
    def from_config(cls, cfg: RobotConfig) -> MotionLimits:
        return cls(
            v_min=np.array([cfg.vx_min, -cfg.vy_max, -cfg.omega_max]),
            v_max=np.array([cfg.vx_max, cfg.vy_max, cfg.omega_max]),
            a_max=np.array([cfg.ax_max, cfg.ay_max, cfg.alpha_max]),
        )


def clip_command(command: np.ndarray, limits: MotionLimits) -> np.ndarray:
    """Body-frame command(s) ``(..., 3)`` clipped to the speed limits (Eq. 2)."""
    return np.clip(command, limits.v_min, limits.v_max)


def limit_acceleration(
    velocity: np.ndarray, command: np.ndarray, limits: MotionLimits, dt: float
) -> np.ndarray:
    """The body-frame velocity after ``dt`` moving from ``velocity`` toward ``command``
    (both ``(..., 3)``), each axis changing by at most ``a_max * dt``; the result also respects
    the speed limits."""
    target = np.clip(command, limits.v_min, limits.v_max)
    step = limits.a_max * dt
    return velocity + np.clip(target - velocity, -step, step)


def body_to_world(theta: np.ndarray, v_body: np.ndarray) -> np.ndarray:
    """World-frame ``(vx, vy, omega)`` from body-frame ones; ``theta`` ``(n,)``, ``v_body``
    ``(n, 3)``."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty_like(v_body)
    out[:, 0] = c * v_body[:, 0] - s * v_body[:, 1]
    out[:, 1] = s * v_body[:, 0] + c * v_body[:, 1]
    out[:, 2] = v_body[:, 2]
    return out


def world_to_body(theta: np.ndarray, v_world: np.ndarray) -> np.ndarray:
    """Inverse of :func:`body_to_world`."""
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty_like(v_world)
    out[:, 0] = c * v_world[:, 0] + s * v_world[:, 1]
    out[:, 1] = -s * v_world[:, 0] + c * v_world[:, 1]
    out[:, 2] = v_world[:, 2]
    return out


class KinematicRobots:
    """Free-space integration of the model for ``n`` robots, without collisions: the reference the
    pymunk world follows between contacts, and a unit-testable oracle.

    :param pose: ``(n, 3)`` initial poses ``(x, y, theta)``.
    """

    def __init__(self, pose: np.ndarray, limits: MotionLimits) -> None:
        self.pose = np.array(pose, dtype=float).reshape(-1, 3)
        self.v_body = np.zeros_like(self.pose)
        self.limits = limits

    def step(self, command: np.ndarray, dt: float) -> np.ndarray:
        """Advance by ``dt`` under body-frame ``command`` ``(n, 3)``; returns the new poses."""
        self.v_body = limit_acceleration(self.v_body, command, self.limits, dt)
        v_world = body_to_world(self.pose[:, 2], self.v_body)
        self.pose = self.pose + v_world * dt
        self.pose[:, 2] = wrap_angle(self.pose[:, 2])
        return self.pose
