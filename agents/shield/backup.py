"""Backup sequences and their clearance: what the shield checks before it solves a QP.

A proposal is safe when, applied for one filter step and followed by the hardest braking the
acceleration limits allow, or held for the whole horizon, it keeps every sample clear of every
keep-out circle: a stop from there exists, so the filter need not act (the backup trajectory of
Wabersich & Zeilinger's predictive safety filter, here a fixed braking manoeuvre).
"""

from __future__ import annotations

import numpy as np

from planners.models import rollout


def braking(u0: np.ndarray, a_max: np.ndarray, dt: float, horizon: int) -> np.ndarray:
    """Inputs ``(N, 3)``: ``u0`` first, then each axis toward 0 by ``a_max * dt`` per step."""
    k = np.arange(horizon)[:, None] * (a_max * dt)
    return np.sign(u0) * np.maximum(np.abs(u0) - k, 0.0)


def min_clearance(
    x0: np.ndarray,
    u: np.ndarray,
    dt: float,
    keep_out: np.ndarray,
    velocities: np.ndarray | None = None,
    velocity_horizon: float = 0.0,
) -> float:
    """Smallest ``|p_k - o_j(t_k)| - R_j`` over the samples ``k = 1..N`` of the rollout of ``u``
    from ``x0`` and the circles ``keep_out`` ``(k, 3)`` [m] (inf without circles). With
    ``velocities`` ``(k, 2)`` [m/s] circle j's centre at ``t_k = k dt`` is
    ``o_j + v_j min(t_k, velocity_horizon)`` (as the QP's moving rows)."""
    if keep_out.shape[0] == 0:
        return float("inf")
    p = rollout(x0, u, dt)[1:, :2]
    cx = np.broadcast_to(keep_out[None, :, 0], (p.shape[0], keep_out.shape[0]))
    cy = np.broadcast_to(keep_out[None, :, 1], (p.shape[0], keep_out.shape[0]))
    if velocities is not None and velocity_horizon > 0.0:
        t = np.minimum(dt * np.arange(1, p.shape[0] + 1), velocity_horizon)[:, None]
        cx = cx + t * velocities[None, :, 0]
        cy = cy + t * velocities[None, :, 1]
    d = np.hypot(p[:, None, 0] - cx, p[:, None, 1] - cy)
    return float((d - keep_out[None, :, 2]).min())


def escape(
    x0: np.ndarray,
    u: np.ndarray,
    keep_out: np.ndarray,
    band: float,
    push: float,
    u_min: np.ndarray,
    u_max: np.ndarray,
) -> np.ndarray:
    """The body-frame command ``u`` (3,) with its velocity's components into every circle whose
    clearance from ``x0`` is below ``band`` [m] removed, plus a push of ``push`` [1/s] x the
    depth out of each circle the robot is inside (a projection onto the local safe half-planes,
    two sweeps); the turn rate is kept. The shield's fallback when the QP fails: a robot that
    has slipped inside a circle (estimate noise) steps out instead of stopping where it is."""
    c, s = np.cos(x0[2]), np.sin(x0[2])
    v = np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])
    d = np.hypot(x0[0] - keep_out[:, 0], x0[1] - keep_out[:, 1])
    gap = d - keep_out[:, 2]
    near = (gap < band) & (d > 1e-9)
    n = (x0[None, :2] - keep_out[near, :2]) / d[near, None]
    for _ in range(2):
        for nj in n:
            v -= min(0.0, float(v @ nj)) * nj
    v += push * (np.maximum(-gap[near], 0.0)[:, None] * n).sum(axis=0)
    out = np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], u[2]])
    return np.clip(out, u_min, u_max)


def tangent_points(x0: np.ndarray, x_nominal: np.ndarray) -> np.ndarray:
    """The reference the QP linearises about: the nominal's headings, the robot's position.

    The LMPC puts the tangent plane of circle ``j`` at step ``k`` where the reference sample
    ``k`` points from the circle's centre. A proposal's samples can lie inside or beyond a circle
    (that is why the filter runs), and a plane taken beyond the centre would demand the far
    side. Taken from the robot's position, every step gets the plane facing the robot: the
    classic separating half-plane, conservative and never asking to pass through. Positions of
    the reference do not enter the linearised dynamics (only headings and inputs do).
    """
    out = np.array(x_nominal, dtype=float)
    out[:, :2] = x0[:2]
    return out
