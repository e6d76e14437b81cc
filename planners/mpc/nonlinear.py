"""Nonlinear cf-MPC (section III-B) solved by sequential quadratic programming on OSQP."""

from __future__ import annotations

import time

import numpy as np

from planners.models import rollout
from planners.mpc.base import CfMPCBase
from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus
from planners.mpc.nlp import Iterate, NLPTerms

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
        lay, cfg = self._lay, self.config
        n, m = cfg.horizon, cfg.max_obstacles
        self._p_data = lay.p_base.copy()
        self._zero = np.zeros(lay.n_var)
        self._zero_y = np.zeros(lay.n_con)
        self._zero_n = np.zeros(n)
        self._prev_y: np.ndarray | None = None
        self._nlp = NLPTerms(lay, cfg.dt, self._a_data, self._umin, self._umax)
        self._its = (Iterate(n, m), Iterate(n, m))  # current and trial point, swapped
        self._fast_pd = self._fast_pd_test()
        # P data positions of the curvature entries: (x, y) of X_1..X_N (blocks 1..N-1, then
        # the last block (X_N, u_0)); theta-theta, theta-vx, theta-vy of blocks 1..N-1.
        curv = lay.p_curv.reshape(n - 1, 5)
        self._p_xy = np.stack(
            [np.append(curv[:, 0], lay.p_curv_last[0]), np.append(curv[:, 1], lay.p_curv_last[1])]
        )
        self._p_th = curv[:, 2:].T.copy()  # (3, N-1)
        self._base_xy, self._base_th = lay.p_base[self._p_xy], lay.p_base[self._p_th]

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
    def _needed_slack(self, x: np.ndarray) -> np.ndarray:
        """Least ``delta_j`` making the states ``x`` (N+1, 3) satisfy the collision rows."""
        nlp = self._nlp
        need = np.zeros(self.config.max_obstacles)
        if nlp.used:
            rel = x[1:, :2].view(np.complex128) - nlp.centres  # (N, used)
            d2 = rel.real * rel.real
            d2 += rel.imag * rel.imag
            np.maximum(nlp.r2 - d2.min(axis=0), 0.0, out=need[: nlp.used])
        return need

    def _hessian(self, it: Iterate, y: np.ndarray | None) -> None:
        """P data: Lagrangian Hessian at ``it`` (its linearisation was the last one made) with
        multipliers ``y``, convexified blockwise.

        OSQP's sign convention: the Lagrangian is ``J + y'g`` (``y <= 0`` on active lower
        bounds). Collision row (k, j) adds ``2 y_kj I`` on ``(x_k, y_k)``; dynamics row k adds
        ``-nu_k' d2 f/d(theta_k, u_k)^2`` (entries theta-theta, theta-vx, theta-vy). The curved
        blocks (see ``QPLayout._hessian_pattern``) are used as is when their eigenvalues are
        >= ``_EIG_FLOOR`` (the usual case; tested in closed form when Q and R allow, see
        :meth:`_fast_pd_test`); else every block's eigenvalues are clipped to at least
        ``_EIG_FLOOR`` (measured better than reflecting them, ``|w|``, than shifting the block
        by a multiple of I, or than Gauss-Newton on that block). ``y`` None: Gauss-Newton.
        """
        lay, nlp, n = self._lay, self._nlp, self.config.horizon
        data = self._p_data
        data[:] = lay.p_base
        if y is None:
            return  # Gauss-Newton: the cost Hessian
        used = nlp.used
        if used:
            y_obs = y[lay.r_obs : lay.r_ub].reshape(n, -1)[:, :used]
            lam2 = np.minimum(y_obs, 0.0).sum(axis=1)
            lam2 *= 2.0
        else:
            lam2 = self._zero_n
        # Dynamics rows k = 1..N-1 (row 0 is linear in u_0). With positions complex, f_d's
        # position part is p + exp(i theta) v dt, so (rot = exp(i theta) dt, c = conj(nu) rot)
        # theta-theta: Re(c v), theta-vx: Im(c), theta-vy: Re(c).
        nu = y[3 : 3 * n].reshape(n - 1, 3)[:, :2].view(np.complex128)[:, 0]
        c = np.conj(nu)
        c *= nlp.rot[1:]
        h_tt = (c * it.vel[1:]).real
        fast = self._fast_pd
        if fast is not None and lam2.min() >= fast[0]:
            # Exact test of eigenvalues >= _EIG_FLOOR when the cost Hessian splits into
            # (x, y) | (theta, vx, vy) | omega: (x, y) gets lam2 I; (theta, vx, vy) by the
            # Schur complement of its (vx, vy) part.
            _, b_tt, b_tv, inv_vv = fast
            g0, g1 = c.imag + b_tv[0], c.real + b_tv[1]
            quad = (inv_vv[0, 0] * g0) * g0
            quad += (2.0 * inv_vv[0, 1] * g0 + inv_vv[1, 1] * g1) * g1
            if (h_tt - quad).min() >= -b_tt:
                data[self._p_xy] = self._base_xy + lam2
                th = self._base_th.copy()
                th[0] += h_tt
                th[1] += c.imag
                th[2] += c.real
                data[self._p_th] = th
                return
        full = np.zeros((n, 7))  # in the order of _CURV
        full[:, 0] = full[:, 1] = lam2
        full[:-1, 2] = h_tt
        full[:-1, 3] = full[:-1, 5] = c.imag
        full[:-1, 4] = full[:-1, 6] = c.real
        blk = np.tile(lay.block6, (n, 1, 1))
        blk.reshape(n, 36)[:, _CURV] += full
        w, v = np.linalg.eigh(blk)
        blk = (v * np.maximum(w, _EIG_FLOOR)[..., None, :]) @ np.swapaxes(v, -1, -2)
        data[lay.p_dst] = blk.reshape(-1)[lay.p_src]

    def _shift_dual(self, y: np.ndarray) -> np.ndarray:
        """Multipliers advanced one step like the primal warm start (last stage repeated)."""
        lay, n, m = self._lay, self.config.horizon, self.config.max_obstacles
        out = y.copy()
        for lo, width in ((lay.r_dyn, 3), (lay.r_obs, m), (lay.r_ub, 3)):
            out[lo : lo + (n - 1) * width] = y[lo + width : lo + n * width]
        return out

    def _cost(self, z: np.ndarray) -> tuple[np.ndarray, float]:
        """``P z`` and the QP objective ``0.5 z'Pz + q'z`` (J less its constant)."""
        pz = self._lay.p_dense @ z
        return pz, float(z @ (0.5 * pz + self._q))

    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        cfg, nlp = self.config, self._nlp
        n = cfg.horizon
        slots, idx = self._slots(x0, obs)
        self._set_cost(xr)
        nlp.set_slots(slots, idx.size)
        warm = cfg.warm_start and self._prev_u is not None
        if warm:
            u0 = np.concatenate((self._prev_u[1:], self._prev_u[-1:]))  # type: ignore[index]
        else:
            u0 = np.clip(ur, self._umin, self._umax)
        cur, trial = self._its
        x_init = rollout(x0, u0, cfg.dt)
        cur.w[: 3 * n + 3] = x_init.ravel()
        cur.uf[:] = u0.ravel()
        cur.delta[:] = self._needed_slack(x_init)
        trial.x0[:] = x0
        y = self._shift_dual(self._prev_y) if warm and self._prev_y is not None else None

        status = MPCStatus.MAX_ITER
        mu = 10.0
        max_iter = 1 if cfg.real_time else cfg.sqp_max_iter
        iterations = 0
        inaccurate = False
        newton = cfg.sqp_exact_hessian
        viol = nlp.linearise(cur)
        pz, j_val = self._cost(cur.z)
        for it in range(1, max_iter + 1):
            grad = pz + self._q
            if it > 1 and nlp.kkt(grad, y) <= cfg.sqp_kkt_tol:  # type: ignore[arg-type]
                status = MPCStatus.SOLVED  # verified here, whatever OSQP said of the last QP
                break
            dz, y_qp, inaccurate = self._step_qp(cur, y, grad, newton)
            if dz is None and newton and y is not None:
                # A convexified Newton QP can be badly conditioned for OSQP: retry this one,
                # and the rest of the tick, with the Gauss-Newton Hessian.
                newton = False
                dz, y_qp, inaccurate = self._step_qp(cur, y, grad, newton)
            if dz is None:
                if it == 1:
                    return self._fallback(x0, xr, obs.shape[0], it, t0)
                break  # keep the last iterate; status MAX_ITER
            iterations, y = it, y_qp
            if cfg.real_time:
                cur.z += dz
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
            cur, trial, mu, j_val, viol, pz = self._line_search(
                cur, trial, dz, grad, y, mu, j_val, viol
            )
            if float(np.abs(dz).max()) <= cfg.sqp_tol:
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
        self._its = (cur, trial)

        u = np.clip(cur.uf.reshape(n, 3), self._umin, self._umax)
        x = rollout(x0, u, cfg.dt)
        delta = self._needed_slack(x)
        self._prev_u, self._prev_y = u, y
        return MPCSolution(
            u=u,
            x=x,
            slack=self._slack_out(obs.shape[0], idx, delta),
            cost=self.objective(x, u, delta[: idx.size], xr),
            status=status,
            iterations=iterations,
            solve_time=time.perf_counter() - t0,
        )

    def _step_qp(
        self, it: Iterate, y: np.ndarray | None, grad: np.ndarray, newton: bool
    ) -> tuple[np.ndarray | None, np.ndarray | None, bool]:
        """Solve the step QP at ``it``: (step or None on failure, multipliers, inaccurate)."""
        self._hessian(it, y if newton else None)
        nlp = self._nlp
        self._qp.update(grad, nlp.lo, nlp.up, self._p_data, self._a_data, clipped=True)
        if self.config.warm_start:
            # The step goes to zero as the SQP converges: start OSQP there, with the
            # multipliers of the previous QP (or the previous tick's, shifted).
            self._qp.warm_start(self._zero, self._zero_y if y is None else y)
        dz, _, y_qp, inaccurate = self._qp_solve()
        return dz, y_qp, inaccurate

    def _line_search(
        self,
        cur: Iterate,
        trial: Iterate,
        dz: np.ndarray,
        grad: np.ndarray,
        y: np.ndarray,
        mu: float,
        j_val: float,
        viol: float,
    ) -> tuple[Iterate, Iterate, float, float, float, np.ndarray]:
        """Backtracking on the l1 merit ``J + mu * violation``; ``mu`` grows past the QP
        multipliers. ``(j_val, viol)`` are J and the violation at ``cur``. The full step is
        taken when it decreases the merit enough (the usual case), or J while the l1 violation
        stays at most ``max(violation at cur, sqp_kkt_tol)`` (a filter-like rule against the
        Maratos effect). Each trial point is linearised, which gives its violation, so the
        accepted point's linearisation serves the next iteration.
        Returns (accepted point, the other buffer, ``mu``, J, violation, ``P z``).
        """
        mu = max(mu, 1.5 * float(np.abs(y[: self._lay.r_ub]).max(initial=0.0)))
        phi0 = j_val + mu * viol
        gdz = float(grad @ dz)
        slope = gdz - mu * viol
        alpha = 1.0
        for _ in range(_MAX_BACKTRACK):
            np.multiply(dz, alpha, out=trial.z)
            trial.z += cur.z
            at_viol = self._nlp.linearise(trial)
            pz, at_j = self._cost(trial.z)
            if slope >= 0.0 or at_j + mu * at_viol <= phi0 + _ARMIJO * alpha * slope:
                break
            # Near a solution the l1 merit can reject good steps (Maratos effect: a
            # second-order rise of the violation times a large mu). Accept, as a filter method
            # would, a step that decreases J while the violation stays below the KKT tolerance.
            feasible = at_viol <= max(viol, self.config.sqp_kkt_tol)
            if feasible and at_j <= j_val + _ARMIJO * alpha * gdz:
                break
            alpha *= 0.5
        return trial, cur, mu, at_j, at_viol, pz
