"""Nonlinear cf-MPC (section III-B) solved by sequential quadratic programming on OSQP."""

from __future__ import annotations

import time

import numpy as np

from planners.models import jacobian_entries, rollout
from planners.mpc.base import CfMPCBase, unwrap_reference
from planners.mpc.config import MPCSolution, MPCStatus

_ARMIJO = 1e-4
_MAX_BACKTRACK = 8


class NonlinearMPC(CfMPCBase):
    """NMPC of section III-B::

        min  sum_{i=1..N} (X_i - X_r,i)' Q (X_i - X_r,i) + sum_{i=0..N-1} u_i' R u_i
             + rho sum_j delta_j^2
        s.t. X_{i+1} = f_d(X_i, u_i),  i = 0..N-1
             (x_i - x_j)^2 + (y_i - y_j)^2 + delta_j >= R_j^2,  i = 1..N, every j
             delta_j >= 0,  u_min <= u_i <= u_max

    (the paper's summary writes the reference recursion ``X_r,k+1 = f_d(X_r,k, u_r,k)`` as the
    constraint; the dynamics of the predicted states are meant). The slack is in m^2. The cost
    penalises ``u``, not ``u - u_r``, as eq. (1) is written.

    Solver: Gauss-Newton SQP. Each iteration linearises dynamics and collision constraints about
    the current iterate, solves the QP for the new point on the fixed OSQP pattern (the cost is
    already quadratic, so its Hessian is exact; constraint curvature is left out, which keeps the
    QP convex), and backtracks on the l1 merit ``J + mu * (|defect|_1 + sum max(0, -h))``.
    A fixed point is a KKT point of the NLP. Stops when the full step's max-norm is below
    ``sqp_tol`` (status SOLVED) or after ``sqp_max_iter`` iterations (MAX_ITER, last iterate).

    Real-time mode (``config.real_time``): one full SQP step per tick from the previous solution
    shifted by one step (real-time iteration); status SOLVED whenever that QP solved.

    Returned ``x`` is the rollout of the returned ``u`` through ``f_d`` from ``x0`` and ``slack``
    the least ``delta_j`` making that rollout satisfy the collision constraints, so the solution
    is exactly feasible for the nonlinear model.
    """

    def solve(
        self,
        x0: np.ndarray,
        x_ref: np.ndarray,
        u_ref: np.ndarray,
        obstacles: np.ndarray | None = None,
    ) -> MPCSolution:
        """One tick; same arguments and guarantees as :meth:`LinearMPC.solve`."""
        t0 = time.perf_counter()
        x0, x_ref, u_ref, obs = self._validate(x0, x_ref, u_ref, obstacles)
        xr = unwrap_reference(x0, x_ref)
        try:
            return self._solve(x0, xr, u_ref, obs, t0)
        except Exception:  # never raise inside the control loop: status FAILED + fallback
            return self._fallback(x0, xr, obs.shape[0], 0, t0)

    # ------------------------------------------------------------------------------ pieces
    def _needed_slack(self, x: np.ndarray, slots: np.ndarray, used: int) -> np.ndarray:
        d2 = np.sum((x[1:, None, :2] - slots[None, :, :2]) ** 2, axis=2)  # (N, M)
        need = np.maximum(slots[:, 2] ** 2 - d2.min(axis=0), 0.0)
        need[used:] = 0.0
        return need

    def _violation(self, z: np.ndarray, x0: np.ndarray, slots: np.ndarray, used: int) -> float:
        """l1 infeasibility: dynamics defect plus collision-constraint violation."""
        lay, n, dt = self._lay, self.config.horizon, self.config.dt
        xs = z[: 3 * n].reshape(n, 3)
        us = z[lay.iu : lay.id].reshape(n, 3)
        prev = np.empty((n, 3))
        prev[0] = x0
        prev[1:] = xs[:-1]
        c, s = np.cos(prev[:, 2]), np.sin(prev[:, 2])
        viol = np.abs(xs[:, 0] - prev[:, 0] - (c * us[:, 0] - s * us[:, 1]) * dt).sum()
        viol += np.abs(xs[:, 1] - prev[:, 1] - (s * us[:, 0] + c * us[:, 1]) * dt).sum()
        viol += np.abs(xs[:, 2] - prev[:, 2] - us[:, 2] * dt).sum()
        if used:
            dx = xs[:, None, 0] - slots[None, :used, 0]
            dy = xs[:, None, 1] - slots[None, :used, 1]
            h = dx * dx + dy * dy + z[lay.id : lay.id + used] - slots[:used, 2] ** 2
            viol += np.maximum(-h, 0.0).sum()
        return float(viol)

    def _quad(self, z: np.ndarray) -> float:
        return float(0.5 * z @ (self._lay.p_dense @ z) + self._q @ z)

    def _linearise(self, z: np.ndarray, x0: np.ndarray, slots: np.ndarray, used: int) -> None:
        cfg, lay = self.config, self._lay
        n, m = cfg.horizon, cfg.max_obstacles
        xs = z[: 3 * n].reshape(n, 3)
        xbar = np.vstack((x0, xs[:-1]))
        a02, a12, b5 = jacobian_entries(xbar, z[lay.iu : lay.id].reshape(n, 3), cfg.dt)
        # f_d(Xb, ub) - A Xb - B ub = -(A - I) Xb since f_d(X, u) = X + B(theta) u; X_0 = x0 is
        # data, so row 0 becomes X_1 - B_0 u_0 = x0.
        rhs = np.zeros((n, 3))
        rhs[:, 0] = -a02 * xbar[:, 2]
        rhs[:, 1] = -a12 * xbar[:, 2]
        rhs[0] = x0
        self._l[: 3 * n] = rhs.ravel()
        self._u[: 3 * n] = self._l[: 3 * n]
        # h = |p - o|^2 + delta - R^2 >= 0 linearised at p_bar, d = p_bar - o:
        #   2 d.p + delta >= R^2 - |d|^2 + 2 d.p_bar
        d = xs[:, None, :2] - slots[None, :, :2]  # (N, M, 2)
        on = np.zeros((n, m), dtype=bool)
        on[:, :used] = True
        g = 2.0 * d * on[..., None]
        lo = slots[None, :, 2] ** 2 - np.sum(d**2, axis=2) + np.einsum("kmi,ki->km", g, xs[:, :2])
        self._l[lay.r_obs : lay.r_ub] = np.where(on, lo, -np.inf).ravel()
        lay.fill_a(self._a_data, a02[1:], a12[1:], b5, g[..., 0], g[..., 1], on * 1.0)

    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        cfg, lay = self.config, self._lay
        n = cfg.horizon
        slots, idx = self._slots(x0, obs)
        used = idx.size
        self._set_cost(xr)
        warm = cfg.warm_start and self._prev_u is not None
        if warm:
            u0 = np.concatenate((self._prev_u[1:], self._prev_u[-1:]))  # type: ignore[index]
        else:
            u0 = np.clip(ur, self._umin, self._umax)
        x_init = rollout(x0, u0, cfg.dt)
        z = np.concatenate(
            (x_init[1:].ravel(), u0.ravel(), self._needed_slack(x_init, slots, used))
        )
        self._solver.update(q=self._q)
        if cfg.warm_start:
            self._solver.warm_start(x=z)

        status = MPCStatus.MAX_ITER
        mu = 10.0
        here: tuple[float, float] | None = None  # (J, violation) at z, carried between iterations
        max_iter = 1 if cfg.real_time else cfg.sqp_max_iter
        iterations = 0
        for it in range(1, max_iter + 1):
            self._linearise(z, x0, slots, used)
            self._solver.update(l=self._l, u=self._u, Ax=self._a_data)
            z_qp, _, y, inaccurate = self._qp_solve()
            if z_qp is None:
                if it == 1:
                    return self._fallback(x0, xr, obs.shape[0], it, t0)
                break  # keep the last iterate; status MAX_ITER
            iterations = it
            dz = z_qp - z
            step_norm = float(np.max(np.abs(dz)))
            if cfg.real_time:
                z = z_qp
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
            alpha, mu, here = self._line_search(z, dz, y, x0, slots, used, mu, here)
            z = z + alpha * dz
            if step_norm <= cfg.sqp_tol:
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break

        u = np.clip(z[lay.iu : lay.id].reshape(n, 3), self._umin, self._umax)
        x = rollout(x0, u, cfg.dt)
        delta = self._needed_slack(x, slots, used)
        self._prev_u = u
        return MPCSolution(
            u=u,
            x=x,
            slack=self._slack_out(obs.shape[0], idx, delta),
            cost=self.objective(x, u, delta[:used], xr),
            status=status,
            iterations=iterations,
            solve_time=time.perf_counter() - t0,
        )

    def _line_search(
        self,
        z: np.ndarray,
        dz: np.ndarray,
        y: np.ndarray | None,
        x0: np.ndarray,
        slots: np.ndarray,
        used: int,
        mu: float,
        here: tuple[float, float] | None,
    ) -> tuple[float, float, tuple[float, float]]:
        """Backtracking on the l1 merit ``J + mu * violation``; ``mu`` grows past the QP
        multipliers. ``here`` is (J, violation) at ``z`` when already known; returns the step,
        ``mu`` and (J, violation) at the accepted point.
        """
        lay = self._lay
        if y is not None:
            mu = max(mu, 1.5 * float(np.abs(y[: lay.r_ub]).max(initial=0.0)))
        if here is None:
            here = (self._quad(z), self._violation(z, x0, slots, used))
        phi0 = here[0] + mu * here[1]
        slope = float((lay.p_dense @ z + self._q) @ dz) - mu * here[1]
        alpha = 1.0
        for _ in range(_MAX_BACKTRACK):
            trial = z + alpha * dz
            at = (self._quad(trial), self._violation(trial, x0, slots, used))
            if slope >= 0.0 or at[0] + mu * at[1] <= phi0 + _ARMIJO * alpha * slope:
                return alpha, mu, at
            alpha *= 0.5
        return alpha, mu, at
