"""Configuration and result types of the cf-MPC tracker (section III of the paper)."""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

SQP_STARTS = ("warm", "reference", "lmpc", "stop")  # NMPC initial guesses, see MPCConfig

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


def _as_matrix3(name: str, value: object) -> Matrix3:
    """Accept a 3-vector (diagonal) or a 3x3 matrix; return a symmetric PSD 3x3 tuple."""
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"{name} must be a finite 3-vector (diagonal) or 3x3 matrix, got {value!r}"
        )
    if not np.allclose(arr, arr.T, atol=1e-12):
        raise ValueError(f"{name} must be symmetric, got {value!r}")
    if np.linalg.eigvalsh(arr).min() < -1e-12:
        raise ValueError(f"{name} must be positive semidefinite (eigenvalues >= 0), got {value!r}")
    return tuple(tuple(float(v) for v in row) for row in arr)  # type: ignore[return-value]


def _as_vector3(name: str, value: object) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 3-vector (vx, vy, omega), got {value!r}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class MPCConfig:
    """cf-MPC settings. Defaults: N = 10, dt = 0.25 s (section IV-B); speed bounds of the robot.

    The paper gives no values for Q, R and rho; the defaults here were tuned on the tests' straight
    and curved references. ``Q`` and ``R`` accept a diagonal 3-vector or a 3x3 PSD matrix.
    """

    horizon: int = 10  # N, prediction steps
    dt: float = 0.25  # s, step of the discrete model
    Q: Matrix3 | tuple[float, float, float] = (10.0, 10.0, 2.0)  # state weight, (m, m, rad)^-2
    R: Matrix3 | tuple[float, float, float] = (0.5, 0.5, 0.2)  # input weight, (m/s, m/s, rad/s)^-2
    rho: float = 1.0e3  # slack weight (LMPC slack in m, NMPC slack in m^2)
    u_min: tuple[float, float, float] = (-0.6, -0.6, -2.0)  # (m/s, m/s, rad/s), eq. (2)
    u_max: tuple[float, float, float] = (2.0, 0.6, 2.0)  # (m/s, m/s, rad/s), eq. (2)
    max_obstacles: int = 8  # obstacle slots preallocated in the fixed QP pattern; with more
    # obstacles, the max_obstacles nearest the robot (smallest |p0 - o| - R) are kept
    warm_start: bool = True  # warm-start from the previous solution shifted by one step
    # OSQP (per QP). Tight values for oracle tests: eps 1e-7 and polishing.
    osqp_eps_abs: float = 1.0e-5
    osqp_eps_rel: float = 1.0e-5
    osqp_max_iter: int = 4000
    osqp_polishing: bool = False
    osqp_scaling: int = 3  # Ruiz passes OSQP redoes on every matrix update (planners.mpc.
    # qp_solver: 3 measured as few ADMM iterations as its default 10, for half the update time)
    osqp_check_termination: int = 5  # OSQP convergence check interval (its default 25 wastes
    # ADMM iterations on these small QPs; 5 measured ~8% fewer than 10 on NMPC closed loops)
    # NMPC only: SQP on OSQP.
    sqp_max_iter: int = 30  # SQP iterations per solve (full mode)
    sqp_tol: float = 1.0e-3  # also stop when max |full SQP step| (m, rad, m/s, slack) <= this
    sqp_kkt_tol: float = 2.0e-4  # stop when the NLP's KKT residual <= this: max of primal
    # infeasibility (m, rad, m^2), stationarity |grad J + grad g' y|_inf (cost per unit) and
    # complementarity (NonlinearMPC docstring). 2e-4 lands within ~1e-5 relative cost of the
    # exact optimum on the benchmark ticks.
    sqp_exact_hessian: bool = True  # QP Hessian = convexified Lagrangian Hessian (constraint
    # curvature from the QP multipliers); False: Gauss-Newton (cost Hessian only)
    real_time: bool = False  # NMPC real-time iteration: one SQP step from the shifted warm start
    sqp_starts: tuple[str, ...] = ("warm", "reference", "stop")  # NMPC initial guesses, in order
    # (NonlinearMPC docstring): "warm" (previous solution shifted), "reference" (clipped u_ref),
    # "lmpc" (the convex LMPC's solution), "stop" (u = 0). The lowest-cost result is kept; starts
    # after the first run only when it leaves a collision row active on a tick that does not
    # continue the previous one
    sqp_iter_budget: int = 60  # SQP iterations per NMPC solve over all starts (each start also
    # stops at sqp_max_iter): a bound on the work that, unlike time_budget, is deterministic
    velocity_horizon: float | None = None  # s, moving circles (solve's velocities) move for
    # at most this long and then stand (a body's velocity is known now, not 2.5 s ahead);
    # None: over the whole horizon (constant velocity)
    time_budget: float | None = None  # s, wall-clock per NMPC solve (on a robot: at most the
    # 50 ms control period); when reached, the best iterate so far is returned (status
    # TIME_LIMIT if that iterate was cut short). None (default): no clock, so that results depend
    # on the data only, not on the machine's load
    _Q: np.ndarray = field(init=False, repr=False, compare=False)
    _R: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int | np.integer):
            raise ValueError(f"horizon must be an integer >= 1, got {self.horizon!r}")
        if self.horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {self.horizon}")
        for name in ("dt", "rho", "osqp_eps_abs", "osqp_eps_rel", "sqp_tol", "sqp_kkt_tol"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in (
            "max_obstacles",
            "osqp_max_iter",
            "osqp_check_termination",
            "sqp_max_iter",
            "sqp_iter_budget",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        s = self.osqp_scaling
        if isinstance(s, bool) or not isinstance(s, int | np.integer) or s < 0:
            raise ValueError(f"osqp_scaling must be an integer >= 0, got {s!r}")
        for name in ("warm_start", "osqp_polishing", "sqp_exact_hessian", "real_time"):
            # A truthy non-bool (the string "False" from a config file) would flip the mode.
            if not isinstance(getattr(self, name), bool):
                raise ValueError(
                    f"{name} must be a bool (True or False), got {getattr(self, name)!r}"
                )
        starts = self.sqp_starts
        if isinstance(starts, str) or not isinstance(starts, tuple | list) or not starts:
            raise ValueError(
                f"sqp_starts must be a non-empty tuple of {SQP_STARTS}, got {starts!r}"
            )
        for name in starts:
            if name not in SQP_STARTS or list(starts).count(name) > 1:
                close = difflib.get_close_matches(str(name), SQP_STARTS, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close and name not in SQP_STARTS else ""
                raise ValueError(
                    f"sqp_starts must name each of {SQP_STARTS} at most once, got {starts!r}{hint}"
                )
        vh = self.velocity_horizon
        vnum = isinstance(vh, int | float) and not isinstance(vh, bool)
        if vh is not None and not (vnum and math.isfinite(vh) and vh >= 0):
            raise ValueError(
                f"velocity_horizon must be None or a finite number of s >= 0, got {vh!r}"
            )
        tb = self.time_budget
        number = isinstance(tb, int | float) and not isinstance(tb, bool)
        if tb is not None and not (number and math.isfinite(tb) and tb > 0):
            raise ValueError(f"time_budget must be None or a finite number of s > 0, got {tb!r}")
        set_ = object.__setattr__
        set_(self, "sqp_starts", tuple(starts))
        set_(self, "Q", _as_matrix3("Q", self.Q))
        set_(self, "R", _as_matrix3("R", self.R))
        set_(self, "u_min", _as_vector3("u_min", self.u_min))
        set_(self, "u_max", _as_vector3("u_max", self.u_max))
        lo, hi = np.array(self.u_min), np.array(self.u_max)
        if np.any(lo > hi):
            raise ValueError(f"u_min must be <= u_max elementwise, got {self.u_min} > {self.u_max}")
        if np.any(lo > 0) or np.any(hi < 0):
            # The stop command is the fallback of last resort, so it must be admissible.
            raise ValueError(f"u_min <= 0 <= u_max is required, got {self.u_min}, {self.u_max}")
        set_(self, "_Q", np.array(self.Q))
        set_(self, "_R", np.array(self.R))

    @property
    def Q_matrix(self) -> np.ndarray:
        return self._Q.copy()

    @property
    def R_matrix(self) -> np.ndarray:
        return self._R.copy()


class MPCStatus(str, Enum):
    """Outcome of one solve. Only ``FAILED`` means the returned inputs are a fallback."""

    SOLVED = "solved"  # LMPC: OSQP solved; NMPC: KKT residual <= sqp_kkt_tol or SQP step <=
    # sqp_tol (real-time: QP solved)
    INACCURATE = "solved_inaccurate"  # OSQP reported an inaccurate solution; used as is
    MAX_ITER = "max_iterations"  # NMPC: SQP iteration limit reached; last iterate returned
    TIME_LIMIT = "time_limit"  # NMPC: time_budget reached; the best iterate so far returned
    FAILED = "failed"  # QP failed: fallback (shifted previous solution, else stop)


@dataclass(frozen=True)
class MPCSolution:
    """Result of ``solve``.

    :ivar u: inputs ``u_0..u_{N-1}`` (N, 3), body frame, within ``[u_min, u_max]``.
    :ivar x: predicted states ``X_0..X_N`` (N+1, 3); headings continuous on the branch of ``x0``.
    :ivar slack: ``delta_j`` per obstacle passed (k,), in input order; NaN for obstacles dropped
        because more than ``max_obstacles`` were passed.
    :ivar cost: objective ``J`` of eq. (1) at (x, u, slack).
    :ivar status: :class:`MPCStatus`.
    :ivar iterations: OSQP iterations (LMPC) or SQP iterations over all starts (NMPC).
    :ivar solve_time: wall-clock seconds of the whole ``solve`` call.
    """

    u: np.ndarray
    x: np.ndarray
    slack: np.ndarray
    cost: float
    status: MPCStatus
    iterations: int
    solve_time: float

    @property
    def command(self) -> np.ndarray:
        """The input to apply now, ``u_0`` (3,)."""
        return self.u[0].copy()

    @property
    def ok(self) -> bool:
        return self.status is not MPCStatus.FAILED
