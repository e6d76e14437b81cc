"""The OSQP instance of a cf-MPC, on the fixed pattern of :mod:`planners.mpc.qp_layout`.

Updates and solves go to OSQP's compiled solver object when it is reachable: the public
``update``/``solve`` add per-call Python work (copies kept for the derivative feature, a result
object) that is a sizeable part of a QP this small. The public API is the fallback; same data,
same result.

OSQP recomputes its Ruiz equilibration on every ``update`` of ``P`` or ``A`` (``scaling``
passes, ~2 us each here). Measured on the benchmark's NMPC QPs (N = 10, replayed in sequence):
passes 1 / 2 / 3 / 5 / 10 give 39 / 32 / 29 / 37 / 31 ADMM iterations per QP for an update of
9 / 12 / 13 / 18 / 28 us, hence the default of 3 passes (``MPCConfig.osqp_scaling``). An
equilibration computed once and kept fixed was measured worse (70-250 iterations): the step
QP's gradient, which the cost normalisation depends on, changes from QP to QP.
"""

from __future__ import annotations

import numpy as np
import osqp
import scipy.sparse as sp

_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_INF = 1e30  # OSQP_INFTY: bounds beyond it are infinite


class OSQPInstance:
    """One OSQP instance set up once; later only new values on the same pattern.

    :param p_triu: upper triangle of ``P`` (CSC); every later ``px`` follows its pattern.
    :param a: ``A`` (CSC); every later ``ax`` follows its pattern.
    :param settings: OSQP settings, passed to ``setup``.
    """

    def __init__(
        self,
        p_triu: sp.csc_matrix,
        a: sp.csc_matrix,
        lower: np.ndarray,
        upper: np.ndarray,
        settings: dict,
    ) -> None:
        self._solver = osqp.OSQP()
        # Copies: OSQP's wrapper keeps the matrices and aliases their data to later updates.
        self._solver.setup(
            sp.csc_matrix(p_triu, copy=True),
            np.zeros(p_triu.shape[0]),
            sp.csc_matrix(a, copy=True),
            np.clip(lower, -_INF, _INF),
            np.clip(upper, -_INF, _INF),
            verbose=False,
            **settings,
        )
        ext = getattr(self._solver, "_solver", None)
        needed = ("update_data_vec", "update_data_mat", "solve", "solution", "info", "warm_start")
        self._ext = ext if ext is not None and all(hasattr(ext, k) for k in needed) else None

    def update(
        self,
        q: np.ndarray | None = None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        px: np.ndarray | None = None,
        ax: np.ndarray | None = None,
        clipped: bool = False,
    ) -> None:
        """New data (any subset); infinite bounds are allowed (``clipped``: the bounds are
        already within +-OSQP_INFTY, skip clipping them)."""
        if lower is not None and not clipped:
            lower = np.maximum(lower, -_INF)
        if upper is not None and not clipped:
            upper = np.minimum(upper, _INF)
        ext = self._ext
        if ext is None:
            data = {"q": q, "l": lower, "u": upper, "Px": px, "Ax": ax}
            self._solver.update(**{k: v for k, v in data.items() if v is not None})
            return
        if q is not None or lower is not None or upper is not None:
            ext.update_data_vec(q=q, l=lower, u=upper)
        if px is not None or ax is not None:
            ext.update_data_mat(P_x=px, P_i=None, A_x=ax, A_i=None)

    def warm_start(self, x: np.ndarray, y: np.ndarray | None = None) -> None:
        """Start the next solve at primal ``x`` (and dual ``y``)."""
        if self._ext is not None:
            self._ext.warm_start(x, y)
        else:
            self._solver.warm_start(x=x, y=y)

    def solve(self) -> tuple[np.ndarray | None, int, np.ndarray | None, bool]:
        """(x or None on failure, ADMM iterations, y, inaccurate)."""
        if self._ext is None:
            res = self._solver.solve(raise_error=False)
            info, x, y = res.info, res.x, res.y
        else:
            self._ext.solve()
            info, sol = self._ext.info, self._ext.solution
            x, y = sol.x, sol.y
        status = info.status_val
        if status not in _OK or not np.isfinite(x).all():
            return None, int(info.iter), None, False
        inaccurate = status == osqp.SolverStatus.OSQP_SOLVED_INACCURATE
        return np.array(x), int(info.iter), np.array(y), inaccurate

    @property
    def info(self) -> object:
        """OSQP's info of the last solve (ADMM iterations, C solve time, ...)."""
        return self._ext.info if self._ext is not None else self._solver._solver.info
