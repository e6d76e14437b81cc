"""Nonlinear cf-MPC (section III-B) solved by sequential quadratic programming on OSQP."""

from __future__ import annotations

import time

import numpy as np

from planners.models import jacobian_entries, rollout
from planners.mpc.base import CfMPCBase
from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus

_ARMIJO = 1e-4
_MAX_BACKTRACK = 8
_EIG_FLOOR = 1e-2  # least eigenvalue of each Hessian block of the SQP's QP (cost per unit^2)
# Flat offsets in a 6x6 block over (x, y, theta, vx, vy, omega) of the curvature terms:
# (0,0) (1,1) (2,2) (2,3) (2,4) (3,2) (4,2).
_CURV = np.array([0, 7, 14, 15, 16, 20, 26])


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

    Solver: SQP (Newton-Lagrange). Each iteration linearises dynamics and collision constraints
    about the current iterate ``z`` and solves, on the fixed OSQP pattern, the QP in the step
    ``dz``: ``min 0.5 dz' H dz + grad J(z)' dz`` s.t. the linearised rows. ``H`` is the Hessian of
    the Lagrangian at the multipliers of the previous QP (on the first iteration the previous
    tick's, shifted; Gauss-Newton, the cost Hessian alone, on a cold start or with
    ``sqp_exact_hessian=False``): the cost Hessian plus the curvature of the collision rows
    (``-2 lambda_kj I`` on the positions) and of the dynamics (``theta_k``/``u_k`` terms). If a
    6x6 block has an eigenvalue below ``_EIG_FLOOR``, its eigenvalues are clipped there, so the
    QP stays convex; should OSQP fail on such a QP, the tick continues with Gauss-Newton. Where
    the exact Hessian is used the SQP converges superlinearly. In step form, OSQP's relative
    tolerances apply to a gradient that goes to zero, so the QPs get more accurate as the SQP
    converges. The full step is taken when it decreases the l1 merit
    ``J + mu * (|defect|_1 + sum max(0, -h))`` enough (Armijo) or, filter-like, J at a violation
    within tolerance (see :meth:`_line_search`); else it is backtracked. A fixed point is a KKT
    point of the NLP.

    Stopping (status SOLVED): before each QP after the first, the KKT residual at ``z`` with the
    last QP's multipliers -- the max of the primal infeasibility (dynamics defects in m / rad,
    collision violation in m^2, bounds), the stationarity ``|grad J + grad g' y|_inf`` and the
    complementarity ``min(|y_i|, slack_i)`` (``|y_i|`` if wrong-signed) -- is at most
    ``sqp_kkt_tol`` (SOLVED even if OSQP called the last QP inaccurate: the residual is checked
    here); or the full step's max-norm is at most ``sqp_tol`` (INACCURATE if that QP was). Else
    MAX_ITER after ``sqp_max_iter`` QPs, last iterate.

    Real-time mode (``config.real_time``): one full SQP step per tick from the previous solution
    and multipliers shifted by one step (real-time iteration); status SOLVED whenever that QP
    solved.

    Returned ``x`` is the rollout of the returned ``u`` through ``f_d`` from ``x0`` and ``slack``
    the least ``delta_j`` making that rollout satisfy the collision constraints, so the solution
    is exactly feasible for the nonlinear model.
    """

    _updates_hessian = True

    def __init__(self, config: MPCConfig | None = None) -> None:
        super().__init__(config)
        lay = self._lay
        self._p_data = lay.p_base.copy()
        self._zero = np.zeros(lay.n_var)
        self._zero_y = np.zeros(lay.n_con)
        self._xbar = np.zeros((self.config.horizon, 3))
        self._prev_y: np.ndarray | None = None
        self._used = -1  # obstacle slots in use in the A data / bounds (-1: not yet set)
        self._fast_pd = self._fast_pd_test()

    def _fast_pd_test(self) -> tuple[float, float, np.ndarray, np.ndarray] | None:
        """Constants of a closed-form positive-definiteness test of the curved Hessian blocks,
        or None when the cost Hessian couples (x, y), (theta, vx, vy) and omega (then every
        curved QP uses the eigendecomposition). Returns (least lam2 for the position part,
        B_tt - floor, B_t(vx, vy), inverse of B_(vx, vy) - floor I)."""
        b, f = self._lay.block6, _EIG_FLOOR
        split = np.allclose(b[:2, 2:], 0.0) and np.allclose(b[5, :5], 0.0)
        b_vv = b[3:5, 3:5] - f * np.eye(2)
        if not split or b[5, 5] < f or np.linalg.eigvalsh(b_vv).min() <= 0.0:
            return None
        lam_min = f - float(np.linalg.eigvalsh(b[:2, :2]).min())
        return lam_min, float(b[2, 2] - f), b[2, 3:5].copy(), np.linalg.inv(b_vv)

    def reset(self) -> None:
        """Forget the previous solution, its multipliers and OSQP's internal state."""
        super().reset()
        self._prev_y = None

    def _fallback(
        self, x0: np.ndarray, xr: np.ndarray, k: int, iterations: int, t0: float
    ) -> MPCSolution:
        self._prev_y = None  # the fallback plan has no multipliers
        return super()._fallback(x0, xr, k, iterations, t0)

    # ------------------------------------------------------------------------------ pieces
    def _needed_slack(self, x: np.ndarray, slots: np.ndarray, used: int) -> np.ndarray:
        d2 = np.sum((x[1:, None, :2] - slots[None, :, :2]) ** 2, axis=2)  # (N, M)
        need = np.maximum(slots[:, 2] ** 2 - d2.min(axis=0), 0.0)
        need[used:] = 0.0
        return need

    def _start_tick(self, slots: np.ndarray, used: int) -> None:
        """Per-tick part of the constraint rows: obstacle slots switched on or off (only when
        the number in use changed)."""
        lay, n, m = self._lay, self.config.horizon, self.config.max_obstacles
        self._r2o = slots[:used, 2] ** 2 - np.sum(slots[:used, :2] ** 2, axis=1)
        self._slot_xy = slots[:, :2]
        if used == self._used:
            return
        self._used = used
        on = np.zeros((n, m))
        on[:, :used] = 1.0
        data = self._a_data
        data[lay.pos_ox] = 0.0
        data[lay.pos_oy] = 0.0
        data[lay.pos_od] = on
        self._l[lay.r_obs : lay.r_ub] = np.where(on > 0.0, 0.0, -np.inf).ravel()
        self._pos_ox = lay.pos_ox[:, :used].ravel()
        self._pos_oy = lay.pos_oy[:, :used].ravel()

    def _linearise(self, z: np.ndarray, x0: np.ndarray) -> np.ndarray:
        """Constraint rows linearised at ``z`` (A data, bounds); returns ``A z``, in which the
        rows linearised at ``z`` hold their exact values (dynamics defects, ``h``)."""
        cfg, lay = self.config, self._lay
        n = cfg.horizon
        xs = z[: 3 * n].reshape(n, 3)
        xbar = self._xbar
        xbar[0] = x0
        xbar[1:] = xs[:-1]
        a02, a12, b5 = jacobian_entries(xbar, z[lay.iu : lay.id].reshape(n, 3), cfg.dt)
        self._jac = (a02, a12, b5)  # reused by _hessian at this point
        # f_d(Xb, ub) - A Xb - B ub = -(A - I) Xb since f_d(X, u) = X + B(theta) u; X_0 = x0 is
        # data, so row 0 becomes X_1 - B_0 u_0 = x0.
        lo, hi = self._l, self._u
        lo[0 : 3 * n : 3] = -a02 * xbar[:, 2]
        lo[1 : 3 * n : 3] = -a12 * xbar[:, 2]
        lo[2 : 3 * n : 3] = 0.0
        lo[:3] = x0
        hi[: 3 * n] = lo[: 3 * n]
        data = self._a_data
        data[lay.pos_a02] = -a02[1:]
        data[lay.pos_a12] = -a12[1:]
        data[lay.pos_b] = -b5
        used = self._used
        if used:
            # h = |p - o|^2 + delta - R^2 >= 0 linearised at p_bar (d = p_bar - o):
            #   2 d.p + delta >= R^2 - |d|^2 + 2 d.p_bar = R^2 - |o|^2 + |p_bar|^2
            p = xs[:, :2]
            g = 2.0 * (p[:, None, :] - self._slot_xy[None, :used])  # (N, used, 2)
            row = self._r2o + np.sum(p * p, axis=1)[:, None]
            lo[lay.r_obs : lay.r_ub].reshape(n, -1)[:, :used] = row
            data[self._pos_ox] = g[..., 0].ravel()
            data[self._pos_oy] = g[..., 1].ravel()
        return np.bincount(lay.a_indices, data * z[lay.a_cols], minlength=lay.n_con)

    def _violation(self, az: np.ndarray) -> float:
        """l1 infeasibility (dynamics defects, collision violation) at the linearisation point."""
        r = self._lay.r_ub
        return float(
            np.sum(np.maximum(self._l[:r] - az[:r], 0.0) + np.maximum(az[:r] - self._u[:r], 0.0))
        )

    def _hessian(self, z: np.ndarray, y: np.ndarray | None, used: int) -> None:
        """P data: Lagrangian Hessian at ``z`` with multipliers ``y``, convexified blockwise.

        OSQP's sign convention: the Lagrangian is ``J + y'g`` (``y <= 0`` on active lower
        bounds). Collision row (k, j) adds ``2 y_kj I`` on ``(x_k, y_k)``; dynamics row k adds
        ``-nu_k' d2 f/d(theta_k, u_k)^2`` (entries theta-theta, theta-vx, theta-vy). The curved
        blocks (see ``QPLayout._hessian_pattern``) are used as is when their eigenvalues are
        >= ``_EIG_FLOOR`` (the usual case; tested in closed form when Q and R allow, see
        :meth:`_fast_pd_test`); else every block's eigenvalues are clipped to at least
        ``_EIG_FLOOR`` (measured better than reflecting them, ``|w|``, than shifting the block
        by a multiple of I, or than Gauss-Newton on that block). ``y`` None: Gauss-Newton.
        """
        lay, cfg = self._lay, self.config
        n, m = cfg.horizon, cfg.max_obstacles
        data = self._p_data
        data[:] = lay.p_base
        if y is None:
            return  # Gauss-Newton: the cost Hessian
        lam2 = 2.0 * np.minimum(y[lay.r_obs : lay.r_ub].reshape(n, m)[:, :used], 0.0).sum(axis=1)
        nu = y[3 : 3 * n].reshape(n - 1, 3)  # dynamics rows k = 1..N-1 (row 0 is linear in u_0)
        nx, ny = nu[:, 0], nu[:, 1]
        # The second derivatives of f_d are first derivatives of the Jacobian entries of the
        # linearisation at z (the one just made): d2 f_x / d theta^2 = -A[1,2], d2 f_y /
        # d theta^2 = A[0,2], d2 f_x / d theta d vx = -B[1,0], ... (c = cos, s = sin).
        a02, a12, b5 = self._jac
        curv = np.empty((n - 1, 5))  # xx, yy, theta-theta, theta-vx, theta-vy
        curv[:, 0] = curv[:, 1] = lam2[:-1]
        curv[:, 2] = nx * a12[1:] - ny * a02[1:]  # dt (nx (c vx - s vy) + ny (s vx + c vy))
        curv[:, 3] = -nx * b5[1:, 1] - ny * b5[1:, 3]  # dt (nx s - ny c)
        curv[:, 4] = nx * b5[1:, 0] + ny * b5[1:, 2]  # dt (nx c + ny s)
        if self._fast_pd is not None and np.all(lam2 >= self._fast_pd[0]):
            # Exact test of eigenvalues >= _EIG_FLOOR when the cost Hessian splits into
            # (x, y) | (theta, vx, vy) | omega: (x, y) gets lam2 I; (theta, vx, vy) by the
            # Schur complement of its (vx, vy) part.
            _, b_tt, b_tv, inv_vv = self._fast_pd
            g0, g1 = b_tv[0] + curv[:, 3], b_tv[1] + curv[:, 4]
            quad = inv_vv[0, 0] * g0 * g0 + 2.0 * inv_vv[0, 1] * g0 * g1 + inv_vv[1, 1] * g1 * g1
            schur = b_tt + curv[:, 2] - quad
            if np.all(schur >= 0.0):
                data[lay.p_curv] += curv.ravel()
                data[lay.p_curv_last] += lam2[-1]
                return
        full = np.zeros((n, 7))  # in the order of _CURV
        full[:, 0] = full[:, 1] = lam2
        full[:-1, 2:5] = curv[:, 2:]
        full[:-1, 5:] = curv[:, 3:]
        blk = np.tile(lay.block6, (n, 1, 1))
        blk.reshape(n, 36)[:, _CURV] += full
        w, v = np.linalg.eigh(blk)
        blk = (v * np.maximum(w, _EIG_FLOOR)[..., None, :]) @ np.swapaxes(v, -1, -2)
        data[lay.p_dst] = blk.reshape(-1)[lay.p_src]

    def _kkt(self, grad: np.ndarray, y: np.ndarray, az: np.ndarray) -> float:
        """KKT residual at the linearisation point (``grad = grad J`` there, ``az = A z``):
        max of primal infeasibility, stationarity and complementarity (class docstring)."""
        lay = self._lay
        lo, hi = self._l, self._u
        prim = float(np.max(np.maximum(lo - az, 0.0) + np.maximum(az - hi, 0.0)))
        aty = np.bincount(lay.a_cols, self._a_data * y[lay.a_indices], minlength=lay.n_var)
        dual = float(np.max(np.abs(grad + aty)))
        # Min-map residual |az - clip(az + y, l, u)|: min(|y_i|, slack_i) on a row whose
        # multiplier has the active bound's sign, |y_i| if it has the wrong sign.
        comp = float(np.max(np.abs(az - np.clip(az + y, lo, hi))))
        return max(prim, dual, comp)

    def _shift_dual(self, y: np.ndarray) -> np.ndarray:
        """Multipliers advanced one step like the primal warm start (last stage repeated)."""
        lay, n, m = self._lay, self.config.horizon, self.config.max_obstacles
        out = y.copy()
        for lo, width in ((lay.r_dyn, 3), (lay.r_obs, m), (lay.r_ub, 3)):
            blk = y[lo : lo + n * width].reshape(n, width)
            out[lo : lo + (n - 1) * width] = blk[1:].ravel()
        return out

    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        cfg, lay = self.config, self._lay
        n = cfg.horizon
        slots, idx = self._slots(x0, obs)
        used = idx.size
        self._set_cost(xr)
        self._start_tick(slots, used)
        warm = cfg.warm_start and self._prev_u is not None
        if warm:
            u0 = np.concatenate((self._prev_u[1:], self._prev_u[-1:]))  # type: ignore[index]
        else:
            u0 = np.clip(ur, self._umin, self._umax)
        x_init = rollout(x0, u0, cfg.dt)
        z = np.concatenate(
            (x_init[1:].ravel(), u0.ravel(), self._needed_slack(x_init, slots, used))
        )
        y = self._shift_dual(self._prev_y) if warm and self._prev_y is not None else None

        status = MPCStatus.MAX_ITER
        mu = 10.0
        max_iter = 1 if cfg.real_time else cfg.sqp_max_iter
        iterations = 0
        inaccurate = False
        newton = cfg.sqp_exact_hessian
        az = self._linearise(z, x0)
        pz = lay.p_dense @ z
        here = (float(0.5 * z @ pz + self._q @ z), self._violation(az))  # (J, violation) at z
        for it in range(1, max_iter + 1):
            grad = pz + self._q
            if it > 1 and self._kkt(grad, y, az) <= cfg.sqp_kkt_tol:  # type: ignore[arg-type]
                status = MPCStatus.SOLVED  # verified here, whatever OSQP said of the last QP
                break
            dz, y_qp, inaccurate = self._step_qp(z, y, used, grad, az, newton)
            if dz is None and newton and y is not None:
                # A convexified Newton QP can be badly conditioned for OSQP: retry this one,
                # and the rest of the tick, with the Gauss-Newton Hessian.
                newton = False
                dz, y_qp, inaccurate = self._step_qp(z, y, used, grad, az, newton)
            if dz is None:
                if it == 1:
                    return self._fallback(x0, xr, obs.shape[0], it, t0)
                break  # keep the last iterate; status MAX_ITER
            iterations, y = it, y_qp
            if cfg.real_time:
                z = z + dz
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
            z, mu, here, az, pz = self._line_search(z, dz, grad, y, x0, mu, here)
            if float(np.max(np.abs(dz))) <= cfg.sqp_tol:
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break

        u = np.clip(z[lay.iu : lay.id].reshape(n, 3), self._umin, self._umax)
        x = rollout(x0, u, cfg.dt)
        delta = self._needed_slack(x, slots, used)
        self._prev_u, self._prev_y = u, y
        return MPCSolution(
            u=u,
            x=x,
            slack=self._slack_out(obs.shape[0], idx, delta),
            cost=self.objective(x, u, delta[:used], xr),
            status=status,
            iterations=iterations,
            solve_time=time.perf_counter() - t0,
        )

    def _step_qp(
        self,
        z: np.ndarray,
        y: np.ndarray | None,
        used: int,
        grad: np.ndarray,
        az: np.ndarray,
        newton: bool,
    ) -> tuple[np.ndarray | None, np.ndarray | None, bool]:
        """Solve the step QP at ``z``: (step or None on failure, multipliers, inaccurate)."""
        self._hessian(z, y if newton else None, used)
        self._qp_update(grad, self._l - az, self._u - az, self._p_data, self._a_data)
        if self.config.warm_start:
            # The step goes to zero as the SQP converges: start OSQP there, with the
            # multipliers of the previous QP (or the previous tick's, shifted).
            self._solver.warm_start(x=self._zero, y=self._zero_y if y is None else y)
        dz, _, y_qp, inaccurate = self._qp_solve()
        return dz, y_qp, inaccurate

    def _line_search(
        self,
        z: np.ndarray,
        dz: np.ndarray,
        grad: np.ndarray,
        y: np.ndarray,
        x0: np.ndarray,
        mu: float,
        here: tuple[float, float],
    ) -> tuple[np.ndarray, float, tuple[float, float], np.ndarray, np.ndarray]:
        """Backtracking on the l1 merit ``J + mu * violation``; ``mu`` grows past the QP
        multipliers. ``here`` is (J, violation) at ``z``. The full step is taken when it
        decreases the merit enough (the usual case), or J while the l1 violation stays at most
        ``max(violation at z, sqp_kkt_tol)`` (a filter-like rule against the Maratos effect).
        Each trial point is linearised, which gives its violation, so the accepted point's
        linearisation serves the next iteration.
        Returns the accepted point, ``mu``, (J, violation), ``A z`` and ``P z`` there.
        """
        mu = max(mu, 1.5 * float(np.abs(y[: self._lay.r_ub]).max(initial=0.0)))
        phi0 = here[0] + mu * here[1]
        slope = float(grad @ dz) - mu * here[1]
        alpha = 1.0
        for _ in range(_MAX_BACKTRACK):
            trial = z + alpha * dz
            az = self._linearise(trial, x0)
            pz = self._lay.p_dense @ trial
            at = (float(0.5 * trial @ pz + self._q @ trial), self._violation(az))
            if slope >= 0.0 or at[0] + mu * at[1] <= phi0 + _ARMIJO * alpha * slope:
                break
            # Near a solution the l1 merit can reject good steps (Maratos effect: a
            # second-order rise of the violation times a large mu). Accept, as a filter method
            # would, a step that decreases J while the violation stays below the KKT tolerance.
            feasible = at[1] <= max(here[1], self.config.sqp_kkt_tol)
            if feasible and at[0] <= here[0] + _ARMIJO * alpha * float(grad @ dz):
                break
            alpha *= 0.5
        return trial, mu, at, az, pz
