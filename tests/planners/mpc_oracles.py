"""Independent formulations of the cf-MPC problems for the oracle tests.

Written literally from section III of the paper, with no code shared with ``planners.mpc`` except
the heading preprocessing :func:`planners.mpc.base.unwrap_reference` (part of the problem
definition: the wrapped heading error as a smooth term) and the model ``f_d``:

* :func:`lmpc_cvxpy` -- the LMPC QP in cvxpy, solved by CLARABEL (interior point), with the
  tangent constraint in the paper's unnormalised form
  ``(p_k - o_j) . V_kj >= |V_kj| (R_j - delta_j)``
  and the dynamics ``X_{k+1} = f_d(X_r,k, u_r,k) + A_k (X_k - X_r,k) + B_k (u_k - u_r,k)`` with
  ``A_k``, ``B_k`` from central finite differences.
* :func:`nmpc_ipopt` -- the NMPC NLP in CasADi, solved by IPOPT from a given initial guess.
"""

from __future__ import annotations

import casadi as ca
import cvxpy as cp
import numpy as np

from planners.models import rollout, step
from planners.mpc import MPCConfig
from planners.mpc.base import unwrap_reference


def _fd_jacobians(x: np.ndarray, u: np.ndarray, dt: float, h: float = 1e-6):
    a = np.zeros((3, 3))
    b = np.zeros((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        a[:, i] = (step(x + e, u, dt) - step(x - e, u, dt)) / (2 * h)
        b[:, i] = (step(x, u + e, dt) - step(x, u - e, dt)) / (2 * h)
    return a, b


def lmpc_cvxpy(cfg: MPCConfig, x0, x_ref, u_ref, obstacles) -> dict:
    """Solve the LMPC QP; returns cost, u (N,3), x (N+1,3), slack (k,)."""
    n, dt = cfg.horizon, cfg.dt
    x0 = np.asarray(x0, float)
    xr = unwrap_reference(x0, np.asarray(x_ref, float))
    ur = np.asarray(u_ref, float)
    obs = np.asarray(obstacles, float).reshape(-1, 3)
    q, r = cfg.Q_matrix, cfg.R_matrix
    x = cp.Variable((n + 1, 3))
    u = cp.Variable((n, 3))
    delta = cp.Variable(obs.shape[0])
    cons = [x[0] == x0, delta >= 0]
    for k in range(n):
        a, b = _fd_jacobians(xr[k], ur[k], dt)
        cons.append(x[k + 1] == step(xr[k], ur[k], dt) + a @ (x[k] - xr[k]) + b @ (u[k] - ur[k]))
        cons += [u[k] >= np.array(cfg.u_min), u[k] <= np.array(cfg.u_max)]
    for k in range(1, n + 1):
        for j, (ox, oy, rad) in enumerate(obs):
            v = xr[k, :2] - np.array([ox, oy])
            nv = np.linalg.norm(v)
            if nv > 1e-9:  # V = 0 makes the paper's row 0 >= 0
                cons.append((x[k, :2] - np.array([ox, oy])) @ v >= nv * (rad - delta[j]))
    cost = sum(cp.quad_form(x[i] - xr[i], q) for i in range(1, n + 1))
    cost += sum(cp.quad_form(u[i], r) for i in range(n)) + cfg.rho * cp.sum_squares(delta)
    prob = cp.Problem(cp.Minimize(cost), cons)
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
    assert prob.status == cp.OPTIMAL, prob.status
    return {"cost": prob.value, "u": u.value, "x": x.value, "slack": delta.value}


def nmpc_ipopt(cfg: MPCConfig, x0, x_ref, u_ref, obstacles, u_init) -> dict:
    """Solve the NMPC NLP with IPOPT from the rollout of ``u_init``; cost, u, x, slack."""
    n, dt = cfg.horizon, cfg.dt
    x0 = np.asarray(x0, float)
    xr = unwrap_reference(x0, np.asarray(x_ref, float))
    obs = np.asarray(obstacles, float).reshape(-1, 3)
    q, r = cfg.Q_matrix, cfg.R_matrix
    opti = ca.Opti()
    x = opti.variable(n + 1, 3)
    u = opti.variable(n, 3)
    delta = opti.variable(obs.shape[0]) if obs.shape[0] else None
    opti.subject_to(x[0, :] == x0.reshape(1, 3))
    cost = 0
    for k in range(n):
        th = x[k, 2]
        opti.subject_to(x[k + 1, 0] == x[k, 0] + (ca.cos(th) * u[k, 0] - ca.sin(th) * u[k, 1]) * dt)
        opti.subject_to(x[k + 1, 1] == x[k, 1] + (ca.sin(th) * u[k, 0] + ca.cos(th) * u[k, 1]) * dt)
        opti.subject_to(x[k + 1, 2] == x[k, 2] + u[k, 2] * dt)
        opti.subject_to(
            opti.bounded(
                np.array(cfg.u_min).reshape(1, 3), u[k, :], np.array(cfg.u_max).reshape(1, 3)
            )
        )
        e = x[k + 1, :] - xr[k + 1].reshape(1, 3)
        cost += ca.mtimes([e, q, e.T]) + ca.mtimes([u[k, :], r, u[k, :].T])
    for j, (ox, oy, rad) in enumerate(obs):
        opti.subject_to(delta[j] >= 0)
        for k in range(1, n + 1):
            opti.subject_to((x[k, 0] - ox) ** 2 + (x[k, 1] - oy) ** 2 + delta[j] >= rad**2)
        cost += cfg.rho * delta[j] ** 2
    opti.minimize(cost)
    x_init = rollout(x0, u_init, dt)
    opti.set_initial(x, x_init)
    opti.set_initial(u, u_init)
    if delta is not None:
        d2 = ((x_init[1:, None, :2] - obs[None, :, :2]) ** 2).sum(axis=2).min(axis=0)
        opti.set_initial(delta, np.maximum(obs[:, 2] ** 2 - d2, 0.0))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-10, "sb": "yes"})
    sol = opti.solve()
    return {
        "cost": float(sol.value(cost)),
        "u": np.array(sol.value(u)).reshape(n, 3),
        "x": np.array(sol.value(x)).reshape(n + 1, 3),
        "slack": np.atleast_1d(sol.value(delta)) if delta is not None else np.zeros(0),
    }
