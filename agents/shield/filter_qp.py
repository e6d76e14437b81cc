"""The shield's QP: the LMPC's constraint set with a command-deviation cost.

The constraints are exactly those of :class:`planners.mpc.LinearMPC` (the same
:class:`~planners.mpc.qp_layout.QPLayout` pattern, dynamics linearised about a nominal, tangent
planes of the keep-out circles at the nominal's samples, one slack per circle), so the shield and
the cf-MPC cannot drift apart. Only the cost differs::

    min  sum_{k=0..N-1} w_k (u_k - u_p)' W (u_k - u_p) + rho sum_j delta_j^2

with ``w_0`` = ``first_weight`` and ``w_k`` = ``recovery_weight`` after it, ``u_p`` the proposal,
``W`` = ``diag(axis_weight)``; and the input bounds are per step (the speed box intersected with
what the acceleration limits reach from the current velocity, see :func:`reachable_bounds`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from agents.shield.backup import tangent_points
from planners.models import rollout
from planners.mpc import LinearMPC, MPCConfig, MPCSolution

__all__ = ["FilterQP", "reachable_bounds"]


def reachable_bounds(
    v_now: np.ndarray,
    u_min: np.ndarray,
    u_max: np.ndarray,
    a_max: np.ndarray,
    dt: float,
    horizon: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-step input bounds ``(N, 3)``: ``|u_k - v_now| <= (k + 1/2) a_max dt`` inside
    ``[u_min, u_max]``.

    ``u_k`` is the velocity over step k; the robot ramps toward a command at ``a_max``, so over
    step k its mean velocity can differ from ``v_now`` by at most ``(k + 1/2) a_max dt`` (with
    ``k + 1`` the model would let the robot reach ``u_0`` at once and brake later than it can).
    A box around the current velocity, not a rate row per step: it keeps the QP on the LMPC's
    fixed pattern. For what safety needs (how fast the robot can brake or start a swerve) it is
    exact; it is looser than a rate limit only for a sequence that reverses within the horizon.
    """
    reach = (np.arange(horizon)[:, None] + 0.5) * (a_max * dt)
    lo = np.maximum(u_min, np.minimum(v_now - reach, u_max))
    hi = np.minimum(u_max, np.maximum(v_now + reach, u_min))
    return lo, hi


class FilterQP(LinearMPC):
    """:class:`LinearMPC` whose cost is the deviation from a proposed command.

    :param mpc_config: horizon, dt, speed box, slack weight ``rho``, slots and OSQP settings
        (its ``Q`` and ``R`` are unused).
    :param step_weights: ``w_k`` (N,), each >= 0, ``w_0`` > 0.
    :param axis_weight: diagonal of ``W`` (3,), each > 0.
    """

    def __init__(
        self, mpc_config: MPCConfig, step_weights: np.ndarray, axis_weight: np.ndarray
    ) -> None:
        n = mpc_config.horizon
        w = np.asarray(step_weights, dtype=float)
        if w.shape != (n,) or np.any(w < 0) or not w[0] > 0:
            raise ValueError(f"step_weights must be (horizon,) >= 0 with w_0 > 0, got {w!r}")
        aw = np.asarray(axis_weight, dtype=float)
        if aw.shape != (3,) or not np.all(aw > 0):
            raise ValueError(f"axis_weight must be 3 numbers > 0, got {aw!r}")
        self._wu = (w[:, None] * aw[None, :]).ravel()  # diagonal of the u block of P / 2
        self._proposal = np.zeros(3 * n)
        # Q = 0: no state tracking; R only keeps MPCConfig's checks happy (P is replaced below).
        super().__init__(dataclasses.replace(mpc_config, Q=(0.0, 0.0, 0.0), R=tuple(aw)))

    def _setup_solver(self) -> None:
        # P = 2 blkdiag(0 (states), w_k W (inputs), rho I (slacks)); set once, before OSQP's
        # set-up in the base class (which takes the layout's upper triangle).
        lay, n = self._lay, self.config.horizon
        diag = np.concatenate(
            (np.zeros(3 * n), 2.0 * self._wu, np.full(lay.max_obstacles, 2.0 * self.config.rho))
        )
        lay.p_triu = sp.diags(diag, format="csc")
        super()._setup_solver()

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        # The shield re-solves every control tick (0.05 s), a fraction of its step dt: the last
        # solution unshifted is the closer start.
        return z

    def _set_cost(self, xr: np.ndarray) -> float:
        lay = self._lay
        self._q[: lay.iu] = 0.0
        self._q[lay.iu : lay.id] = -2.0 * self._wu * self._proposal
        return 0.0

    def filter(
        self,
        x0: np.ndarray,
        proposal: np.ndarray,
        nominal: np.ndarray,
        obstacles: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        velocities: np.ndarray | None = None,
    ) -> MPCSolution:
        """The command sequence nearest ``proposal`` (3,) that keeps clear of ``obstacles``
        ``(k, 3)`` rows ``(x, y, R_j)``, linearised about the inputs ``nominal`` (N, 3) from
        ``x0`` (3,), tangent planes facing ``x0`` (:func:`~agents.shield.backup.tangent_points`);
        per-step input bounds ``lower``, ``upper`` (N, 3) within the config's box; moving
        circles with ``velocities`` (k, 2) [m/s] (``MPCConfig.velocity_horizon`` applies).

        Never raises for finite arguments of the right shapes; a solver failure gives status
        FAILED (the caller chooses its own fallback).
        """
        n, lay = self.config.horizon, self._lay
        self._proposal[:] = np.tile(np.asarray(proposal, dtype=float), n)
        self._l[lay.r_ub : lay.r_sb] = np.asarray(lower, dtype=float).ravel()
        self._u[lay.r_ub : lay.r_sb] = np.asarray(upper, dtype=float).ravel()
        x0 = np.asarray(x0, dtype=float)
        x_ref = tangent_points(x0, rollout(x0, nominal, self.config.dt))
        if velocities is None:
            return self.solve(x0, x_ref, nominal, obstacles)
        return self.solve(x0, x_ref, nominal, obstacles, velocities)
