"""The shield's recovery (session 7): on a QP failure a robot inside a keep-out circle steps out
(the escape candidate) instead of stopping where it is; backing is capped with ``blind_speed``."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from agents.shield import SafetyShield
from agents.shield.backup import escape
from soccer_env.envs.actions import action_to_command
from soccer_env.scenarios import scenario_from_dict
from tests.agents.test_shield import Forward

BOX = (np.array([-0.6, -0.6, -2.0]), np.array([2.0, 0.6, 2.0]))


def test_escape_removes_the_inward_component_and_pushes_out_by_the_depth():
    x0 = np.zeros(3)
    inside = np.array([[0.5, 0.0, 0.7]])  # 0.2 m inside, centre ahead
    u = escape(x0, np.array([1.0, 0.3, 0.5]), inside, 0.05, 2.0, *BOX)
    np.testing.assert_allclose(u, [-0.4, 0.3, 0.5])  # forward removed, 2/s x 0.2 m back
    far = np.array([[3.0, 0.0, 0.7]])
    np.testing.assert_allclose(
        escape(x0, np.array([1.0, 0.3, 0.5]), far, 0.05, 2.0, *BOX), [1.0, 0.3, 0.5]
    )


def test_escape_works_in_the_world_frame_of_a_turned_robot():
    x0 = np.array([0.0, 0.0, np.pi / 2])  # facing +y
    edge = np.array([[0.0, 1.0, 1.0]])  # the robot on the edge of a circle ahead
    u = escape(x0, np.array([1.0, 0.0, 0.0]), edge, 0.05, 2.0, *BOX)
    np.testing.assert_allclose(u, [0.0, 0.0, 0.0], atol=1e-12)


def close_env() -> Any:
    """A person 0.05 m (edge to edge) ahead of the robot: inside the keep-out circle."""
    sc = scenario_from_dict(
        {
            "name": "shield_inside",
            "robots": [{"team": "blue", "pose": [0.0, 0.0, 0.0]}],
            "humans": [{"position": [0.65, 0.0], "radius": 0.3}],
            "ball": [-4.0, 2.0],
            "time_limit": 3.0,
        }
    )
    return gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception="none",
        disable_env_checker=True,
        info_mode="full",
    )


def gap_after(shield: SafetyShield, ticks: int = 30) -> tuple[float, list[str]]:
    env = close_env()
    obs, info = env.reset(seed=0)
    shield.reset(0, info)
    assert shield.qp is not None
    shield.qp._qp_solve = lambda: (None, 1000, None, False)  # OSQP's iteration limit
    statuses = []
    for _ in range(ticks):
        obs, _, _, _, info = env.step(shield.act(obs, info))
        statuses.append(shield.status)
    pose, body = info["truth"]["pose"], info["truth"]["obstacles"][0]
    return float(np.hypot(*(pose[:2] - body[:2])) - body[2] - 0.3), statuses


def test_on_a_qp_failure_a_robot_inside_a_circle_steps_out():
    stuck, st_old = gap_after(SafetyShield(Forward(0.5), {"escape_push": None}))
    out, st_new = gap_after(SafetyShield(Forward(0.5)))
    assert "fallback_escape" in st_new and "fallback_escape" not in st_old
    assert stuck <= 0.05 + 1e-6  # braking leaves it where it was, 3.4 cm inside its circle
    assert out > 0.07  # the escape moved it out to (nearly) the circle's edge at 0.084 m


def test_blind_speed_caps_backing_and_counts_it_as_an_intervention():
    env = close_env()
    obs, info = env.reset(seed=0)
    shield = SafetyShield(Forward(-0.5), {"blind_speed": 0.15})
    shield.reset(0, info)
    out = shield.act(obs, info)
    robot = shield._mapper.robot
    assert abs(action_to_command(out, robot)[0] + 0.15) < 1e-6
    assert shield.shield_metrics()["interventions"] == 1
    plain = SafetyShield(Forward(-0.5))
    plain.reset(0, info)
    assert abs(action_to_command(plain.act(obs, info), robot)[0] + 0.5) < 1e-6


def test_the_session_7_options_are_validated():
    from agents.shield import ShieldConfig

    for bad, match in (
        ({"escape_push": 0.0}, "escape_push must be None or a finite number > 0"),
        ({"blind_speed": -0.1}, "blind_speed must be None or a finite number >= 0"),
        ({"memory_model": "tracks"}, "memory_model must be one of"),
        ({"track_static_memory": -1.0}, "track_static_memory must be a finite number >= 0"),
        ({"velocity_horizon": float("nan")}, "velocity_horizon must be a finite number >= 0"),
    ):
        with pytest.raises(ValueError, match=match):
            ShieldConfig(**bad)  # type: ignore[arg-type]
    assert ShieldConfig(escape_push=None).escape_push is None
