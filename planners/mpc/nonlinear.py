"""Nonlinear cf-MPC (section III-B) solved by sequential quadratic programming on OSQP."""

from __future__ import annotations

import math
import time

import numpy as np

from planners.models import rollout
from planners.mpc.base import CfMPCBase
from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus
from planners.mpc.linear import LinearMPC
from planners.mpc.nlp import Iterate, LagrangianHessian, NLPTerms

_ARMIJO = 1e-4
_MAX_BACKTRACK = 8
_ACTIVE = 1e-3  # m^2: a collision row within this of its bound counts as active (more starts)
_BETTER = 1e-9  # relative cost decrease for a later start to replace the best one
_EPS_LOOSE = 1e-3  # loosest OSQP tolerance of an SQP step QP (inexact SQP, see _sqp)
_MARGIN = 2.0  # an iteration is begun only if twice the mean iteration time is left (budget)
_CONTINUES = 0.1  # m (and rad for the heading of x0): a tick within this of the previous one's
# shifted data continues it, and its warm start suffices (see _continues)


_Result = tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, MPCStatus]
# (cost, u, x, delta, multipliers, status) of one start


def _pow10(v: float) -> float:
    """The power of ten at or below ``v``, within [1e-300, 1] (1 for NaN)."""
    if not v < 1.0:
        return 1.0
    return 10.0 ** math.floor(math.log10(max(v, 1e-300)))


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
    MAX_ITER after ``sqp_max_iter`` QPs, last iterate. The step QPs are solved inexactly while
    far from a KKT point (OSQP's tolerance 1e-2 of the residual, at most 1e-3, down to
    ``osqp_eps_*``).

    Several starts (``sqp_starts``): the NLP is non-convex (a circle passed on either side, a
    heading turned either way), and from one initial guess the SQP can converge to a KKT point
    that costs several times the best one. So the SQP runs from each start in turn -- the previous
    solution shifted, the clipped ``u_ref``, standing still (``u = 0``) and optionally the convex
    LMPC's solution -- and the lowest cost of the exactly feasible rollouts is returned. The
    search stops after the first start when no collision row is active there (then that is the
    optimum of the obstacle-free problem, a lower bound) or when the tick continues the previous
    one (``x0`` where predicted, reference and obstacles shifted by a step, within 0.1 m / rad:
    the previous tick's best, shifted, is the start; a tick that does not continue tries its
    warm start last). Starts share ``sqp_iter_budget`` SQP iterations.

    Time budget (``time_budget``, s, wall clock; None by default so that results do not depend on
    the machine's load): no iteration or start is begun that would end, at twice the mean
    iteration time so far, after the deadline, and OSQP gets the time left as its
    ``time_limit``. The best result so far is returned; status TIME_LIMIT when that iterate was
    itself cut short (a converged start keeps SOLVED).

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
        self._zero = np.zeros(lay.n_var)
        self._zero_y = np.zeros(lay.n_con)
        self._prev_y: np.ndarray | None = None
        self._prev_tick: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._nlp = NLPTerms(lay, cfg.dt, self._a_data, self._umin, self._umax)
        self._hess = LagrangianHessian(lay)
        self._its = (Iterate(n, m), Iterate(n, m))  # current and trial point, swapped
        # The "lmpc" start: the convex LMPC of section III-A on the same tick (its own OSQP).
        self._lmpc = LinearMPC(cfg) if "lmpc" in cfg.sqp_starts and not cfg.real_time else None

    def reset(self) -> None:
        """Forget the previous solution, its multipliers and OSQP's internal state."""
        super().reset()
        self._prev_y = None
        self._prev_tick = None
        if self._lmpc is not None:
            self._lmpc.reset()

    def _fallback(
        self, x0: np.ndarray, xr: np.ndarray, k: int, iterations: int, t0: float
    ) -> MPCSolution:
        self._prev_y = None  # the fallback plan has no multipliers
        self._prev_tick = None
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
        slots, idx = self._slots(x0, obs)
        self._set_cost(xr)
        nlp.set_slots(slots, idx.size)
        deadline = math.inf if cfg.time_budget is None else t0 + cfg.time_budget
        warm = cfg.warm_start and self._prev_u is not None
        explore = not (warm and self._continues(x0, xr, obs))
        if cfg.real_time:
            starts: tuple[str, ...] = ("warm",) if warm else ("reference",)
        else:
            # A tick that does not continue the previous one tries its warm start last.
            others = tuple(s for s in cfg.sqp_starts if s != "warm")
            first = ("warm",) if warm and "warm" in cfg.sqp_starts else ()
            starts = (others + first if explore else first + others) or ("reference",)
        best: _Result | None = None  # the lowest-cost result so far
        tried: list[np.ndarray] = []
        iterations, ran = 0, 0
        for name in starts:
            u_init = self._start_guess(name, x0, xr, ur, obs, warm)
            if u_init is None or any(np.array_equal(u_init, t) for t in tried):
                continue
            left = cfg.sqp_iter_budget - iterations
            now = time.perf_counter()
            if ran and (left <= 0 or now + _MARGIN * (now - t0) / max(iterations, 1) >= deadline):
                break  # no budget for an iteration more; the best keeps its status
            tried.append(u_init)
            y_init = self._prev_y if name == "warm" else None
            run = self._sqp(x0, u_init, y_init, max(left, 1), deadline, ran == 0)
            ran += 1
            if run is None:
                continue  # the first QP of this start failed
            u, y, status, its = run
            iterations += its
            x = rollout(x0, u, cfg.dt)
            delta = self._needed_slack(x)
            cost = self.objective(x, u, delta[: idx.size], xr)
            if not math.isfinite(cost):
                continue  # diverged (extreme data): not a candidate
            if best is None or cost < best[0] - _BETTER * abs(best[0]):
                best = (cost, u, x, delta, y, status)
            if status is MPCStatus.TIME_LIMIT:
                break
            converged = ran == 1 and status is MPCStatus.SOLVED
            if converged and not (explore and self._obstacle_active(x, delta)):
                break  # a continued tick, or the obstacle-free optimum: nothing to escape
        if best is None:
            return self._fallback(x0, xr, obs.shape[0], iterations, t0)
        cost, u, x, delta, y, status = best
        self._prev_u, self._prev_y = u, y
        self._prev_tick = (x[1].copy(), xr[2:, :2].copy(), obs.copy())
        return MPCSolution(
            u=u,
            x=x,
            slack=self._slack_out(obs.shape[0], idx, delta),
            cost=cost,
            status=status,
            iterations=iterations,
            solve_time=time.perf_counter() - t0,
        )

    def _start_guess(
        self,
        name: str,
        x0: np.ndarray,
        xr: np.ndarray,
        ur: np.ndarray,
        obs: np.ndarray,
        warm: bool,
    ) -> np.ndarray | None:
        """Inputs of the initial guess ``name`` (see ``MPCConfig.sqp_starts``), or None."""
        if name == "warm":
            if not warm:
                return None
            prev = self._prev_u
            assert prev is not None
            return np.concatenate((prev[1:], prev[-1:]))
        if name == "reference":
            return np.clip(ur, self._umin, self._umax)
        if name == "stop":
            return np.zeros_like(ur)
        assert name == "lmpc" and self._lmpc is not None
        sol = self._lmpc.solve(x0, xr, ur, obs)
        return sol.u if sol.ok else None

    def _continues(self, x0: np.ndarray, xr: np.ndarray, obs: np.ndarray) -> bool:
        """Whether this tick continues the previous one: ``x0`` where the previous solution
        predicted it, reference and obstacles the previous ones shifted a step (``_CONTINUES``)."""
        prev = self._prev_tick
        if prev is None or prev[2].shape != obs.shape:
            return False
        x1 = prev[0]
        d_head = abs((x0[2] - x1[2] + np.pi) % (2.0 * np.pi) - np.pi)
        return bool(
            max(abs(x0[0] - x1[0]), abs(x0[1] - x1[1]), d_head) <= _CONTINUES
            and np.abs(xr[1:-1, :2] - prev[1]).max() <= _CONTINUES
            and (obs.size == 0 or np.abs(obs - prev[2]).max() <= _CONTINUES)
        )

    def _obstacle_active(self, x: np.ndarray, delta: np.ndarray) -> bool:
        """Whether a collision row is within ``_ACTIVE`` of its bound at the states ``x``."""
        nlp = self._nlp
        if not nlp.used:
            return False
        rel = x[1:, :2].view(np.complex128) - nlp.centres  # (N, used)
        h = rel.real * rel.real + rel.imag * rel.imag + delta[: nlp.used] - nlp.r2
        return bool(h.min() <= _ACTIVE)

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
            if it > 1 and now + _MARGIN * (now - t_run) / (it - 1) >= deadline:
                status = MPCStatus.TIME_LIMIT  # the next iteration would end past the deadline
                break
            # Inexact SQP: QP tolerances 1e-2 of the KKT residual (a power of ten, so OSQP's
            # settings change rarely), between osqp_eps and _EPS_LOOSE. Measured on the
            # benchmark's cold instances: 2.4x fewer ADMM iterations, same optima. With a
            # time budget, OSQP stops at the deadline too.
            eps = min(_EPS_LOOSE, max(eps_tight, _pow10(1e-2 * res)))
            self._qp.set_limits(eps, None if deadline == math.inf else deadline - now)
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
            cur, trial, mu, j_val, viol, pz = self._line_search(
                cur, trial, dz, grad, y, mu, j_val, viol
            )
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
