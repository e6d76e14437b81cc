"""The NMPC's Lagrangian Hessian convexified sub-block by sub-block, without 6x6 eigensolves.

:class:`planners.mpc.nlp.LagrangianHessian` clips the eigenvalues of every 6x6 block when one
of them is below the floor (a collision multiplier larger than the position weight makes the
``(x, y)`` part indefinite: the usual case near an active circle). When the cost Hessian
splits into ``(x, y) | (theta, vx, vy) | omega`` with a diagonal ``(x, y)`` part (diagonal Q
and R, the defaults), each block is block-diagonal in those parts, so its clipped eigenvalues
are those of the parts: the ``(x, y)`` diagonal is clipped entry by entry and only the
``(theta, vx, vy)`` parts that fail the closed-form test go through a 3x3 eigensolve. The
result equals the 6x6 clipping up to round-off (1e-15 relative), at about a third of the cost
of a write on the benchmark's ticks (docs/performance.md).
"""

from __future__ import annotations

import numpy as np

from planners.mpc.nlp import _EIG_FLOOR, Iterate, LagrangianHessian, NLPTerms
from planners.mpc.qp_layout import QPLayout

_ROWS3 = np.array([0, 0, 0, 1, 1, 2])  # upper triangle of a 3x3 block, row-major
_COLS3 = np.array([0, 1, 2, 1, 2, 2])


class SplitLagrangianHessian(LagrangianHessian):
    """:class:`LagrangianHessian` with the sub-block clipping above when the cost allows it
    (else the parent's 6x6 clipping)."""

    def __init__(self, lay: QPLayout) -> None:
        super().__init__(lay)
        b, n = lay.block6, lay.horizon
        self._split = self._fast_pd is not None and b[0, 1] == 0.0 and b[2, 2] >= _EIG_FLOOR
        where = np.full(n * 36, -1, dtype=np.intp)
        where[lay.p_src] = lay.p_dst
        # P data positions of the (theta, vx, vy) upper triangle of blocks 1..N-1: (N-1, 6).
        flat = (np.arange(n - 1)[:, None] * 36) + (2 + _ROWS3) * 6 + (2 + _COLS3)
        self._p_th3 = where[flat]
        if self._split and np.any(self._p_th3 < 0):
            raise AssertionError("(theta, vx, vy) entry missing from the Hessian pattern")
        self._b3 = b[2:5, 2:5].copy()

    def write(self, it: Iterate, nlp: NLPTerms, y: np.ndarray | None) -> np.ndarray:
        if y is None or not self._split:
            return super().write(it, nlp, y)
        data = self.data
        data[:] = self.lay.p_base
        lam2, c, h_tt = self._curvature(it, nlp, y)
        lam_min = self._fast_pd[0]  # type: ignore[index]
        ok = self._theta_blocks_pd(c, h_tt)  # (theta, vx, vy) of block k: eigenvalues >= floor
        pos = self._base_xy + lam2
        if lam2.min() < lam_min:
            np.maximum(pos, _EIG_FLOOR, out=pos)
        data[self._p_xy] = pos
        th = self._base_th.copy()
        th[0] += h_tt
        th[1] += c.imag
        th[2] += c.real
        data[self._p_th] = th
        if not ok.all():
            bad = np.flatnonzero(~ok)
            blk = np.tile(self._b3, (bad.size, 1, 1))
            blk[:, 0, 0] += h_tt[bad]
            blk[:, 0, 1] += c.imag[bad]
            blk[:, 0, 2] += c.real[bad]
            blk[:, 1, 0] = blk[:, 0, 1]
            blk[:, 2, 0] = blk[:, 0, 2]
            w, v = np.linalg.eigh(blk)
            blk = (v * np.maximum(w, _EIG_FLOOR)[:, None, :]) @ np.swapaxes(v, -1, -2)
            data[self._p_th3[bad]] = blk[:, _ROWS3, _COLS3]
        return data
