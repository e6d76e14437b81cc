"""Machinery shared by the LMPC and the NMPC: argument checks, the OSQP instance set up once on
the fixed pattern of :mod:`planners.mpc.qp_layout`, the cost of eq. (1), warm starts, fallbacks.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod

import numpy as np

from planners.geometry import wrap_angle
from planners.models import rollout
from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus
from planners.mpc.qp_layout import QPLayout
from planners.mpc.qp_solver import OSQPInstance

_TWO_PI = 2.0 * np.pi
# What the numerics of a tick may raise on extreme (finite) data: an eigendecomposition that does
# not converge, float overflow in Python arithmetic (math.*, float ** int).
NUMERICAL_FAILURES = (np.linalg.LinAlgError, ArithmeticError)


def _check(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a float array of shape {shape}") from exc
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


def unwrap_reference(x0: np.ndarray, x_ref: np.ndarray) -> np.ndarray:
    """Reference with continuous headings on the branch of ``x0[2]``.

    This is how the wrapped heading error of the cost is made a smooth (quadratic) term: after
    unwrapping, ``theta_i - theta_r,i`` equals the wrapped error whenever it lies in (-pi, pi].
    The oracles in the tests apply the same step, so they solve the same problem.
    """
    out = np.array(x_ref, dtype=float)
    th = out[:, 2]
    d = np.diff(th)
    shift = _TWO_PI * round((float(x0[2]) - float(th[0])) / _TWO_PI)
    if float(np.abs(d).max(initial=0.0)) < np.pi:
        # Already continuous (the usual case): one shift onto the branch of x0.
        th += shift
        return out
    d -= _TWO_PI * np.round(d / _TWO_PI)  # each step's wrapped increment (np.unwrap, faster)
    start = th[0] + shift
    out[0, 2] = start
    out[1:, 2] = start + np.cumsum(d)
    return out


class CfMPCBase(ABC):
    """Common part of :class:`LinearMPC` and :class:`NonlinearMPC`: :meth:`solve` checks the
    arguments and guards the tick; a subclass implements :meth:`_solve`."""

    # True: OSQP is set up on the wide P pattern of QPLayout._hessian_pattern (the NMPC writes
    # its Lagrangian Hessian there); False: on the plain block-diagonal cost Hessian.
    _updates_hessian = False

    def __init__(self, config: MPCConfig | None = None) -> None:
        cfg = MPCConfig() if config is None else config
        if not isinstance(cfg, MPCConfig):
            raise ValueError(f"config must be an MPCConfig, got {type(cfg).__name__}")
        self.config = cfg
        n, m = cfg.horizon, cfg.max_obstacles
        self._lay = lay = QPLayout(n, m, cfg.Q_matrix, cfg.R_matrix, cfg.rho)
        self._q_mat, self._r_mat = cfg.Q_matrix, cfg.R_matrix
        diagonal = all(np.count_nonzero(w - np.diag(np.diag(w))) == 0 for w in (cfg._Q, cfg._R))
        self._diag = (
            (np.tile(np.diag(cfg._Q), n), np.tile(np.diag(cfg._R), n)) if diagonal else None
        )
        self._umin, self._umax = np.array(cfg.u_min), np.array(cfg.u_max)
        self._a_data = lay.a_template.copy()
        # A representative linearisation (heading 0, at rest) for the set-up data.
        b5 = np.tile([cfg.dt, 0.0, 0.0, cfg.dt, cfg.dt], (n, 1))
        zeros = np.zeros((n, m))
        lay.fill_a(self._a_data, np.zeros(n - 1), np.zeros(n - 1), b5, zeros, zeros, zeros)
        self._l = np.zeros(lay.n_con)
        self._u = np.zeros(lay.n_con)
        self._l[lay.r_obs : lay.r_ub] = -np.inf
        self._u[lay.r_obs : lay.r_ub] = np.inf
        self._l[lay.r_ub : lay.r_sb] = np.tile(self._umin, n)
        self._u[lay.r_ub : lay.r_sb] = np.tile(self._umax, n)
        self._u[lay.r_sb :] = np.inf
        self._q = np.zeros(lay.n_var)
        # Kept so that reset() rebuilds exactly the solver a fresh instance would have.
        self._setup_data = (self._a_data.copy(), self._l.copy(), self._u.copy())
        self._setup_solver()
        self._prev_u: np.ndarray | None = None
        self._prev_z: np.ndarray | None = None
        self._velocities: np.ndarray | None = None  # this tick's (k, 2), see solve
        self._slot_centres: np.ndarray | None = None  # (N, M, 2) moving centres, see _slots

    def _setup_solver(self) -> None:
        cfg, lay = self.config, self._lay
        a_data, lower, upper = self._setup_data
        self._qp = OSQPInstance(
            lay.p_wide if self._updates_hessian else lay.p_triu,
            lay.a_matrix(a_data),
            lower,
            upper,
            {
                "eps_abs": cfg.osqp_eps_abs,
                "eps_rel": cfg.osqp_eps_rel,
                "max_iter": cfg.osqp_max_iter,
                "polishing": cfg.osqp_polishing,
                "check_termination": cfg.osqp_check_termination,
                "warm_starting": cfg.warm_start,
                "scaling": cfg.osqp_scaling,
            },
        )

    def reset(self) -> None:
        """Forget the previous solution (warm start, fallback, OSQP's internal state)."""
        self._prev_u = None
        self._prev_z = None
        self._setup_solver()

    # ----------------------------------------------------------------------------- boundary
    def solve(
        self,
        x0: np.ndarray,
        x_ref: np.ndarray,
        u_ref: np.ndarray,
        obstacles: np.ndarray | None = None,
        velocities: np.ndarray | None = None,
    ) -> MPCSolution:
        """One tick: ``x0`` (3,), ``x_ref`` (N+1, 3), ``u_ref`` (N, 3), ``obstacles`` (k, 3) rows
        ``(x, y, R_j)`` with ``R_j`` the full keep-out radius (robot + obstacle + margin). With
        more than ``max_obstacles`` rows, the nearest ones are used and the others' slack is NaN.

        ``velocities`` (k, 2) [m/s, world frame], optional: moving circles. Obstacle j's centre
        at step k (state ``X_k``, time ``k dt`` from now) is ``(x_j, y_j) + v_j k dt`` (constant
        velocity over the horizon); None or zero rows: fixed circles, as in the paper.

        Raises ValueError only for bad arguments; a numerical failure of the solver (see
        ``NUMERICAL_FAILURES``) returns status FAILED and the fallback inputs (see
        :class:`MPCSolution`). Any other exception, a bug or the caller's own (a timeout, an
        interrupt), propagates.
        """
        t0 = time.perf_counter()
        x0a, xr_in, ur, obs = self._validate(x0, x_ref, u_ref, obstacles)
        self._velocities = self._check_velocities(velocities, obs.shape[0])
        xr = unwrap_reference(x0a, xr_in)
        try:
            with np.errstate(all="ignore"):  # overflow to inf / NaN is handled as a failure
                return self._solve(x0a, xr, ur, obs, t0)
        except NUMERICAL_FAILURES:  # never raise on bad numbers: status FAILED + fallback
            return self._fallback(x0a, xr, obs.shape[0], 0, t0)

    @abstractmethod
    def _solve(
        self, x0: np.ndarray, xr: np.ndarray, ur: np.ndarray, obs: np.ndarray, t0: float
    ) -> MPCSolution:
        """The tick on checked arguments (``xr`` unwrapped, ``t0`` the start time); may raise
        ``NUMERICAL_FAILURES``, which :meth:`solve` turns into the fallback."""

    def _validate(
        self, x0: object, x_ref: object, u_ref: object, obstacles: object
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = self.config.horizon
        x0a = _check("x0", x0, (3,))
        xr = _check("x_ref", x_ref, (n + 1, 3))
        ur = _check("u_ref", u_ref, (n, 3))
        if obstacles is None:
            obs = np.zeros((0, 3))
        else:
            try:
                obs = np.asarray(obstacles, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ValueError("obstacles must be a float array of shape (k, 3)") from exc
            if obs.size == 0:
                obs = np.zeros((0, 3))
            if obs.ndim != 2 or obs.shape[1] != 3:
                raise ValueError(f"obstacles must have shape (k, 3): (x, y, R), got {obs.shape}")
            obs = _check("obstacles", obs, obs.shape)
            if np.any(obs[:, 2] <= 0.0):
                raise ValueError("obstacles[:, 2] (keep-out radius R_j, m) must be > 0")
        return x0a, xr, ur, obs

    @staticmethod
    def _check_velocities(velocities: object, k: int) -> np.ndarray | None:
        """``velocities`` as a finite (k, 2) array, or None when absent or all zero."""
        if velocities is None:
            return None
        try:
            vel = np.asarray(velocities, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError("velocities must be a float array of shape (k, 2)") from exc
        if vel.size == 0 and k == 0:
            return None
        vel = _check("velocities", vel, (k, 2))
        return vel if np.any(vel) else None

    def _centres(self, slots: np.ndarray, idx: np.ndarray) -> np.ndarray | None:
        """Per-step centres (N, M, 2) of the slots' moving circles (``X_k`` at ``k dt``), or
        None when every circle is fixed."""
        vel = self._velocities
        if vel is None:
            return None
        n, dt = self.config.horizon, self.config.dt
        sv = np.zeros((slots.shape[0], 2))
        sv[: idx.size] = vel[idx]
        t = dt * np.arange(1, n + 1)
        if self.config.velocity_horizon is not None:
            t = np.minimum(t, self.config.velocity_horizon)
        return slots[None, :, :2] + t[:, None, None] * sv[None, :, :]

    def _slots(self, x0: np.ndarray, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Obstacles in slots: (M, 3) padded array and the input index of each used slot.

        With more obstacles than ``max_obstacles`` the nearest ones (smallest ``|p0 - o| - R``,
        i.e. the most threatening) are kept; the rest are ignored for this tick. The slots'
        per-step centres of moving circles (:meth:`_centres`) are left in ``_slot_centres``
        (None: fixed circles), and handed to the NMPC's terms when it has them.
        """
        m = self.config.max_obstacles
        idx = np.arange(obs.shape[0])
        if obs.shape[0] > m:
            clearance = np.hypot(obs[:, 0] - x0[0], obs[:, 1] - x0[1]) - obs[:, 2]
            idx = np.sort(np.argpartition(clearance, m - 1)[:m])
        slots = np.zeros((m, 3))
        slots[: idx.size] = obs[idx]
        self._slot_centres = self._centres(slots, idx)
        terms = getattr(self, "_nlp", None)  # the NMPC's NLPTerms, which set_slots next
        if terms is not None:
            terms.moving = self._slot_centres
        return slots, idx

    # ----------------------------------------------------------------------------- helpers
    def _set_cost(self, xr: np.ndarray) -> float:
        """Linear cost term for the reference; returns the constant dropped from the QP."""
        n = self.config.horizon
        qx = xr[1:] @ self._q_mat
        self._q[: 3 * n] = -2.0 * qx.ravel()
        return float(np.sum(qx * xr[1:]))

    def objective(
        self, x: np.ndarray, u: np.ndarray, slack: np.ndarray, x_ref: np.ndarray
    ) -> float:
        """``J`` of eq. (1) with wrapped heading errors; ``x`` (N+1, 3), ``slack`` of used slots."""
        e = x[1:] - x_ref[1:]
        e[:, 2] = wrap_angle(e[:, 2])
        if self._diag is not None:  # diagonal Q and R: weighted sums of squares
            qd, rd = self._diag
            e *= e
            return float(e.ravel() @ qd + (u * u).ravel() @ rd + self.config.rho * (slack @ slack))
        return float(
            np.sum((e @ self._q_mat) * e)
            + np.sum((u @ self._r_mat) * u)
            + self.config.rho * np.sum(slack**2)
        )

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        """Previous QP solution advanced one step (last state and input repeated)."""
        lay, n = self._lay, self.config.horizon
        out = z.copy()
        xs = z[: 3 * n].reshape(n, 3)
        us = z[lay.iu : lay.id].reshape(n, 3)
        out[: 3 * n] = np.concatenate((xs[1:], xs[-1:])).ravel()
        out[lay.iu : lay.id] = np.concatenate((us[1:], us[-1:])).ravel()
        return out

    def _qp_update(
        self,
        q: np.ndarray | None = None,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        px: np.ndarray | None = None,
        ax: np.ndarray | None = None,
    ) -> None:
        """New QP data (any subset), unscaled units; see :class:`OSQPInstance`."""
        self._qp.update(q, lower, upper, px, ax)

    def _qp_solve(self) -> tuple[np.ndarray | None, int, np.ndarray | None, bool]:
        """Solve the current QP: (z or None on failure, OSQP iterations, duals, inaccurate)."""
        return self._qp.solve()

    def _fallback(
        self, x0: np.ndarray, xr: np.ndarray, k: int, iterations: int, t0: float
    ) -> MPCSolution:
        """Shifted previous inputs (a stop appended), else a stop command; status FAILED."""
        n = self.config.horizon
        if self._prev_u is not None:
            u = np.concatenate((self._prev_u[1:], np.zeros((1, 3))))
        else:
            u = np.zeros((n, 3))
        self._prev_u = u  # repeated failures keep shifting until the robot stops
        self._prev_z = None
        x = rollout(x0, u, self.config.dt)
        slack = np.full(k, np.nan)
        cost = self.objective(x, u, np.zeros(0), xr)
        return MPCSolution(
            u, x, slack, cost, MPCStatus.FAILED, iterations, time.perf_counter() - t0
        )

    def _slack_out(self, k: int, idx: np.ndarray, delta: np.ndarray) -> np.ndarray:
        out = np.full(k, np.nan)
        out[idx] = delta[: idx.size]
        return out
