"""The controller registry and every registered controller through the Controller interface."""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
import pytest

import agents
import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from agents import Controller
from soccer_env.scenarios import get_scenario

BUILTIN = ["davg_lmpc", "davg_nmpc", "potential_field", "random", "straight_chaser"]


def short_env(name: str = "paper_fig10", limit: float = 1.5):
    sc = dataclasses.replace(get_scenario(name), time_limit=limit)
    return gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception="default",
        disable_env_checker=True,
        info_mode="full",
    )


def test_available_lists_the_builtin_names_and_the_sb3_pattern():
    names = agents.available()
    assert set(BUILTIN) <= set(names)
    assert "sb3:PATH" in names


@pytest.mark.parametrize("name", BUILTIN)
def test_every_registered_controller_runs_a_short_episode_through_the_interface(name):
    env = short_env()
    ctrl = agents.make(name)
    assert isinstance(ctrl, Controller) and ctrl.name == name
    obs, info = env.reset(seed=3)
    ctrl.reset(11, info)
    steps = 0
    while True:
        action = ctrl.act(obs, info)
        assert isinstance(action, np.ndarray) and action.shape == (4,)
        assert env.action_space.contains(action.astype(np.float32)), action
        obs, _, term, trunc, info = env.step(action)
        steps += 1
        if term or trunc:
            break
    assert steps == 30 and "episode_metrics" in info


def test_random_controller_is_reproducible_from_the_reset_seed():
    env = short_env()
    _, info = env.reset(seed=0)
    a, b = agents.make("random"), agents.make("random")
    a.reset(5, info)
    b.reset(5, info)
    seq_a = [a.act(None, info) for _ in range(5)]
    seq_b = [b.act(None, info) for _ in range(5)]
    np.testing.assert_array_equal(seq_a, seq_b)
    b.reset(6, info)
    assert not np.array_equal(seq_a[0], b.act(None, info))


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(ValueError, match="unknown controller 'davg_lmcp'") as err:
        agents.make("davg_lmcp")
    msg = str(err.value)
    assert "davg_lmpc" in msg and "straight_chaser" in msg and "sb3:PATH" in msg


def test_sb3_with_a_missing_model_path_is_a_clear_error(tmp_path):
    missing = tmp_path / "no_such_model.zip"
    with pytest.raises(ValueError, match=r"no_such_model|not installed"):
        agents.make(f"sb3:{missing}")
    with pytest.raises(ValueError, match="model path"):
        agents.make("sb3:")


class Still(Controller):
    def __init__(self, speed: float = 0.0) -> None:
        self.speed = speed

    def act(self, observation, info):
        return np.array([self.speed, 0.0, 0.0, -1.0], np.float32)


def test_register_a_user_controller_and_make_it_with_kwargs():
    agents.register("test_still", Still, overwrite=True)
    ctrl = agents.make("test_still", speed=0.25)
    assert isinstance(ctrl, Still) and ctrl.speed == 0.25 and ctrl.name == "test_still"
    assert "test_still" in agents.available()
    with pytest.raises(ValueError, match="already registered"):
        agents.register("test_still", Still)
    with pytest.raises(ValueError, match="sb3"):
        agents.register("sb3:x", Still)
    agents.register("test_not_a_controller", lambda: object(), overwrite=True)
    with pytest.raises(ValueError, match=r"not an agents\.Controller"):
        agents.make("test_not_a_controller")
