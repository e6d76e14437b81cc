"""Linear cf-MPC (section III-C): one QP on OSQP per tick."""

from __future__ import annotations

import time

import numpy as np

from planners.models import jacobian_entries
from planners.mpc.base import CfMPCBase
from planners.mpc.config import MPCSolution, MPCStatus

_DEGENERATE = 1e-9  # m: a reference point this close to an obstacle centre gives no tangent


class LinearMPC(CfMPCBase):
    """LMPC of section III-C: dynamics linearised about the reference, tangent-plane constraints.

    Problem solved (decision variables ``X_1..X_N``, ``u_0..u_{N-1}``, ``delta_1..delta_k``)::

        min  sum_{i=1..N} (X_i - X_r,i)' Q (X_i - X_r,i) + sum_{i=0..N-1} u_i' R u_i
             + rho sum_j delta_j^2
        s.t. X_{k+1} = f_d(X_r,k, u_r,k) + A_k (X_k - X_r,k) + B_k (u_k - u_r,k),  k = 0..N-1
             [x_k - x_j, y_k - y_j] . V_kj >= |V_kj| (R_j - delta_j),  k = 1..N, every j
             delta_j >= 0,  u_min <= u_k <= u_max

    with ``A_k``, ``B_k`` the Jacobians of ``f_d`` at ``(X_r,k, u_r,k)`` and
    ``V_kj = (x_r,k - x_j, y_r,k - y_j)``. With ``velocities`` (moving circles, see
    :meth:`CfMPCBase.solve`) the centre of row (k, j) is ``(x_j, y_j) + v_j k dt``.

    Notes on fidelity to the paper:

    * The paper prints the dynamics as ``X_{k+1} = X_k + A_k(X_k - X_r,k) + B_k(u_k - u_r,k)``.
      Since ``A_k = I + O(dt)`` that counts ``X_k`` twice and is not a linearisation of ``f_d``;
      the first-order Taylor expansion about ``(X_r,k, u_r,k)`` is the one above, which for a
      dynamically consistent reference reads ``X_r,k+1 + A_k(...) + B_k(...)``. We implement it.
    * The cost penalises ``u`` itself, not ``u - u_r``, exactly as eq. (1) is written, so the
      tracker trades some lag for smaller speeds; tune ``R`` small relative to ``Q``.
    * The collision row is divided by ``|V_kj|`` (same feasible set, better scaled). When the
      reference point is on an obstacle centre, ``V_kj = 0`` and the paper's row reads
      ``0 >= 0``; the row is then switched off.
    * The slack ``delta_j`` is in metres here (in m^2 for the NMPC).
    * Heading errors: see :func:`planners.mpc.base.unwrap_reference`.
    * ``X_0`` enters only through ``A_0 (X_0 - X_r,0)``: the model is accurate near the reference,
      so sample the reference from the robot's current pose (as DAVG + trajectory do).

    Limitations (of the formulation, kept as the paper states it): collision rows hold at the
    sample instants ``k = 1..N`` only, so the chord between two samples can cut into a circle
    (a few cm at 0.8 m/s, dt = 0.25 s): pad ``R_j``. The tangent planes come from the reference
    point, so a reference running through an obstacle's centre gives planes across the path and
    no sideways push: the plan slows or uses the slack instead of going round. The paper relies
    on the DAVG reference being collision-free; the NMPC does not share this (except in the
    exactly symmetric case, a saddle point).
    """

    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        cfg, lay = self.config, self._lay
        n = cfg.horizon
        slots, idx = self._slots(x0, obs)
        used = idx.size
        self._set_cost(xr)

        a02, a12, b5 = jacobian_entries(xr[:n], ur, cfg.dt)
        # c_k = f_d(Xr_k, ur_k) - A_k Xr_k - B_k ur_k simplifies to -(A_k - I) Xr_k because
        # f_d(X, u) = X + B(theta) u; the X_0 term of row 0 moves to the right-hand side.
        rhs = np.zeros((n, 3))
        rhs[:, 0] = -a02 * xr[:n, 2]
        rhs[:, 1] = -a12 * xr[:n, 2]
        rhs[0, :] += x0  # A_0 x0 = x0 + (A_0 - I) x0
        rhs[0, 0] += a02[0] * x0[2]
        rhs[0, 1] += a12[0] * x0[2]
        self._l[: 3 * n] = rhs.ravel()
        self._u[: 3 * n] = self._l[: 3 * n]

        moving = self._slot_centres  # (N, M, 2) per-step centres of moving circles, or None
        centres = slots[None, :, :2] if moving is None else moving
        v = xr[1:, None, :2] - centres  # (N, M, 2)
        norm = np.hypot(v[..., 0], v[..., 1])
        on = norm > _DEGENERATE
        on[:, used:] = False
        nrm = np.where(on[..., None], v / np.where(on, norm, 1.0)[..., None], 0.0)
        if moving is None:
            lo = slots[None, :, 2] + np.einsum("kmi,mi->km", nrm, slots[:, :2])
        else:
            lo = slots[None, :, 2] + np.einsum("kmi,kmi->km", nrm, moving)
        self._l[lay.r_obs : lay.r_ub] = np.where(on, lo, -np.inf).ravel()
        lay.fill_a(self._a_data, a02[1:], a12[1:], b5, nrm[..., 0], nrm[..., 1], on * 1.0)

        self._qp_update(self._q, self._l, self._u, ax=self._a_data)
        if cfg.warm_start and self._prev_z is not None:
            self._qp.warm_start(self._shifted(self._prev_z))
        z, iters, _, inaccurate = self._qp_solve()
        if z is None:
            return self._fallback(x0, xr, obs.shape[0], iters, t0)

        u = np.clip(z[lay.iu : lay.id].reshape(n, 3), self._umin, self._umax)
        x = np.vstack((x0, z[: 3 * n].reshape(n, 3)))
        delta = np.maximum(z[lay.id :], 0.0)
        self._prev_z, self._prev_u = z, u
        return MPCSolution(
            u=u,
            x=x,
            slack=self._slack_out(obs.shape[0], idx, delta),
            cost=self.objective(x, u, delta[:used], xr),
            status=MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED,
            iterations=iters,
            solve_time=time.perf_counter() - t0,
        )
