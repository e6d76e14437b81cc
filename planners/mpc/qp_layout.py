"""Fixed sparse structure of the cf-MPC QP, shared by the LMPC and every SQP step of the NMPC.

Decision vector ``z = [X_1..X_N | u_0..u_{N-1} | delta_1..delta_M]`` (3N + 3N + M), where M is
``max_obstacles``. Constraint rows ``l <= A z <= u``:

====================  =========  ==========================================================
block                 rows       row
====================  =========  ==========================================================
dynamics              3N         ``X_{k+1} - A_k X_k - B_k u_k = c_k`` (``X_0`` is data)
collision             N*M        ``a_kj . (x_k, y_k) + b_kj delta_j >= l_kj`` for k = 1..N
input bounds          3N         ``u_min <= u_k <= u_max`` (eq. 2)
slack bounds          M          ``delta_j >= 0``
====================  =========  ==========================================================

Every entry that can ever be non-zero is in the pattern, so OSQP is set up once and later only
receives new values (``Ax``) in a fixed order; unused obstacle slots keep their entries at zero
and their rows at ``(-inf, inf)``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class QPLayout:
    """Index bookkeeping for the QP of horizon ``horizon`` with ``max_obstacles`` slots."""

    def __init__(self, horizon: int, max_obstacles: int, q: np.ndarray, r: np.ndarray, rho: float):
        n, m = horizon, max_obstacles
        self.horizon, self.max_obstacles = n, m
        self.ix = 0  # offset of X_1..X_N
        self.iu = 3 * n  # offset of u_0..u_{N-1}
        self.id = 6 * n  # offset of delta
        self.n_var = 6 * n + m
        self.r_dyn = 0
        self.r_obs = 3 * n
        self.r_ub = 3 * n + n * m
        self.r_sb = 6 * n + n * m
        self.n_con = 6 * n + n * m + m

        # Cost: 0.5 z'Pz + q'z with P = 2 blkdiag(Q.., R.., rho I).
        blocks = [2.0 * q] * n + [2.0 * r] * n + [2.0 * rho * np.eye(m)]
        self.p_full = sp.block_diag(blocks, format="csc")
        self.p_triu = sp.triu(self.p_full, format="csc")  # the LMPC's (P never changes)
        self.p_dense = self.p_full.toarray()
        self._hessian_pattern(n, m, q, r, rho)

        rows: list[np.ndarray] = []
        cols: list[np.ndarray] = []
        vals: list[np.ndarray] = []
        self._cursor = 0

        def add(r: np.ndarray, c: np.ndarray, v: np.ndarray | float) -> np.ndarray:
            r, c = np.asarray(r).ravel(), np.asarray(c).ravel()
            rows.append(r)
            cols.append(c)
            vals.append(np.broadcast_to(np.asarray(v, dtype=float), r.shape).copy())
            ids = np.arange(self._cursor, self._cursor + r.size)
            self._cursor += r.size
            return ids

        k = np.arange(n)
        # Dynamics: +1 on X_{k+1}.
        for i in range(3):
            add(3 * k + i, self.ix + 3 * k + i, 1.0)
        # -A_k X_k for k >= 1: -1 on the diagonal, variable -A_k[0,2], -A_k[1,2].
        k1 = np.arange(1, n)
        for i in range(3):
            add(3 * k1 + i, self.ix + 3 * (k1 - 1) + i, -1.0)
        e_a02 = add(3 * k1 + 0, self.ix + 3 * (k1 - 1) + 2, 0.0)
        e_a12 = add(3 * k1 + 1, self.ix + 3 * (k1 - 1) + 2, 0.0)
        # -B_k u_k: entries (0,0), (0,1), (1,0), (1,1), (2,2).
        e_b = np.stack(
            [
                add(3 * k + bi, self.iu + 3 * k + bj, 0.0)
                for bi, bj in ((0, 0), (0, 1), (1, 0), (1, 1), (2, 2))
            ],
            axis=1,
        )
        # Collision rows (k, j) for X_{k+1}: coefficients on x, y and delta_j.
        kk, jj = np.meshgrid(k, np.arange(m), indexing="ij")
        obs_rows = self.r_obs + kk * m + jj
        e_ox = add(obs_rows, self.ix + 3 * kk + 0, 0.0).reshape(n, m)
        e_oy = add(obs_rows, self.ix + 3 * kk + 1, 0.0).reshape(n, m)
        e_od = add(obs_rows, self.id + jj, 0.0).reshape(n, m)
        add(self.r_ub + np.arange(3 * n), self.iu + np.arange(3 * n), 1.0)
        add(self.r_sb + np.arange(m), self.id + np.arange(m), 1.0)

        r_all, c_all, v_all = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        nnz = r_all.size
        # Tag each entry with its id (1-based, so none is dropped as zero) to learn where the
        # CSC conversion puts it.
        tagged = sp.csc_matrix(
            (np.arange(1, nnz + 1, dtype=float), (r_all, c_all)), shape=(self.n_con, self.n_var)
        )
        if tagged.nnz != nnz:
            raise AssertionError("duplicate entries in the QP pattern")
        pos = np.empty(nnz, dtype=np.intp)
        pos[tagged.data.astype(np.intp) - 1] = np.arange(nnz)
        self.a_indices = tagged.indices.copy()
        self.a_indptr = tagged.indptr.copy()
        # Column of each CSC entry, for A z and A'y by bincount (no sparse-matrix objects).
        self.a_cols = np.repeat(np.arange(self.n_var), np.diff(self.a_indptr))
        self.a_template = np.empty(nnz)
        self.a_template[pos] = v_all
        self.pos_a02, self.pos_a12 = pos[e_a02], pos[e_a12]
        self.pos_b = pos[e_b]
        self.pos_ox, self.pos_oy, self.pos_od = pos[e_ox], pos[e_oy], pos[e_od]

    def _hessian_pattern(self, n: int, m: int, q: np.ndarray, r: np.ndarray, rho: float) -> None:
        """Upper triangle of P on a pattern wide enough for the SQP's Lagrangian Hessian.

        The NMPC adds the curvature of dynamics row k (in ``theta_k`` and ``u_k``) and of the
        collision rows (in ``x_k``, ``y_k``). Its Hessian is handled as N blocks of 6x6 over
        ``var6[k]``: ``(X_k, u_k)`` for k = 1..N-1 (full blocks in the pattern) and, last,
        ``(X_N, u_0)``, whose two 3x3 diagonal blocks only are in the pattern (they never
        couple). With the slack diagonal that is all of P, stored with explicit zeros
        (``p_wide``, data ``p_base`` = the values of ``2 blkdiag(Q.., R.., rho I)``).

        ``p_src``/``p_dst``: P data ``[p_dst] = blocks.reshape(-1)[p_src]`` for blocks (N, 6, 6).
        """
        self.block6 = np.zeros((6, 6))
        self.block6[:3, :3], self.block6[3:, 3:] = 2.0 * q, 2.0 * r
        k = np.arange(1, n + 1)
        xk = self.ix + 3 * (k[:, None] - 1) + np.arange(3)
        uk = self.iu + 3 * (k[:, None] % n) + np.arange(3)  # u_1..u_{N-1}, then u_0
        self.var6 = np.concatenate([xk, uk], axis=1)  # (N, 6)
        i6, j6 = np.triu_indices(6)
        keep = np.ones((n, i6.size), dtype=bool)
        keep[-1] = (i6 < 3) == (j6 < 3)  # (X_N, u_0): no cross entries
        src = (np.arange(n)[:, None] * 36 + i6 * 6 + j6)[keep]
        r_blk = self.var6[:, i6][keep]
        c_blk = self.var6[:, j6][keep]
        r_all = np.concatenate((r_blk, self.id + np.arange(m)))
        c_all = np.concatenate((c_blk, self.id + np.arange(m)))
        v_all = np.concatenate((np.tile(self.block6.ravel(), n)[src], np.full(m, 2.0 * rho)))
        nnz = r_all.size
        tagged = sp.csc_matrix(
            (np.arange(1, nnz + 1, dtype=float), (r_all, c_all)), shape=(self.n_var, self.n_var)
        )
        if tagged.nnz != nnz:
            raise AssertionError("duplicate entries in the Hessian pattern")
        pos = np.empty(nnz, dtype=np.intp)
        pos[tagged.data.astype(np.intp) - 1] = np.arange(nnz)
        self.p_base = np.empty(nnz)
        self.p_base[pos] = v_all
        self.p_wide = sp.csc_matrix(
            (self.p_base.copy(), tagged.indices.copy(), tagged.indptr.copy()),
            shape=(self.n_var, self.n_var),
        )
        self.p_src, self.p_dst = src, pos[: src.size]
        # P data positions of the curvature entries (0,0) (1,1) (2,2) (2,3) (2,4) of blocks
        # 1..N-1, and (0,0) (1,1) of the last block (X_N, u_0), which has no dynamics term.
        where = np.full(n * 36, -1, dtype=np.intp)
        where[src] = self.p_dst
        flat = np.arange(n)[:, None] * 36 + np.array([0, 7, 14, 15, 16])
        self.p_curv = where[flat[:-1]].ravel()
        self.p_curv_last = where[flat[-1, :2]]
        if np.any(self.p_curv < 0) or np.any(self.p_curv_last < 0):
            raise AssertionError("curvature entry missing from the Hessian pattern")

    def a_matrix(self, data: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((data, self.a_indices, self.a_indptr), shape=(self.n_con, self.n_var))

    def fill_a(
        self,
        data: np.ndarray,
        a02: np.ndarray,
        a12: np.ndarray,
        b5: np.ndarray,
        ox: np.ndarray,
        oy: np.ndarray,
        od: np.ndarray,
    ) -> None:
        """Write the variable entries into ``data`` (CSC order) in place.

        ``a02``, ``a12`` (N-1,) are ``A_k[0,2]``, ``A_k[1,2]`` for k = 1..N-1; ``b5`` (N, 5) the
        entries of ``B_k``; ``ox``, ``oy``, ``od`` (N, M) the collision-row coefficients.
        """
        data[self.pos_a02] = -a02
        data[self.pos_a12] = -a12
        data[self.pos_b] = -b5
        data[self.pos_ox] = ox
        data[self.pos_oy] = oy
        data[self.pos_od] = od
