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

import os
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp

PUBLIC_API_ENV = "HUMANOID_SOCCER_PUBLIC_API"  # =1: public API only (as soccer_env's fast path)
_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_INF = 1e30  # OSQP_INFTY: bounds beyond it are infinite
_BIG = 1e15  # larger matrix entries (or NaN) are rejected: OSQP's KKT factorisation fails there
_NO_LIMIT = 1e10  # s, OSQP's default time_limit (none)


class OSQPInstance:
    """One OSQP instance set up once; later only new values on the same pattern.

    :param p_triu: upper triangle of ``P`` (CSC); every later ``px`` follows its pattern.
    :param a: ``A`` (CSC); every later ``ax`` follows its pattern.
    :param settings: OSQP settings, passed to ``setup``.
    :param public_api: True: only OSQP's public API (the fallback); None: unless the environment
        variable ``HUMANOID_SOCCER_PUBLIC_API`` is 1 (the test mode that runs every fallback).
    """

    def __init__(
        self,
        p_triu: sp.csc_matrix,
        a: sp.csc_matrix,
        lower: np.ndarray,
        upper: np.ndarray,
        settings: dict,
        public_api: bool | None = None,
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
        self._rejected: set[str] = set()  # data keys whose last update was rejected
        # The limits last set by set_limits (None: the set-up's eps_abs / eps_rel).
        self._eps: float | None = None
        self._limit = _NO_LIMIT
        if public_api is None:
            public_api = os.environ.get(PUBLIC_API_ENV, "") in ("1", "true", "yes")
        ext = None if public_api else getattr(self._solver, "_solver", None)
        needed = (
            "update_data_vec",
            "update_data_mat",
            "solve",
            "solution",
            "info",
            "warm_start",
            "get_settings",
            "update_settings",
        )
        self._ext = ext if ext is not None and all(hasattr(ext, k) for k in needed) else None
        self._info: object = None  # the public API's info of the last solve
        self._settings: Any = self._ext.get_settings() if self._ext is not None else None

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
        # OSQP rejects NaN or huge matrix entries (a KKT matrix "not quasidefinite") and l > u
        # (so NaN bounds too) with an "ERROR in osqp_update_data_*" line on the C stderr, and
        # keeps the old data. Checked here instead: nothing reaches stderr, and solve() fails
        # until valid data replaces the rejected parts (OSQP would solve the previous QP).
        data = {"q": q, "l": lower, "u": upper, "Px": px, "Ax": ax}
        if lower is not None and upper is not None:
            ok_bounds = bool((lower <= upper).all())
        else:
            side = lower if lower is not None else upper
            ok_bounds = side is None or not bool(np.isnan(side).any())
        ok = {"q": True, "l": ok_bounds, "u": ok_bounds}
        for key, value in (("Px", px), ("Ax", ax)):
            ok[key] = value is None or bool(np.abs(value).max(initial=0.0) <= _BIG)
        for key, good in ok.items():
            if data[key] is None:
                continue
            if good:
                self._rejected.discard(key)
            else:
                self._rejected.add(key)
                data[key] = None
        q, lower, upper, px, ax = (data[k] for k in ("q", "l", "u", "Px", "Ax"))
        ext = self._ext
        if ext is None:
            self._solver.update(**{k: v for k, v in data.items() if v is not None})
            return
        # A nonzero exit flag: OSQP rejected data for a reason not checked above.
        vec = {"q": q, "l": lower, "u": upper}
        if any(v is not None for v in vec.values()) and ext.update_data_vec(q=q, l=lower, u=upper):
            self._rejected.update(k for k, v in vec.items() if v is not None)
        if (px is not None or ax is not None) and ext.update_data_mat(
            P_x=px, P_i=None, A_x=ax, A_i=None
        ):
            self._rejected.update(k for k, v in (("Px", px), ("Ax", ax)) if v is not None)

    def set_limits(self, eps: float, time_limit: float | None = None) -> None:
        """OSQP's tolerance (absolute and relative) and time limit (s, None: none) for the next
        solves; no call into OSQP if neither changed."""
        limit = _NO_LIMIT if time_limit is None else max(time_limit, 1e-6)
        if eps == self._eps and limit == self._limit:
            return
        self._eps, self._limit = eps, limit
        if self._ext is not None:
            settings = self._settings
            settings.eps_abs = settings.eps_rel = eps
            settings.time_limit = limit
            self._ext.update_settings(settings)
        else:
            self._solver.update_settings(eps_abs=eps, eps_rel=eps, time_limit=limit)

    def warm_start(self, x: np.ndarray, y: np.ndarray | None = None) -> None:
        """Start the next solve at primal ``x`` (and dual ``y``)."""
        if self._ext is not None:
            self._ext.warm_start(x, y)
        else:
            self._solver.warm_start(x=x, y=y)

    def solve(self) -> tuple[np.ndarray | None, int, np.ndarray | None, bool]:
        """(x or None on failure, ADMM iterations, y, inaccurate). Fails without calling OSQP
        while part of the data was rejected by :meth:`update`."""
        if self._rejected:
            return None, 0, None, False
        if self._ext is None:
            res = self._solver.solve(raise_error=False)
            info, x, y = res.info, res.x, res.y
            self._info = info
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
        return self._ext.info if self._ext is not None else self._info
