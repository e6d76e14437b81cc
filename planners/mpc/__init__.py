"""cf-MPC trajectory tracker of section III: :class:`LinearMPC` (one QP per tick) and
:class:`NonlinearMPC` (SQP), both on OSQP, set up once on a fixed sparsity pattern.

Usage::

    from planners.mpc import MPCConfig, LinearMPC
    mpc = LinearMPC(MPCConfig(horizon=10, dt=0.25))
    sol = mpc.solve(x0, x_ref, u_ref, obstacles)  # (3,), (N+1, 3), (N, 3), (k, 3) rows (x, y, R)
    sol.command, sol.u, sol.x, sol.slack, sol.cost, sol.status, sol.iterations, sol.solve_time
"""

from planners.mpc.config import MPCConfig, MPCSolution, MPCStatus
from planners.mpc.linear import LinearMPC
from planners.mpc.nonlinear import NonlinearMPC

__all__ = ["LinearMPC", "MPCConfig", "MPCSolution", "MPCStatus", "NonlinearMPC"]
