"""Conformance: PettingZoo's and Gymnasium's/SB3's own checkers, pickling."""

from __future__ import annotations

import os
import pickle
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
    state_test,
)

import soccer_env
from soccer_env import soccer_v0

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


@pytest.mark.parametrize("perception", [None, "default"])
@pytest.mark.parametrize("task", ["gotoball", "match"])
def test_parallel_api(task, perception):
    parallel_api_test(soccer_env.parallel_env(task=task, perception=perception), num_cycles=300)


@pytest.mark.parametrize("perception", [None, "high"])
def test_parallel_seed(perception):
    parallel_seed_test(
        lambda: soccer_env.parallel_env(task="match", perception=perception), num_cycles=100
    )


def test_aec_api():
    api_test(soccer_env.env(task="match"), num_cycles=30)


def test_render():
    def make(render_mode=None):
        return soccer_env.env(task="match", render_mode=render_mode)

    render_test(make)


@pytest.mark.parametrize("perception", [None, "default"])
@pytest.mark.parametrize("env_id", soccer_env.GYM_IDS)
def test_gymnasium_checker(env_id, perception):
    env = gymnasium.make(env_id, perception=perception)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning is a failure
        gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("perception", [None, "default"])
@pytest.mark.parametrize("env_id", soccer_env.GYM_IDS)
def test_sb3_checker(env_id, perception):
    # Skipped only where stable-baselines3 is absent: the floors venv (scripts/ci_floors.sh),
    # which has the core dependencies alone.
    sb3_check_env = pytest.importorskip("stable_baselines3.common.env_checker").check_env
    env = gymnasium.make(env_id, perception=perception)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning is a failure
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_registered_ids_build_with_kwargs():
    env = gymnasium.make("soccer_env/GoToBall-v0", scenario="paper_fig10")
    obs, _info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert env.unwrapped.par.scenario.name == "paper_fig10"
    with pytest.raises(ValueError, match="Did you mean"):
        gymnasium.make("soccer_env/Match-v0", robott={})


def test_env_pickles_mid_episode_and_continues_identically():
    env = soccer_env.parallel_env(task="match")
    env.reset(seed=5)
    rng = np.random.default_rng(0)
    acts = [{a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents} for _ in range(20)]
    for a in acts[:10]:
        env.step(a)
    clone = pickle.loads(pickle.dumps(env))
    for a in acts[10:]:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
    for agent in o1:
        np.testing.assert_allclose(o1[agent], o2[agent], atol=1e-6)
        assert r1[agent] == pytest.approx(r2[agent], abs=1e-6)


def test_gym_env_pickles():
    env = gymnasium.make("soccer_env/GoToBall-v0")
    env.reset(seed=0)
    env2 = pickle.loads(pickle.dumps(env))
    a = np.zeros(4, np.float32)
    np.testing.assert_allclose(env.step(a)[0], env2.step(a)[0], atol=1e-6)


@pytest.mark.parametrize("info_mode", ["vector", "full"])
def test_aec_seed(info_mode):
    seed_test(
        lambda: soccer_env.env(scenario="match_default", perception="default", info_mode=info_mode),
        num_cycles=60,
    )


def test_parallel_seed_with_people_coming_and_going():
    parallel_seed_test(
        lambda: soccer_env.parallel_env(scenario="crowded_ball", perception="default"),
        num_cycles=100,
    )


def test_state_and_state_space():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # e.g. PettingZoo's warning on infinite bounds
        state_test(soccer_env.env(task="match"), soccer_env.parallel_env(task="match"))
    env = soccer_env.parallel_env(scenario="crowded_ball")
    env.reset(seed=0)
    assert env.state_space.contains(env.state())


def test_max_cycles():
    max_cycles_test(soccer_v0)


@pytest.mark.parametrize("scenario", ["match_default", "crowded_ball"])
def test_parallel_api_in_vector_and_full_info(scenario):
    for mode in ("vector", "full"):
        env = soccer_env.parallel_env(scenario=scenario, perception="default", info_mode=mode)
        parallel_api_test(env, num_cycles=100)
