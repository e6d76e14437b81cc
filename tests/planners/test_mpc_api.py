"""cf-MPC API: config and argument validation, fallbacks, obstacle slots, warm start, modes."""

from __future__ import annotations

import numpy as np
import pytest

from planners.models import rollout, step
from planners.mpc import LinearMPC, MPCConfig, MPCSolution, MPCStatus, NonlinearMPC
from planners.mpc.base import unwrap_reference

CLASSES = [LinearMPC, NonlinearMPC]


def straight(n: int = 10, speed: float = 1.0):
    u = np.tile([speed, 0.0, 0.0], (n, 1))
    return rollout(np.zeros(3), u, 0.25), u


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"horizon": 0}, "horizon"),
        ({"horizon": -3}, "horizon"),
        ({"horizon": 2.5}, "horizon"),
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"rho": -1.0}, "rho"),
        ({"Q": (1.0, -1.0, 1.0)}, "Q"),
        ({"R": ((1.0, 2.0, 0.0), (2.0, 1.0, 0.0), (0.0, 0.0, 1.0))}, "R"),  # indefinite
        ({"R": ((1.0, 0.5, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))}, "R"),  # not symmetric
        ({"Q": (1.0, 1.0)}, "Q"),
        ({"u_min": (0.1, -0.6, -2.0)}, "u_min"),
        ({"u_max": (-1.0, 0.6, 2.0)}, "u_min"),  # u_min > u_max
        ({"max_obstacles": 0}, "max_obstacles"),
        ({"sqp_tol": 0.0}, "sqp_tol"),
        ({"sqp_kkt_tol": -1e-3}, "sqp_kkt_tol"),
        ({"warm_start": "False"}, "warm_start"),
        ({"osqp_polishing": 1}, "osqp_polishing"),
        ({"osqp_scaling": -1}, "osqp_scaling"),
        ({"sqp_exact_hessian": None}, "sqp_exact_hessian"),
        ({"real_time": "False"}, "real_time"),
        ({"sqp_starts": "warm"}, "sqp_starts"),
        ({"sqp_starts": ()}, "sqp_starts"),
        ({"sqp_starts": ("warm", "refrence")}, "did you mean 'reference'"),
        ({"sqp_starts": ("stop", "stop")}, "sqp_starts"),
        ({"sqp_iter_budget": 0}, "sqp_iter_budget"),
        ({"time_budget": 0.0}, "time_budget"),
        ({"time_budget": float("inf")}, "time_budget"),
        ({"time_budget": True}, "time_budget"),
    ],
)
def test_config_rejects_bad_values_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        MPCConfig(**kwargs)


def test_config_accepts_diagonal_or_matrix_weights():
    a = MPCConfig(Q=(1.0, 2.0, 3.0))
    b = MPCConfig(Q=np.diag([1.0, 2.0, 3.0]))
    assert a == b
    np.testing.assert_array_equal(a.Q_matrix, np.diag([1.0, 2.0, 3.0]))
    assert MPCConfig(R=(0.0, 0.0, 0.0)).R_matrix.sum() == 0.0  # PSD (zero) is allowed


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize(
    ("arg", "value"),
    [
        ("x0", np.zeros(2)),
        ("x0", np.array([0.0, np.nan, 0.0])),
        ("x_ref", np.zeros((10, 3))),
        ("x_ref", np.full((11, 3), np.inf)),
        ("u_ref", np.zeros((10, 2))),
        ("obstacles", np.zeros((2, 2))),
        ("obstacles", np.array([[1.0, 1.0, np.nan]])),
        ("obstacles", np.array([[1.0, 1.0, 0.0]])),
        ("obstacles", np.array([[1.0, 1.0, -0.5]])),
    ],
)
def test_solve_rejects_bad_arguments_naming_them(cls, arg, value):
    x_ref, u_ref = straight()
    args = {"x0": np.zeros(3), "x_ref": x_ref, "u_ref": u_ref, "obstacles": None}
    args[arg] = value
    with pytest.raises(ValueError, match=arg):
        cls(MPCConfig()).solve(**args)


@pytest.mark.parametrize("cls", CLASSES)
def test_solution_shapes_and_types(cls):
    x_ref, u_ref = straight()
    obs = np.array([[1.0, 0.5, 0.3], [2.0, -0.5, 0.3]])
    sol = cls(MPCConfig()).solve(np.zeros(3), x_ref, u_ref, obs)
    assert isinstance(sol, MPCSolution)
    assert sol.u.shape == (10, 3) and sol.x.shape == (11, 3) and sol.slack.shape == (2,)
    np.testing.assert_array_equal(sol.x[0], np.zeros(3))
    np.testing.assert_array_equal(sol.command, sol.u[0])
    assert sol.status is MPCStatus.SOLVED and sol.ok
    assert sol.iterations >= 1 and sol.solve_time > 0.0 and np.isfinite(sol.cost)
    assert np.all(sol.slack >= 0.0)
    # Empty obstacle arrays and None are the same problem.
    sol2 = cls(MPCConfig()).solve(np.zeros(3), x_ref, u_ref, np.zeros((0, 3)))
    sol3 = cls(MPCConfig()).solve(np.zeros(3), x_ref, u_ref, None)
    np.testing.assert_allclose(sol2.u, sol3.u)
    assert sol2.slack.shape == (0,)


@pytest.mark.parametrize("cls", CLASSES)
def test_osqp_failure_falls_back_to_stop_then_shifted_plan(cls):
    x_ref, u_ref = straight()
    # One ADMM iteration cannot converge: OSQP reports max-iterations, the MPC does not raise.
    sol = cls(MPCConfig(osqp_max_iter=1)).solve(np.zeros(3), x_ref, u_ref, None)
    assert sol.status is MPCStatus.FAILED and not sol.ok
    np.testing.assert_array_equal(sol.u, np.zeros((10, 3)))  # no previous plan: stop

    mpc = cls(MPCConfig())
    good = mpc.solve(np.zeros(3), x_ref, u_ref, None)
    assert good.ok
    mpc._qp_solve = lambda: (None, 0, None, False)  # the solver now fails every tick
    first = mpc.solve(np.zeros(3), x_ref, u_ref, None)
    assert first.status is MPCStatus.FAILED
    np.testing.assert_allclose(first.u[:-1], good.u[1:])
    np.testing.assert_array_equal(first.u[-1], np.zeros(3))
    np.testing.assert_allclose(first.x, rollout(np.zeros(3), first.u, 0.25))
    for _ in range(10):
        last = mpc.solve(np.zeros(3), x_ref, u_ref, None)
    np.testing.assert_array_equal(last.u, np.zeros((10, 3)))  # shifted down to a full stop


@pytest.mark.parametrize("cls", CLASSES)
def test_more_obstacles_than_slots_keeps_the_nearest(cls):
    x_ref, u_ref = straight()
    near = np.array([[1.5, 0.1, 0.4], [2.0, -0.6, 0.3]])
    far = np.array([[9.0 + i, 9.0, 0.3] for i in range(5)])
    obs = np.vstack((far[:2], near, far[2:]))
    cfg = MPCConfig(max_obstacles=2)
    sol = cls(cfg).solve(np.zeros(3), x_ref, u_ref, obs)
    only = cls(cfg).solve(np.zeros(3), x_ref, u_ref, near)
    assert sol.status is MPCStatus.SOLVED
    np.testing.assert_allclose(sol.u, only.u, atol=1e-6)
    assert np.isnan(sol.slack[[0, 1, 4, 5, 6]]).all()
    np.testing.assert_allclose(sol.slack[[2, 3]], only.slack, atol=1e-8)


@pytest.mark.parametrize("cls", CLASSES)
def test_deterministic_and_reset(cls):
    x_ref, u_ref = straight()
    obs = np.array([[1.5, 0.1, 0.4]])
    a, b = cls(MPCConfig()), cls(MPCConfig())
    for _ in range(3):
        sa = a.solve(np.zeros(3), x_ref, u_ref, obs)
        sb = b.solve(np.zeros(3), x_ref, u_ref, obs)
        np.testing.assert_array_equal(sa.u, sb.u)
    a.reset()
    fresh = cls(MPCConfig()).solve(np.zeros(3), x_ref, u_ref, obs)
    np.testing.assert_array_equal(a.solve(np.zeros(3), x_ref, u_ref, obs).u, fresh.u)


def test_nmpc_real_time_mode_is_one_iteration_and_converges_over_ticks():
    x_ref, u_ref = straight(speed=0.8)
    obs = np.array([[1.5, 0.1, 0.4]])
    full = NonlinearMPC(MPCConfig()).solve(np.zeros(3), x_ref, u_ref, obs)
    rti = NonlinearMPC(MPCConfig(real_time=True))
    sols = [rti.solve(np.zeros(3), x_ref, u_ref, obs) for _ in range(15)]
    assert all(s.iterations == 1 and s.ok for s in sols)
    # Same problem every tick (no shift in the data): the real-time iterates approach the
    # converged SQP optimum.
    assert abs(sols[-1].cost - full.cost) < 0.2 * abs(sols[0].cost - full.cost) + 1e-6
    assert full.iterations > 1


def test_nmpc_warm_start_needs_fewer_iterations():
    x_ref, u_ref = straight(n=40, speed=0.8)
    obs = np.array([[3.0, 0.1, 0.4]])
    cold = NonlinearMPC(MPCConfig(warm_start=False))
    warm = NonlinearMPC(MPCConfig())
    it_cold, it_warm = [], []
    x = np.zeros(3)
    for t in range(20):
        args = (x, x_ref[t : t + 11], u_ref[t : t + 10], obs)
        sc, sw = cold.solve(*args), warm.solve(*args)
        it_cold.append(sc.iterations)
        it_warm.append(sw.iterations)
        np.testing.assert_allclose(sc.cost, sw.cost, rtol=1e-3)
        x = sw.x[1]
    assert sum(it_warm) < sum(it_cold)


def test_nmpc_newton_sqp_converges_in_few_iterations_to_the_same_optimum():
    """Benchmark-like closed loop (curved reference, two R = 0.4 m obstacles 0.15 m off it,
    0.2 m / 0.1 rad start offset): with the Lagrangian curvature in the QP Hessian the SQP needs
    few QPs per tick -- 2 once no obstacle constrains the plan (one QP, then the KKT test
    passes after one more) -- against Gauss-Newton's linear rate, and reaches the same optimum.
    """
    ticks, n = 40, 10
    u_ref = np.tile([0.8, 0.0, 0.15], (ticks + n, 1))
    x_ref = rollout(np.zeros(3), u_ref, 0.25)
    th = x_ref[[10, 20], 2]
    centres = x_ref[[10, 20], :2] + 0.15 * np.column_stack([-np.sin(th), np.cos(th)])
    obs = np.column_stack([centres, [0.4, 0.4]])
    newton = NonlinearMPC(MPCConfig(max_obstacles=2))
    gauss = NonlinearMPC(MPCConfig(max_obstacles=2, sqp_exact_hessian=False))
    x = np.array([0.0, 0.2, 0.1])
    it_n, it_g, clearance = [], [], []
    for t in range(ticks):
        args = (x, x_ref[t : t + n + 1], u_ref[t : t + n], obs)
        sn, sg = newton.solve(*args), gauss.solve(*args)
        assert sn.status is MPCStatus.SOLVED and sg.status is MPCStatus.SOLVED
        assert sn.cost == pytest.approx(sg.cost, rel=1e-4)
        np.testing.assert_allclose(sn.u, sg.u, atol=2e-3)
        it_n.append(sn.iterations)
        it_g.append(sg.iterations)
        clearance.append(np.hypot(*(sn.x[1:, None, :2] - obs[None, :, :2]).T).min())
        x = step(x, sn.command, 0.25)
    clearance = np.array(clearance)
    assert np.all(clearance[:20] < 0.41)  # the obstacles are active for the first 20 ticks
    assert max(it_n[1:]) <= 6  # warm-started ticks, obstacle active or not
    assert max(it_n[25:]) <= 3 and np.mean(it_n[25:]) <= 2.1  # free of obstacles
    assert sum(it_n) <= 115  # 101 measured
    assert sum(it_g) >= 1.5 * sum(it_n)  # 173 measured: Newton's rate pays


def test_unwrap_reference_is_continuous_on_the_branch_of_x0():
    rng = np.random.default_rng(7)
    theta = np.cumsum(rng.uniform(-1.0, 1.0, 30)) + 9.0
    x_ref = np.column_stack([np.zeros(30), np.zeros(30), np.angle(np.exp(1j * theta))])
    out = unwrap_reference(np.array([0.0, 0.0, -2.0 * np.pi + 9.1]), x_ref)
    np.testing.assert_allclose(out[:, 2], np.unwrap(x_ref[:, 2]) + (out[0, 2] - x_ref[0, 2]))
    assert abs(out[0, 2] - (-2.0 * np.pi + 9.1)) <= np.pi
    np.testing.assert_allclose(np.cos(out[:, 2]), np.cos(theta), atol=1e-12)


def test_nmpc_qp_hessian_is_the_lagrangian_hessian():
    """The SQP's QP Hessian (where no convexification is needed) equals central differences of
    the Lagrangian gradient ``grad J + A(z)' y``, with ``A(z)`` the Jacobian written by the
    linearisation, for random iterates and multipliers with two obstacles in use."""
    import scipy.sparse as sp

    from planners.mpc.nlp import Iterate

    rng = np.random.default_rng(3)
    mpc = NonlinearMPC(MPCConfig(max_obstacles=3))
    lay, nlp, n = mpc._lay, mpc._nlp, 10
    slots = np.array([[1.0, 0.3, 0.4], [2.0, -0.2, 0.5], [0.0, 0.0, 0.0]])
    nlp.set_slots(slots, 2)
    mpc._set_cost(rollout(np.zeros(3), np.tile([0.8, 0.0, 0.2], (n, 1)), 0.25))
    it = Iterate(n, 3)

    def lagrangian_grad(w: np.ndarray, y: np.ndarray) -> np.ndarray:
        it.w[:] = w
        nlp.linearise(it)
        aty = np.bincount(lay.a_cols, nlp.a_data * y[lay.a_indices], minlength=lay.n_var)
        return lay.p_dense @ it.z + mpc._q + aty

    for _ in range(3):
        w = rng.normal(0.0, 0.5, it.w.size)
        y = rng.normal(0.0, 0.2, lay.n_con)
        y[lay.r_obs : lay.r_ub] = -np.abs(y[lay.r_obs : lay.r_ub]) * 0.1
        it.w[:] = w
        nlp.linearise(it)
        mpc._hess.write(it, nlp, y)
        upper = sp.csc_matrix((mpc._hess.data, lay.p_wide.indices, lay.p_wide.indptr)).toarray()
        h_qp = upper + np.triu(upper, 1).T
        eps, h_fd = 1e-6, np.zeros_like(h_qp)
        for i in range(lay.n_var):
            dw = np.zeros_like(w)
            dw[3 + i] = eps
            h_fd[:, i] = (lagrangian_grad(w + dw, y) - lagrangian_grad(w - dw, y)) / (2 * eps)
        assert np.linalg.eigvalsh(h_fd).min() > 0.0  # convex case: no clipping expected
        np.testing.assert_allclose(h_qp, h_fd, atol=1e-6)
