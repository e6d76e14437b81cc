"""Action <-> command mapping and bad-input handling."""

from __future__ import annotations

import numpy as np
import pytest

import soccer_env
from soccer_env.config import RobotConfig
from soccer_env.envs.actions import action_to_command, command_to_action, stacked_commands

CFG = RobotConfig()


def test_scaling_is_asymmetric_in_vx():
    assert action_to_command(np.array([1.0, 1.0, 1.0, 1.0]), CFG).tolist() == [2.0, 0.6, 2.0, 1.0]
    assert action_to_command(np.array([-1.0, -1.0, -1.0, -1.0]), CFG).tolist() == [
        -0.6,
        -0.6,
        -2.0,
        0.0,
    ]
    np.testing.assert_allclose(action_to_command(np.array([-0.5, 0, 0, 0]), CFG), [-0.3, 0, 0, 0])
    np.testing.assert_allclose(action_to_command(np.array([0.5, 0, 0, 0]), CFG), [1.0, 0, 0, 0])


def test_out_of_range_actions_are_clipped():
    np.testing.assert_allclose(
        action_to_command(np.array([7.0, -3.0, 2.0, 0.0]), CFG), [2.0, -0.6, 2.0, 0.0]
    )


def test_roundtrip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        a = rng.uniform(-1, 1, 4).astype(np.float32)
        a[3] = 1.0 if a[3] > 0 else -1.0
        back = command_to_action(action_to_command(a, CFG), CFG)
        np.testing.assert_allclose(back, a, atol=1e-6)
    assert command_to_action(np.array([9.0, 0.0, 0.0]), CFG)[0] == 1.0


@pytest.fixture
def env():
    e = soccer_env.parallel_env(task="match")
    e.reset(seed=0)
    return e


def ok(e):
    return {a: np.zeros(4, np.float32) for a in e.agents}


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        (np.array([np.nan, 0, 0, 0]), "agent 'blue_1' contains NaN or inf"),
        (np.array([np.inf, 0, 0, 0]), "agent 'blue_1' contains NaN or inf"),
        (np.zeros(3), "agent 'blue_1' must have shape (4,)"),
        ("fast", "agent 'blue_1' is not numeric"),
    ],
)
def test_bad_action_values_name_agent_and_problem(env, value, needle):
    acts = ok(env)
    acts["blue_1"] = value
    with pytest.raises(ValueError) as err:
        env.step(acts)
    assert needle in str(err.value)


def test_unknown_and_missing_agents(env):
    acts = ok(env)
    acts["green_0"] = np.zeros(4)
    with pytest.raises(ValueError, match="unknown or inactive agent 'green_0'"):
        env.step(acts)
    acts = ok(env)
    del acts["red_1"]
    with pytest.raises(ValueError, match="missing action for agent 'red_1'"):
        env.step(acts)


def test_stacked_commands_equal_per_agent_conversion():
    # The batched hot path must give action_to_command's values bit for bit, for every kind of
    # input the per-agent path accepts (float32/float64 arrays, lists, out of range, -0.0).
    rng = np.random.default_rng(4)
    live = ["blue_0", "blue_1", "red_0"]
    for _ in range(200):
        acts = {
            a: rng.uniform(-1.5, 1.5, 4).astype(rng.choice([np.float32, np.float64])) for a in live
        }
        acts["red_0"] = [-0.0, 0.0, 3.0, -2.0]
        got = stacked_commands(acts, live, CFG)
        want = [action_to_command(acts[a], CFG).tolist() for a in live]
        assert got == want
    assert stacked_commands({}, [], CFG) == []


@pytest.mark.parametrize(
    ("value", "needle"),
    [
        (np.array([0.0, 0.0, -np.inf, 0.0]), "agent 'red_0' contains NaN or inf"),
        (np.zeros((4, 1)), "agent 'red_0' must have shape (4,)"),
        ([[0.0, 1.0], [0.0, 1.0]], "agent 'red_0' must have shape (4,)"),
        (None, "agent 'red_0'"),
    ],
)
def test_stacked_commands_fall_back_to_named_errors(value, needle):
    live = ["blue_0", "red_0"]
    acts = {"blue_0": np.zeros(4), "red_0": value}
    with pytest.raises(ValueError) as err:
        stacked_commands(acts, live, CFG)
    assert needle in str(err.value)
