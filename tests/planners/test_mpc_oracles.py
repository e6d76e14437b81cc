"""Independent oracles: the LMPC QP in cvxpy (CLARABEL) and the NMPC NLP in CasADi + IPOPT.

Random instances (fixed seed): a reference rolled out from random inputs, a start 5 cm / 0.05 rad
off it, one to three obstacles straddling the reference. The NMPC is non-convex (each obstacle can
be passed on either side), so instances put the obstacle centre 0.6-0.9 R to one side of the
reference, both solvers start from the same guess (the rollout of the clipped ``u_ref``), and the
cost must agree within 1e-3 relative.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planners.models import rollout
from planners.mpc import LinearMPC, MPCConfig, MPCStatus, NonlinearMPC
from scripts.bench.mpc import IpoptNMPC
from scripts.bench.nmpc import random_instance
from tests.planners.mpc_oracles import lmpc_cvxpy, nmpc_ipopt

TIGHT = MPCConfig(
    osqp_eps_abs=1e-7,
    osqp_eps_rel=1e-7,
    osqp_polishing=True,
    sqp_tol=1e-7,
    sqp_kkt_tol=1e-7,
    sqp_max_iter=100,
    warm_start=False,
)


def instance(seed: int, horizon: int = 10):
    rng = np.random.default_rng(seed)
    n = horizon
    u_ref = np.column_stack(
        [rng.uniform(0.3, 1.5, n), rng.uniform(-0.2, 0.2, n), rng.uniform(-0.6, 0.6, n)]
    )
    x_ref = rollout(np.array([0.0, 0.0, rng.uniform(-3.0, 3.0)]), u_ref, 0.25)
    x0 = x_ref[0] + rng.normal(0.0, 0.05, 3)
    k = int(rng.integers(1, 4))
    at = rng.integers(2, n, k)
    th = x_ref[at, 2]
    normal = np.column_stack([-np.sin(th), np.cos(th)])
    radius = rng.uniform(0.2, 0.5, k)
    side = rng.choice([-1.0, 1.0], k) * rng.uniform(0.6, 0.9, k) * radius
    obstacles = np.column_stack([x_ref[at, :2] + normal * side[:, None], radius])
    return x0, x_ref, u_ref, obstacles


@pytest.mark.parametrize("seed", range(8))
def test_lmpc_matches_cvxpy(seed):
    x0, x_ref, u_ref, obs = instance(seed, horizon=[5, 10, 15][seed % 3])
    cfg = _with_horizon(x_ref.shape[0] - 1)
    sol = LinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
    ref = lmpc_cvxpy(cfg, x0, x_ref, u_ref, obs)
    assert sol.status is MPCStatus.SOLVED
    assert sol.cost == pytest.approx(ref["cost"], rel=1e-6)
    np.testing.assert_allclose(sol.u, ref["u"], atol=1e-5)
    np.testing.assert_allclose(sol.x, ref["x"], atol=1e-5)
    np.testing.assert_allclose(sol.slack, ref["slack"], atol=1e-5)


@pytest.mark.parametrize("seed", range(8))
def test_nmpc_matches_ipopt(seed):
    x0, x_ref, u_ref, obs = instance(100 + seed, horizon=[5, 10, 15][seed % 3])
    cfg = _with_horizon(x_ref.shape[0] - 1)
    sol = NonlinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
    guess = np.clip(u_ref, cfg.u_min, cfg.u_max)
    ref = nmpc_ipopt(cfg, x0, x_ref, u_ref, obs, guess)
    assert sol.status is MPCStatus.SOLVED
    assert sol.cost == pytest.approx(ref["cost"], rel=1e-3)
    np.testing.assert_allclose(sol.u, ref["u"], atol=1e-3)


def test_lmpc_oracle_sees_the_obstacle_constraint():
    """Guard against a vacuous comparison: in these instances the collision rows are active."""
    active = 0
    for seed in range(8):
        x0, x_ref, u_ref, obs = instance(seed, horizon=[5, 10, 15][seed % 3])
        cfg = _with_horizon(x_ref.shape[0] - 1)
        free = LinearMPC(cfg).solve(x0, x_ref, u_ref, None)
        with_obs = LinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
        active += with_obs.cost > free.cost + 1e-3
    assert active >= 6


def _with_horizon(n: int) -> MPCConfig:
    return replace(TIGHT, horizon=n)


def test_nmpc_finds_an_optimum_no_worse_than_ipopt_on_random_instances():
    """Random instances with circles centred within R of the reference (the reference often runs
    through a circle, so there are several local optima): the NMPC, cold and warm-started from an
    unrelated previous solve, lands no worse than IPOPT from the reference (1e-3 relative) on
    almost every instance. A single start (the previous solver) fails this: 5 of these 40
    instances worse cold (up to 1.34 x), 8 warm (up to 12 x)."""
    cfg = MPCConfig(max_obstacles=4)
    warm = NonlinearMPC(cfg)
    ipopt: dict[int, IpoptNMPC] = {}
    cold_ratio, warm_ratio = [], []
    for i in range(40):
        x0, x_ref, u_ref, obs = random_instance(np.random.default_rng(1000 + i))
        oracle = ipopt.setdefault(obs.shape[0], IpoptNMPC(cfg, obs.shape[0]))
        oracle.prev_u = None  # from the rollout of the clipped u_ref
        ref = oracle.solve(x0, x_ref, u_ref, obs)
        cold = NonlinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
        assert cold.ok
        cold_ratio.append(cold.cost / ref)
        warm_ratio.append(warm.solve(x0, x_ref, u_ref, obs).cost / ref)
    for ratio in (np.array(cold_ratio), np.array(warm_ratio)):
        assert np.mean(ratio <= 1.001) >= 0.92, np.round(ratio, 3)
        assert ratio.max() <= 1.5, np.round(ratio, 3)
