"""The shield's keep-out memory (session 7): standing bodies out of view are kept for seconds and
dropped when their place is seen empty, walking ones move on at their velocity, stale perception
rows continue their tracks; and in the env a body the robot has turned its back on is not hit,
where the baseline memory forgot it and was."""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np

import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from agents.base import Controller
from agents.baseline.actions import ActionMapper
from agents.shield import SafetyShield
from agents.shield.backup import min_clearance
from agents.shield.memory import TrackMemory
from soccer_env.perception import PerceptionConfig
from soccer_env.scenarios import scenario_from_dict

FOV = math.radians(90.0)


def memory(**kw: float) -> TrackMemory:
    args = dict(
        static_horizon=10.0,
        moving_horizon=1.5,
        predict_horizon=1.0,
        static_growth=0.02,
        moving_growth=0.2,
        max_growth=0.2,
        fov=FOV,
        view_range=6.0,
    )
    args.update(kw)
    return TrackMemory(**args)  # type: ignore[arg-type]


FACING_X = np.array([0.0, 0.0, 0.0])
FACING_BACK = np.array([0.0, 0.0, math.pi])  # the body at +x is behind


def test_a_standing_body_out_of_view_is_kept_for_the_static_horizon_with_capped_growth():
    mem = memory(max_growth=0.1)
    mem(np.array([[1.5, 0.0, 0.3]]), FACING_X, 0.0, np.zeros((1, 2)), np.zeros(1))
    out = mem(None, FACING_BACK, 3.0)
    assert out.shape == (1, 3)
    np.testing.assert_allclose(out[0], [1.5, 0.0, 0.3 + 0.06])  # 0.02 m/s x 3 s
    out = mem(None, FACING_BACK, 8.0)  # 8 s unseen: the baseline memory (3 s) forgot it
    np.testing.assert_allclose(out[0], [1.5, 0.0, 0.3 + 0.1])  # capped at max_growth
    assert mem(None, FACING_BACK, 10.5).shape == (0, 3)  # past the static horizon


def test_a_track_whose_place_is_seen_empty_is_dropped():
    mem = memory()
    mem(np.array([[1.5, 0.0, 0.3]]), FACING_X, 0.0, np.zeros((1, 2)), np.zeros(1))
    assert mem(None, FACING_BACK, 1.0).shape == (1, 3)
    assert mem(None, FACING_X, 1.05).shape == (0, 3)  # in view, nothing reported there


def test_a_walking_body_moves_on_at_its_velocity_then_stands_and_expires():
    mem = memory()
    v = np.array([[0.0, 1.2]])
    mem(np.array([[1.0, 0.0, 0.3]]), FACING_X, 0.0, v, np.zeros(1))
    out = mem(None, FACING_BACK, 0.5)
    np.testing.assert_allclose(out[0], [1.0, 0.6, 0.3 + 0.1])
    np.testing.assert_allclose(mem.velocities, v)
    out = mem(None, FACING_BACK, 1.4)
    np.testing.assert_allclose(out[0, :2], [1.0, 1.2])  # moved on for predict_horizon only
    assert mem(None, FACING_BACK, 1.6).shape == (0, 3)  # past the moving horizon


def test_a_standing_bodys_velocity_noise_is_not_integrated():
    mem = memory()
    mem(np.array([[1.0, 0.0, 0.3]]), FACING_X, 0.0, np.array([[0.3, -0.2]]), np.zeros(1))
    out = mem(None, FACING_BACK, 5.0)
    np.testing.assert_allclose(out[0, :2], [1.0, 0.0])
    assert not np.any(mem.velocities)


def test_a_stale_perception_row_continues_its_track_with_the_tracks_velocity():
    mem = memory()
    mem(np.array([[1.0, 0.0, 0.3]]), FACING_X, 0.0, np.array([[0.0, 1.0]]), np.zeros(1))
    # The perception reports it 0.3 s later where it was last seen, velocity 0, radius inflated.
    out = mem(np.array([[1.0, 0.0, 0.39]]), FACING_BACK, 0.3, np.zeros((1, 2)), np.array([0.3]))
    assert out.shape == (1, 3)  # one body, not a standing phantom beside the track
    np.testing.assert_allclose(out[0, :2], [1.0, 0.3])
    np.testing.assert_allclose(mem.velocities, [[0.0, 1.0]])


def test_an_unknown_stale_row_starts_a_standing_track_seen_age_ago():
    mem = memory()
    out = mem(np.array([[2.0, 0.0, 0.4]]), FACING_BACK, 1.0, np.zeros((1, 2)), np.array([0.4]))
    np.testing.assert_allclose(out[0], [2.0, 0.0, 0.4 + 0.02 * 0.4])


def test_moving_circles_in_the_clearance_check():
    # A body 2 m ahead walking at the robot at 1 m/s; the robot stands still.
    x0, u = np.zeros(3), np.zeros((5, 3))
    circle = np.array([[2.0, 0.0, 0.7]])
    assert min_clearance(x0, u, 0.2, circle) == 2.0 - 0.7
    c = min_clearance(x0, u, 0.2, circle, np.array([[-1.0, 0.0]]), 0.6)
    assert abs(c - (2.0 - 0.6 - 0.7)) < 1e-12  # it moves for 0.6 s only


class TurnAndBack(Controller):
    """Looks at a person 1.4 m ahead, turns its back on them, waits, then walks backwards."""

    def __init__(self) -> None:
        self._map = ActionMapper(None)

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        self._map = ActionMapper(info.get("robot"))

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        t, heading = info["time"], info["estimate"]["pose"][2]
        if t < 0.5:
            return self._map(0.0, 0.0, 0.0)
        turn = math.remainder(math.pi - heading, 2 * math.pi)
        if t < 5.0 or abs(turn) > 0.05:
            return self._map(0.0, 0.0, 2.0 * turn)
        return self._map(-0.8, 0.0, 2.0 * turn)  # backwards, toward the person it saw at t=0


def backing_env() -> Any:
    sc = scenario_from_dict(
        {
            "name": "shield_behind",
            "robots": [{"team": "blue", "pose": [0.0, 0.0, 0.0]}],
            "humans": [{"position": [1.4, 0.0], "radius": 0.3}],
            "ball": [-5.0, 3.0],
            "time_limit": 9.0,
        }
    )
    return gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception=PerceptionConfig.scaled(0.0),  # noise-free, but the 90 degree camera
        disable_env_checker=True,
        info_mode="full",
    )


def episode(ctrl: Controller) -> dict[str, Any]:
    env = backing_env()
    obs, info = env.reset(seed=0)
    ctrl.reset(0, info)
    while True:
        obs, _, term, trunc, info = env.step(ctrl.act(obs, info))
        if term or trunc:
            return info["episode_metrics"]


def test_a_body_behind_the_robot_seen_seconds_ago_is_not_hit_under_the_track_memory():
    assert episode(TurnAndBack())["collisions"] >= 1  # the test has teeth
    # The baseline memory forgot the person 3 s after it left the view: hit.
    old = SafetyShield(TurnAndBack(), {"memory_model": "baseline"})
    assert episode(old)["collisions"] >= 1
    shield = SafetyShield(TurnAndBack(), {"memory_model": "track"})
    m = episode(shield)
    assert m["collisions"] == 0
    assert shield.shield_metrics()["interventions"] > 0
