"""One SQP run of the nonlinear cf-MPC from one initial guess (the loop, its step QP and the
line search); :class:`planners.mpc.nonlinear.NonlinearMPC` runs it from several starts. The
algorithm is described in that class's docstring.
"""

from __future__ import annotations

import math
import time

import numpy as np

from planners.models import rollout
from planners.mpc.base import CfMPCBase
from planners.mpc.config import MPCStatus
from planners.mpc.nlp import Iterate, LagrangianHessian, NLPTerms

_ARMIJO = 1e-4
_MAX_BACKTRACK = 8
_EPS_LOOSE = 1e-3  # loosest OSQP tolerance of an SQP step QP (inexact SQP, see _sqp)
MARGIN = 2.0  # an iteration is begun only if twice the mean iteration time is left (budget)


def _pow10(v: float) -> float:
    """The power of ten at or below ``v``, within [1e-300, 1] (1 for NaN)."""
    if not v < 1.0:
        return 1.0
    return 10.0 ** math.floor(math.log10(max(v, 1e-300)))


class SQPSteps(CfMPCBase):
    """The SQP iterations of the NMPC on the shared OSQP pattern (abstract: no ``_solve``).

    A subclass sets up ``_nlp`` (linearised rows), ``_hess`` (Lagrangian Hessian), ``_its`` (the
    current and trial iterates, swapped by the line search) and the zero warm-start vectors.
    """

    _nlp: NLPTerms
    _hess: LagrangianHessian
    _its: tuple[Iterate, Iterate]
    _zero: np.ndarray
    _zero_y: np.ndarray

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

    def _sqp(
        self,
        x0: np.ndarray,
        u0: np.ndarray,
        y: np.ndarray | None,
        left: int,
        deadline: float,
        first: bool,
    ) -> tuple[np.ndarray, np.ndarray | None, MPCStatus, int] | None:
        """SQP from the rollout of ``u0`` (multipliers ``y``, shifted by one step, or None), at
        most ``left`` iterations: (clipped inputs, last QP multipliers, status, SQP iterations),
        or None if the first QP failed (or, ``first`` False, ended past the deadline)."""
        cfg, nlp = self.config, self._nlp
        n = cfg.horizon
        cur, trial = self._its
        x_init = rollout(x0, u0, cfg.dt)
        cur.w[: 3 * n + 3] = x_init.ravel()
        cur.uf[:] = u0.ravel()
        cur.delta[:] = self._needed_slack(x_init)
        trial.x0[:] = x0
        if y is not None:
            y = self._shift_dual(y)

        status = MPCStatus.MAX_ITER
        mu = 10.0
        max_iter = 1 if cfg.real_time else min(cfg.sqp_max_iter, left)
        iterations = 0
        inaccurate = False
        newton = cfg.sqp_exact_hessian
        eps_tight = min(cfg.osqp_eps_abs, cfg.osqp_eps_rel)
        t_run = time.perf_counter()
        viol = nlp.linearise(cur)
        pz, j_val = self._cost(cur.z)
        for it in range(1, max_iter + 1):
            grad = pz + self._q
            res = math.inf if y is None else nlp.kkt(grad, y)
            if it > 1 and res <= cfg.sqp_kkt_tol:
                status = MPCStatus.SOLVED  # verified here, whatever OSQP said of the last QP
                break
            now = time.perf_counter()
            if it > 1 and now + MARGIN * (now - t_run) / (it - 1) >= deadline:
                status = MPCStatus.TIME_LIMIT  # the next iteration would end past the deadline
                break
            # Inexact SQP: QP tolerances 1e-2 of the KKT residual (a power of ten, so OSQP's
            # settings change rarely), between osqp_eps and _EPS_LOOSE. Measured on the
            # benchmark's cold instances: 2.4x fewer ADMM iterations, same optima. With a
            # time budget, OSQP stops at the deadline too.
            eps = min(_EPS_LOOSE, max(eps_tight, _pow10(1e-2 * res)))
            # The first QP of a solve gets no OSQP time limit: cut, it leaves only the fallback.
            unlimited = deadline == math.inf or (first and it == 1)
            self._qp.set_limits(eps, None if unlimited else deadline - now)
            dz, y_qp, inaccurate = self._step_qp(cur, y, grad, newton)
            if dz is None and newton and y is not None and time.perf_counter() < deadline:
                # A convexified Newton QP can be badly conditioned for OSQP: retry this one,
                # and the rest of the tick, with the Gauss-Newton Hessian.
                newton = False
                dz, y_qp, inaccurate = self._step_qp(cur, y, grad, newton)
            if dz is None or y_qp is None:  # (OSQPInstance.solve gives both or neither)
                if it == 1:
                    self._its = (cur, trial)
                    return None
                if time.perf_counter() >= deadline:
                    status = MPCStatus.TIME_LIMIT  # OSQP stopped at the deadline
                break  # keep the last iterate; status MAX_ITER
            if time.perf_counter() >= deadline:  # (never with time_budget None)
                status = MPCStatus.TIME_LIMIT
                if it > 1:
                    break  # keep the last accepted iterate; no line search past the deadline
                if not first:
                    self._its = (cur, trial)
                    return None  # a later start cut at its first QP: nothing to compare
            iterations, y = it, y_qp
            if cfg.real_time:
                cur.z += dz
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
            cur, trial, mu, j_val, viol, pz, accepted = self._line_search(
                cur, trial, dz, grad, y, mu, j_val, viol, pz, deadline
            )
            if not accepted:
                status = MPCStatus.TIME_LIMIT  # backtracking reached the deadline
                break
            if float(np.abs(dz).max()) <= cfg.sqp_tol:
                status = MPCStatus.INACCURATE if inaccurate else MPCStatus.SOLVED
                break
        self._its = (cur, trial)
        return np.clip(cur.uf.reshape(n, 3), self._umin, self._umax), y, status, iterations

    def _step_qp(
        self, it: Iterate, y: np.ndarray | None, grad: np.ndarray, newton: bool
    ) -> tuple[np.ndarray | None, np.ndarray | None, bool]:
        """Solve the step QP at ``it``: (step or None on failure, multipliers, inaccurate)."""
        nlp = self._nlp
        p_data = self._hess.write(it, nlp, y if newton else None)
        self._qp.update(grad, nlp.lo, nlp.up, p_data, self._a_data, clipped=True)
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
        pz_cur: np.ndarray,
        deadline: float = math.inf,
    ) -> tuple[Iterate, Iterate, float, float, float, np.ndarray, bool]:
        """Backtracking on the l1 merit ``J + mu * violation``; ``mu`` grows past the QP
        multipliers. ``(j_val, viol)`` are J and the violation at ``cur``. The full step is
        taken when it decreases the merit enough (the usual case), or J while the l1 violation
        stays at most ``max(violation at cur, sqp_kkt_tol)`` (a filter-like rule against the
        Maratos effect). Each trial point is linearised, which gives its violation, so the
        accepted point's linearisation serves the next iteration.
        A backtracking step that ends past ``deadline`` stops the search: the step is rejected
        (``cur`` returned, its linearisation overwritten by the trial's; the SQP stops there).
        Returns (accepted point, the other buffer, ``mu``, J, violation, ``P z``, accepted).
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
            if deadline != math.inf and time.perf_counter() >= deadline:
                return cur, trial, mu, j_val, viol, pz_cur, False
            alpha *= 0.5
        return trial, cur, mu, at_j, at_viol, pz, True
