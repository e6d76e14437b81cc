"""Discrete humanoid kinematics of section III-A: ``X_{k+1} = f_d(X_k, u_k)``.

State ``X = (x, y, theta)`` in the world frame (m, m, rad); input ``u = (vx, vy, omega)`` in the
body frame (m/s, m/s, rad/s)::

    X_{k+1} = X_k + R(theta_k) @ u_k * dt,   R(theta) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]

Every function is vectorised over leading dimensions, so a whole horizon is one call.
"""

from __future__ import annotations

import numpy as np

from planners.geometry import wrap_angle

__all__ = ["jacobian_entries", "jacobians", "rollout", "step", "wrap_angle"]


def step(x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """``f_d(X, u)``: one step of the model. ``x``, ``u`` of shape (..., 3); returns (..., 3).

    The heading is not wrapped, so that a predicted trajectory stays continuous.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    c, s = np.cos(x[..., 2]), np.sin(x[..., 2])
    out = np.empty(np.broadcast_shapes(x.shape, u.shape))
    out[..., 0] = x[..., 0] + (c * u[..., 0] - s * u[..., 1]) * dt
    out[..., 1] = x[..., 1] + (s * u[..., 0] + c * u[..., 1]) * dt
    out[..., 2] = x[..., 2] + u[..., 2] * dt
    return out


def jacobians(x: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Analytic ``A = df_d/dX`` and ``B = df_d/du`` at ``(x, u)``; each of shape (..., 3, 3).

    ``A = I + dt * [[0, 0, -s vx - c vy], [0, 0, c vx - s vy], [0, 0, 0]]`` and ``B = R(theta) dt``.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    shape = np.broadcast_shapes(x.shape, u.shape)[:-1]
    c, s = np.cos(x[..., 2]), np.sin(x[..., 2])
    vx, vy = u[..., 0], u[..., 1]
    a = np.zeros((*shape, 3, 3))
    a[..., 0, 0] = a[..., 1, 1] = a[..., 2, 2] = 1.0
    a[..., 0, 2] = (-s * vx - c * vy) * dt
    a[..., 1, 2] = (c * vx - s * vy) * dt
    b = np.zeros((*shape, 3, 3))
    b[..., 0, 0] = c * dt
    b[..., 0, 1] = -s * dt
    b[..., 1, 0] = s * dt
    b[..., 1, 1] = c * dt
    b[..., 2, 2] = dt
    return a, b


def jacobian_entries(
    x: np.ndarray, u: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The entries of :func:`jacobians` that vary, for the MPC hot path (no 3x3 arrays built).

    ``x``, ``u`` of shape (N, 3); returns ``A[:, 0, 2]``, ``A[:, 1, 2]`` (N,) and the five
    non-zero entries of ``B`` in the order (0,0), (0,1), (1,0), (1,1), (2,2) as (N, 5). The rest
    of ``A`` is the identity.
    """
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    vx, vy = u[:, 0], u[:, 1]
    b5 = np.empty((x.shape[0], 5))
    b5[:, 0] = b5[:, 3] = c * dt
    b5[:, 1] = -s * dt
    b5[:, 2] = s * dt
    b5[:, 4] = dt
    return (-s * vx - c * vy) * dt, (c * vx - s * vy) * dt, b5


def rollout(x0: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """States ``X_0..X_N`` (N+1, 3) from ``x0`` (3,) under inputs ``u`` (N, 3).

    Closed form, no Python loop: the heading is a cumulative sum, and positions integrate the
    world-frame velocity evaluated at the heading at the start of each step. Positions are
    handled as complex numbers ``x + iy``, the rotation ``R(theta)`` as ``exp(i theta)``: the
    same arithmetic in fewer (small, overhead-bound) array operations.
    """
    x0 = np.asarray(x0, dtype=float)
    u = np.asarray(u, dtype=float)
    n = u.shape[0]
    out = np.empty((n + 1, 3))
    out[0] = x0
    theta = out[:, 2]
    np.cumsum(u[:, 2], out=theta[1:])
    theta[1:] *= dt
    theta[1:] += x0[2]
    vel = u[:, 0] + 1j * u[:, 1]
    vel *= np.exp(1j * theta[:-1])
    pos = np.cumsum(vel)
    pos *= dt
    out[1:, 0] = pos.real
    out[1:, 1] = pos.imag
    out[1:, 0] += x0[0]
    out[1:, 1] += x0[1]
    return out
