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


def min_clearance(x0: np.ndarray, u: np.ndarray, dt: float, keep_out: np.ndarray) -> float:
    """Smallest ``|p_k - o_j| - R_j`` over the samples ``k = 1..N`` of the rollout of ``u`` from
    ``x0`` and the circles ``keep_out`` ``(k, 3)`` [m] (inf without circles)."""
    if keep_out.shape[0] == 0:
        return float("inf")
    p = rollout(x0, u, dt)[1:, :2]
    d = np.hypot(p[:, None, 0] - keep_out[None, :, 0], p[:, None, 1] - keep_out[None, :, 1])
    return float((d - keep_out[None, :, 2]).min())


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
