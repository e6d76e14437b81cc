"""The NMPC's nonlinear program evaluated at an SQP iterate, written for a small per-call cost.

An SQP iteration on these QPs (N = 10: 62 variables, 82 rows) is overhead-bound: every numpy
call costs about a microsecond whatever its size. So the iterate lives in a fixed buffer
``w = [X_0 | X_1..X_N | u_0..u_{N-1} | delta]`` with precomputed views (``X_0..X_{N-1}`` and
``X_1..X_N`` overlap in it), positions and body velocities are viewed as complex numbers
``x + iy`` (the rotation ``R(theta)`` is ``exp(i theta)``), and the linearisation is written
straight into the fixed CSC data of ``A`` and into the step QP's bounds.
"""

from __future__ import annotations

import numpy as np

from planners.mpc.qp_layout import QPLayout

INF = 1e30  # OSQP_INFTY: the step QP's bounds hold it for "no bound" (no clipping per update)


class Iterate:
    """Views into one iterate buffer (horizon ``n``, ``m`` obstacle slots)."""

    def __init__(self, n: int, m: int) -> None:
        self.w = w = np.zeros(3 + 6 * n + m)
        self.z = w[3:]  # the QP's decision vector
        self.x0 = w[:3]
        self.xb = w[: 3 * n].reshape(n, 3)  # X_0..X_{N-1}: linearisation points
        self.xs = w[3 : 3 * n + 3].reshape(n, 3)  # X_1..X_N
        self.theta = w[2 : 3 * n : 3]  # theta_0..theta_{N-1}
        self.pos = self.xs[:, :2].view(np.complex128)[:, 0]  # x_k + i y_k, k = 1..N
        self.uf = w[3 * n + 3 : 6 * n + 3]
        u = self.uf.reshape(n, 3)
        self.vel = u[:, :2].view(np.complex128)[:, 0]  # vx + i vy
        self.omega = u[:, 2]
        self.delta = w[6 * n + 3 :]


class NLPTerms:
    """Writes the step QP at an iterate: ``min 0.5 dz' H dz + grad' dz`` s.t. ``lo <= A dz <= up``
    with ``A`` the constraint Jacobian there (the data array ``a_data``, CSC order of
    :class:`QPLayout`) and ``lo``/``up`` the constraint values moved to the right-hand side.
    """

    def __init__(self, lay: QPLayout, dt: float, a_data: np.ndarray, umin, umax) -> None:
        n, m = lay.horizon, lay.max_obstacles
        self.lay, self.n, self.m, self.dt = lay, n, m, dt
        self.a_data = a_data
        self.lo = np.full(lay.n_con, -INF)
        self.up = np.full(lay.n_con, INF)
        self.lo_dyn = self.lo[: 3 * n].reshape(n, 3)
        self.up_dyn = self.up[: 3 * n]
        self.lo_obs = self.lo[lay.r_obs : lay.r_ub].reshape(n, m)
        self.lo_ub, self.up_ub = self.lo[lay.r_ub : lay.r_sb], self.up[lay.r_ub : lay.r_sb]
        self.lo_sb = self.lo[lay.r_sb :]
        self.umin_t, self.umax_t = np.tile(umin, n), np.tile(umax, n)
        # B_k entries (0,0) and (1,1) are both c dt; (2,2) is the constant dt.
        self.pos_bc = lay.pos_b[:, [0, 3]].T.copy()
        self.pos_bs01, self.pos_bs10 = lay.pos_b[:, 1].copy(), lay.pos_b[:, 2].copy()
        a_data[lay.pos_b[:, 4]] = -dt
        self.defect = np.zeros((n, 3))
        self.used = -1
        #: per-step centres (N, M, 2) of this tick's moving circles, or None (fixed circles)
        self.moving: np.ndarray | None = None
        self.set_slots(np.zeros((m, 3)), 0)

    def set_slots(self, slots: np.ndarray, used: int) -> None:
        """Obstacles of this tick; the rows of unused slots are switched off (when ``used``
        changed: zero coefficients, bounds (-inf, inf)). With :attr:`moving` set (the per-step
        centres (N, M, 2) of moving circles, from ``CfMPCBase._slots``) the centres are (N,
        used), one per step, which broadcast like the fixed (used,) ones."""
        lay = self.lay
        moving = self.moving
        if moving is None:
            self.centres = slots[:used, 0] + 1j * slots[:used, 1]
        else:
            self.centres = moving[:, :used, 0] + 1j * moving[:, :used, 1]
        self.r2 = slots[:used, 2] ** 2
        if used == self.used:
            return
        self.used = used
        on = np.zeros((self.n, self.m))
        on[:, :used] = 1.0
        self.a_data[lay.pos_ox] = 0.0
        self.a_data[lay.pos_oy] = 0.0
        self.a_data[lay.pos_od] = on
        self.lo_obs[:] = -INF
        self.pos_ox = lay.pos_ox[:, :used].copy()
        self.pos_oy = lay.pos_oy[:, :used].copy()

    def linearise(self, it: Iterate) -> float:
        """Jacobian and step-QP bounds at ``it``; returns the l1 infeasibility there (dynamics
        defects in m / rad, collision violation in m^2)."""
        lay, dt, data = self.lay, self.dt, self.a_data
        rot = np.exp(1j * it.theta)
        rot *= dt  # R(theta_k) dt
        self.rot = rot
        move = rot * it.vel  # R(theta_k) (vx, vy) dt
        self.move = move
        # A_k[0, 2] + i A_k[1, 2] = d/dtheta of R(theta) v dt = i * move; the rows hold -A, -B.
        data[lay.pos_a02] = move.imag[1:]
        data[lay.pos_a12] = -move.real[1:]
        data[self.pos_bc] = -rot.real
        data[self.pos_bs01] = rot.imag
        data[self.pos_bs10] = -rot.imag
        # Dynamics rows: A dz = -(X_{k+1} - f_d(X_k, u_k)).
        d = self.defect
        np.subtract(it.xs, it.xb, out=d)
        d[:, 0] -= move.real
        d[:, 1] -= move.imag
        d[:, 2] -= it.omega * dt
        np.negative(d, out=self.lo_dyn)
        self.up_dyn[:] = self.lo[: 3 * self.n]
        viol = float(np.abs(d).sum())
        used = self.used
        if used:
            # h = |p - o|^2 + delta - R^2 >= 0: gradient 2 (p - o) on (x, y), 1 on delta.
            rel = it.pos[:, None] - self.centres
            h = rel.real * rel.real
            h += rel.imag * rel.imag
            h += it.delta[:used] - self.r2
            rel *= 2.0
            data[self.pos_ox] = rel.real
            data[self.pos_oy] = rel.imag
            lo_obs = self.lo_obs[:, :used]
            np.negative(h, out=lo_obs)
            viol += float(np.maximum(lo_obs, 0.0).sum())
        np.subtract(self.umin_t, it.uf, out=self.lo_ub)
        np.subtract(self.umax_t, it.uf, out=self.up_ub)
        np.negative(it.delta, out=self.lo_sb)
        return viol

    def kkt(self, grad: np.ndarray, y: np.ndarray) -> float:
        """KKT residual at the last linearisation point (``grad`` = grad J there, ``y`` OSQP's
        multipliers): max of primal infeasibility, stationarity ``|grad + A'y|_inf`` and the
        min-map complementarity ``|clip(y, lo, up)|_inf`` (the step is 0 at the point)."""
        lay, lo, up = self.lay, self.lo, self.up
        prim = max(float(lo.max()), -float(up.min()), 0.0)
        aty = np.bincount(lay.a_cols, self.a_data * y[lay.a_indices], minlength=lay.n_var)
        aty += grad
        dual = float(np.abs(aty).max())
        comp = np.minimum(np.maximum(y, lo), up)
        return max(prim, dual, float(np.abs(comp).max()))


_EIG_FLOOR = 1e-2  # least eigenvalue of each Hessian block of the SQP's QP (cost per unit^2)
# Flat offsets in a 6x6 block over (x, y, theta, vx, vy, omega) of the curvature terms:
# (0,0) (1,1) (2,2) (2,3) (2,4) (3,2) (4,2).
_CURV = np.array([0, 7, 14, 15, 16, 20, 26])


class LagrangianHessian:
    """The step QP's ``P`` data: the Lagrangian Hessian at an iterate, convexified blockwise.

    OSQP's sign convention: the Lagrangian is ``J + y'g`` (``y <= 0`` on active lower bounds).
    Collision row (k, j) adds ``2 y_kj I`` on ``(x_k, y_k)``; dynamics row k adds
    ``-nu_k' d2 f/d(theta_k, u_k)^2`` (entries theta-theta, theta-vx, theta-vy). The curved blocks
    (see ``QPLayout._hessian_pattern``) are used as is when their eigenvalues are >= ``_EIG_FLOOR``
    (the usual case; tested in closed form when Q and R allow, see :meth:`_fast_pd_test`); else
    every block's eigenvalues are clipped to at least ``_EIG_FLOOR`` (measured better than
    reflecting them, ``|w|``, than shifting the block by a multiple of I, or than Gauss-Newton on
    that block).
    """

    def __init__(self, lay: QPLayout) -> None:
        n = lay.horizon
        self.lay, self.n = lay, n
        self.data = lay.p_base.copy()
        self._zero_n = np.zeros(n)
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
        b, f = self.lay.block6, _EIG_FLOOR
        split = np.allclose(b[:2, 2:], 0.0) and np.allclose(b[5, :5], 0.0)
        b_vv = b[3:5, 3:5] - f * np.eye(2)
        if not split or b[5, 5] < f or np.linalg.eigvalsh(b_vv).min() <= 0.0:
            return None
        lam_min = f - float(np.linalg.eigvalsh(b[:2, :2]).min())
        return lam_min, float(b[2, 2] - f), b[2, 3:5].copy(), np.linalg.inv(b_vv)

    def _curvature(
        self, it: Iterate, nlp: NLPTerms, y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lam2, c, h_tt)`` at ``it`` with multipliers ``y``: twice the summed collision
        multipliers of each step (the (x, y) curvature), ``c = conj(nu) rot`` of the dynamics
        rows k = 1..N-1 and the theta-theta curvature ``Re(c v)``."""
        lay, n = self.lay, self.n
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
        return lam2, c, (c * it.vel[1:]).real

    def _theta_blocks_pd(self, c: np.ndarray, h_tt: np.ndarray) -> np.ndarray:
        """Per block 1..N-1: are the (theta, vx, vy) part's eigenvalues >= ``_EIG_FLOOR``?
        Exact when the cost Hessian splits into (x, y) | (theta, vx, vy) | omega (``_fast_pd``
        set): the Schur complement of the (vx, vy) part."""
        _, b_tt, b_tv, inv_vv = self._fast_pd  # type: ignore[misc]
        g0, g1 = c.imag + b_tv[0], c.real + b_tv[1]
        quad = (inv_vv[0, 0] * g0) * g0
        quad += (2.0 * inv_vv[0, 1] * g0 + inv_vv[1, 1] * g1) * g1
        return (h_tt - quad) >= -b_tt

    def write(self, it: Iterate, nlp: NLPTerms, y: np.ndarray | None) -> np.ndarray:
        """P data at ``it`` (``nlp`` linearised there last) with multipliers ``y``; ``y`` None:
        Gauss-Newton, the cost Hessian alone."""
        lay, n = self.lay, self.n
        data = self.data
        data[:] = lay.p_base
        if y is None:
            return data
        lam2, c, h_tt = self._curvature(it, nlp, y)
        fast = self._fast_pd
        # (x, y) gets lam2 I, above the floor here; (theta, vx, vy) by the exact test.
        if fast is not None and lam2.min() >= fast[0] and self._theta_blocks_pd(c, h_tt).all():
            data[self._p_xy] = self._base_xy + lam2
            th = self._base_th.copy()
            th[0] += h_tt
            th[1] += c.imag
            th[2] += c.real
            data[self._p_th] = th
            return data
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
        return data
