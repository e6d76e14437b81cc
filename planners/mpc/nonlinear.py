"""Nonlinear cf-MPC (section III-B) solved by sequential quadratic programming on OSQP."""

from __future__ import annotations

import math
import time

import numpy as np

from planners.models import rollout
from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus
from planners.mpc.hessian import SplitLagrangianHessian
from planners.mpc.linear import LinearMPC
from planners.mpc.nlp import Iterate, NLPTerms
from planners.mpc.sqp import MARGIN, SQPSteps

_ACTIVE = 1e-3  # m^2: a collision row within this of its bound counts as active (more starts)
_BETTER = 1e-9  # relative cost decrease for a later start to replace the best one
_CONTINUES = 0.1  # m (and rad for the heading of x0): a tick within this of the previous one's
# shifted data continues it, and its warm start suffices (see _continues)
_RESERVE = 0.1  # share of time_budget kept for the wrap-up (rollout, cost) and clock jitter
_LATER_START_ITERS = 15  # SQP iterations of a start after the first (also <= sqp_max_iter): on
# the benchmark's cold instances, a later start still unconverged after 15 iterations did not
# change the share within 1e-3 of IPOPT (97.5 %) while its iterations made the slowest solves
# (CPU p99 -24 %, docs/performance.md)


_Result = tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None, MPCStatus]
# (cost, u, x, delta, multipliers, status) of one start


class NonlinearMPC(SQPSteps):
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
    QP stays convex (by sub-blocks when the cost allows, :mod:`planners.mpc.hessian`); should
    OSQP fail on such a QP, the tick continues with Gauss-Newton. Where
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
    warm start last). Starts share ``sqp_iter_budget`` SQP iterations; a start after the first
    gets at most 15 (``_LATER_START_ITERS``).

    Time budget (``time_budget``, s, wall clock; None by default so that results do not depend on
    the machine's load): the deadline is 90 % of the budget (the rest for the wrap-up and clock
    jitter); no iteration or start is begun that would end, at twice the mean iteration time so
    far, after it, OSQP gets the time left as its ``time_limit`` (except on the solve's first QP,
    without which only the fallback is left), and a line search that reaches it keeps the last
    accepted iterate. The best result so far is returned; status TIME_LIMIT
    when that iterate was itself cut short (a converged start keeps SOLVED).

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
        self._hess = SplitLagrangianHessian(lay)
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

    # ------------------------------------------------------------------------------ starts
    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        cfg, nlp = self.config, self._nlp
        slots, idx = self._slots(x0, obs)
        self._set_cost(xr)
        nlp.set_slots(slots, idx.size)
        budget = cfg.time_budget
        deadline = math.inf if budget is None else t0 + (1.0 - _RESERVE) * budget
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
            if ran and (left <= 0 or now + MARGIN * (now - t0) / max(iterations, 1) >= deadline):
                break  # no budget for an iteration more; the best keeps its status
            tried.append(u_init)
            y_init = self._prev_y if name == "warm" else None
            cap = left if ran == 0 else min(left, _LATER_START_ITERS)
            run = self._sqp(x0, u_init, y_init, max(cap, 1), deadline, ran == 0)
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
