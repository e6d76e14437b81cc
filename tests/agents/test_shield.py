"""The cf-MPC safety shield (issue 14): it changes a proposal that would hit a body and keeps the
body unhit, passes a safe proposal bit-identically, solves the QP it claims (cvxpy oracle), falls
back on a solver failure, and reports its metrics through the registry and the evaluation."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import agents
import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from agents.base import Controller
from agents.baseline.actions import ActionMapper
from agents.shield import SafetyShield, ShieldConfig
from agents.shield.backup import tangent_points
from agents.shield.filter_qp import FilterQP, reachable_bounds
from planners.models import jacobian_entries, rollout
from planners.mpc import MPCConfig, MPCStatus
from soccer_env.envs.safety_cost import step_costs
from soccer_env.scenarios import scenario_from_dict


class Forward(Controller):
    """Walks straight ahead at ``speed`` m/s, whatever is in the way."""

    def __init__(self, speed: float = 1.6) -> None:
        self.speed = speed
        self._map = ActionMapper(None)

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        self._map = ActionMapper(info.get("robot"))

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self._map(self.speed, 0.0, 0.0)


class Broken(Controller):
    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        raise RuntimeError("policy crashed")


def wall_env(time_limit: float = 3.0) -> Any:
    """A person standing 2.5 m ahead of the robot, the ball behind them; ground truth."""
    sc = scenario_from_dict(
        {
            "name": "shield_wall",
            "robots": [{"team": "blue", "pose": [-3.0, 0.0, 0.0]}],
            "humans": [{"position": [-0.5, 0.0], "radius": 0.4}],
            "ball": [2.0, 0.0],
            "time_limit": time_limit,
        }
    )
    return gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception="none",
        disable_env_checker=True,
        info_mode="full",
    )


def run(ctrl: Controller, env: Any) -> tuple[dict[str, Any], list[float]]:
    obs, info = env.reset(seed=0)
    ctrl.reset(0, info)
    costs = []
    while True:
        obs, _, term, trunc, info = env.step(ctrl.act(obs, info))
        costs.append(info["cost"])
        if term or trunc:
            return info["episode_metrics"], costs


def test_a_proposal_driving_into_a_body_is_changed_and_the_body_is_not_hit():
    env = wall_env()
    bare, bare_costs = run(Forward(), env)
    assert bare["collisions"] >= 1 and max(bare_costs) >= 1.0  # the test has teeth
    shield = SafetyShield(Forward())
    shielded, costs = run(shield, env)
    assert shielded["collisions"] == 0
    assert shielded["min_clearance"] > 0.0
    m = shield.shield_metrics()
    assert m["interventions"] > 0 and m["qp_failures"] == 0 and m["errors"] == 0
    assert max(costs) < 1.0  # no new collision on any step


def test_a_safe_proposal_passes_bit_identically():
    env = wall_env(time_limit=1.0)
    obs, info = env.reset(seed=0)
    inner = Forward(speed=0.3)  # slow: a stop always exists within the horizon
    shield = SafetyShield(Forward(speed=0.3))
    shield.reset(0, info)
    inner.reset(0, info)
    for _ in range(10):
        proposal = inner.act(obs, info)
        out = shield.act(obs, info)
        assert out.dtype == proposal.dtype and out.tobytes() == proposal.tobytes()
        obs, _, _, _, info = env.step(out)
    assert shield.shield_metrics()["interventions"] == 0


def test_the_filter_qp_agrees_with_a_cvxpy_formulation_of_the_same_problem():
    cp = pytest.importorskip("cvxpy")
    n, dt = 6, 0.2
    weights = np.array([1.0] + [0.1] * (n - 1))
    axis = np.array([1.0, 4.0, 0.25])
    cfg = MPCConfig(horizon=n, dt=dt, rho=1e3, osqp_eps_abs=1e-8, osqp_eps_rel=1e-8)
    qp = FilterQP(cfg, weights, axis)
    x0 = np.array([0.0, 0.0, 0.1])
    v = np.array([1.4, 0.0, 0.0])
    a_max = np.array([1.5, 1.0, 4.0])
    umin, umax = np.array(cfg.u_min), np.array(cfg.u_max)
    lo, hi = reachable_bounds(v, umin, umax, a_max, dt, n)
    u_p = np.array([1.6, 0.0, 0.2])
    nominal = np.clip(u_p, lo, hi)
    obs = np.array([[1.3, 0.2, 0.75], [0.6, -1.0, 0.6]])
    sol = qp.filter(x0, nominal[0], nominal, obs, lo, hi)
    assert sol.status is MPCStatus.SOLVED

    # Literal formulation: linearised dynamics about the nominal, half-planes facing x0.
    xr = tangent_points(x0, rollout(x0, nominal, dt))
    a02, a12, b5 = jacobian_entries(xr[:n], nominal, dt)
    X = cp.Variable((n + 1, 3))
    U = cp.Variable((n, 3))
    d = cp.Variable(len(obs))
    cons = [X[0] == x0, d >= 0, lo <= U, hi >= U]
    for k in range(n):
        a = np.eye(3)
        a[0, 2], a[1, 2] = a02[k], a12[k]
        b = np.array([[b5[k, 0], b5[k, 1], 0], [b5[k, 2], b5[k, 3], 0], [0, 0, b5[k, 4]]])
        cons.append(X[k + 1] == a @ X[k] + b @ U[k] - (a - np.eye(3)) @ xr[k])
        for j, (ox, oy, r) in enumerate(obs):
            nrm = (xr[k + 1, :2] - [ox, oy]) / np.hypot(*(xr[k + 1, :2] - [ox, oy]))
            cons.append(nrm @ (X[k + 1, :2] - np.array([ox, oy])) >= r - d[j])
    cost = sum(
        weights[k] * cp.sum(cp.multiply(axis, cp.square(U[k] - nominal[0]))) for k in range(n)
    )
    prob = cp.Problem(cp.Minimize(cost + 1e3 * cp.sum_squares(d)), cons)
    prob.solve()
    assert prob.status == "optimal"
    np.testing.assert_allclose(sol.u, U.value, atol=2e-3)
    np.testing.assert_allclose(sol.slack, d.value, atol=2e-3)
    assert not np.allclose(sol.u[0], nominal[0], atol=1e-2)  # the filter did act here


def test_a_forced_solver_failure_gives_the_safer_of_proposal_and_braking():
    env = wall_env()
    shield = SafetyShield(Forward())
    obs, info = env.reset(seed=0)
    shield.reset(0, info)
    assert shield.qp is not None
    shield.qp._qp_solve = lambda: (None, 4000, None, False)  # what OSQP gives on a failure
    statuses, costs = [], []
    for _ in range(60):
        obs, _, _, _, info = env.step(shield.act(obs, info))
        statuses.append(shield.status)
        costs.append(info["cost"])
    m = shield.shield_metrics()
    assert m["qp_failures"] > 0 and m["errors"] == 0
    assert "fallback_braking" in statuses
    assert max(costs) < 1.0  # braking from far enough out: no collision


def test_an_exception_in_the_wrapped_controller_brakes_instead_of_raising():
    env = wall_env(time_limit=0.5)
    shield = SafetyShield(Broken())
    obs, info = env.reset(seed=0)
    shield.reset(0, info)
    out = shield.act(obs, info)
    assert np.all(out[:3] == 0.0) and shield.status == "error_braking"
    assert shield.shield_metrics()["errors"] == 1


def test_registry_builds_shielded_controllers_and_checks_their_options():
    ctrl = agents.make("shield:straight_chaser", speed_fraction=0.5, shield={"margin": 0.2})
    assert isinstance(ctrl, SafetyShield) and ctrl.name == "shield:straight_chaser"
    assert ctrl.inner.speed_fraction == 0.5 and ctrl.config.margin == 0.2
    assert "shield:NAME" in agents.available()
    with pytest.raises(ValueError, match="Did you mean 'margin'"):
        agents.make("shield:straight_chaser", shield={"margn": 0.2})
    with pytest.raises(ValueError, match="needs a controller name"):
        agents.make("shield:")
    with pytest.raises(ValueError, match="unknown controller"):
        agents.make("shield:no_such_controller")
    with pytest.raises(ValueError, match="horizon"):
        ShieldConfig(horizon=1)
    with pytest.raises(ValueError, match="axis_weight"):
        ShieldConfig(axis_weight=(1.0, 0.0, 1.0))


def test_shield_metrics_reach_the_evaluation_records():
    from agents.evaluation.episode import ControllerSpec, EpisodeRunner, EpisodeTask, RunSettings

    runner = EpisodeRunner(RunSettings(time_limit=1.0))
    rec = runner.run(EpisodeTask(ControllerSpec.parse("shield:straight_chaser"), "paper_fig10", 0))
    assert rec["status"] == "ok", rec.get("error")
    s = rec["shield"]
    assert s["ticks"] == rec["steps"]
    for key in ("intervention_rate", "command_change_mean", "command_change_max", "qp_failures"):
        assert key in s
    assert rec["controller_stats"]["shield"]["ticks"] == rec["steps"]


def test_the_safety_cost_is_one_per_new_collision_plus_the_clearance_term():
    cost = step_costs([0, 1, 0, 2], np.array([1.0, 0.0, 0.05, np.inf]))
    np.testing.assert_allclose(cost, [0.0, 2.0, 0.5, 1.0])
    env = wall_env(time_limit=0.2)
    _, info = env.reset(seed=0)
    assert info["cost"] == 0.0
    _, _, _, _, info = env.step(np.zeros(4, np.float32))
    assert info["cost"] == 0.0  # 2.1 m from the person: far outside the band


def test_walls_are_keep_out_rows_too():
    sc = scenario_from_dict(
        {
            "name": "shield_to_wall",
            "robots": [{"team": "blue", "pose": [5.0, 0.0, 0.0]}],
            "ball": [-5.0, 0.0],
            "time_limit": 3.0,
        }
    )
    env = gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception="none",
        disable_env_checker=True,
        info_mode="full",
    )
    assert run(Forward(), env)[0]["collisions_by_type"]["wall"] >= 1
    metrics, _ = run(SafetyShield(Forward()), env)
    assert metrics["collisions"] == 0
    assert run(SafetyShield(Forward(), {"walls": None}), env)[0]["collisions"] >= 1


def test_the_summary_and_report_carry_the_shield_metrics():
    from agents.evaluation.report import shield_table
    from agents.evaluation.summary import summarize

    def rec(episode: int, controller: str, shield: dict | None) -> dict[str, Any]:
        metrics = {"collisions": 0, "success": True, "time_to_ball": 3.0, "path_length": 4.0}
        r = {"type": "episode", "controller": controller, "scenario": "s", "episode": episode}
        r |= {"status": "ok", "metrics": metrics, "time_limit": 10.0}
        return r | ({"shield": shield} if shield else {})

    s = {"intervention_rate": 0.2, "command_change_mean": 0.1, "command_change_max": 0.8}
    records = [rec(e, "shield:x", s | {"qp_failures": e}) for e in range(3)]
    records += [rec(e, "x", None) for e in range(3)]
    rows = summarize(records)
    shielded = next(r for r in rows if r["controller"] == "shield:x")
    assert shielded["shield_intervention_rate"].value == pytest.approx(0.2)
    assert shielded["shield_qp_failures"].value == pytest.approx(1.0)
    assert "shield_intervention_rate" not in next(r for r in rows if r["controller"] == "x")
    table = shield_table(rows)
    assert "| shield:x | s | 0.20" in table and "| x |" not in table


def test_memory_stale_reaches_the_shields_obstacle_memory():
    plain = agents.make("shield:straight_chaser")
    stale = agents.make("shield:straight_chaser", shield_memory_stale=True)
    assert isinstance(plain, SafetyShield) and isinstance(stale, SafetyShield)
    assert not plain._memory.stale_rows and stale._memory.stale_rows
    with pytest.raises(ValueError, match="memory_stale must be a bool"):
        ShieldConfig(memory_stale=1)  # type: ignore[arg-type]
