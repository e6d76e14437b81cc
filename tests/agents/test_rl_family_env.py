"""Training on the generalisation benchmark: train split for learning, validation for selection."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.config import TrainConfig
from agents.rl.envs import make_single_env
from agents.rl.family_env import FamilyMixture, parse_families
from soccer_env.scenarios.families import family_names


def names(env: FamilyMixture, seed: int, n: int) -> list[str]:
    out = []
    env.reset(seed=seed)
    out.append(env.instance)
    for _ in range(n - 1):
        env.reset()
        out.append(env.instance)
    return out


def test_train_env_draws_train_instances_of_every_family():
    env = make_single_env(TrainConfig(scenario="generalisation", perception=None))
    assert isinstance(env, FamilyMixture) and env.split == "train"
    seen = names(env, 0, 120)
    assert all("-train-" in s for s in seen)
    assert {s.split("-")[0] for s in seen} == set(family_names())
    assert len(set(seen)) == len(seen)  # a fresh instance every episode
    assert names(env, 0, 5) == seen[:5]  # seeded: replays exactly
    env.close()


def test_eval_env_draws_a_fixed_validation_set_and_never_test():
    cfg = TrainConfig(scenario="generalisation:open_field,crowd", perception=None)
    env = make_single_env(cfg, eval_env=True)
    first = names(env, 10_000, 30)
    assert all("-validation-" in s for s in first)
    assert {s.split("-")[0] for s in first} == {"open_field", "crowd"}
    assert max(int(s.rsplit("-", 1)[1]) for s in first) < env.pool
    assert names(env, 10_000, 30) == first  # EvalCallback reseeds: the same episodes each time
    with pytest.raises(ValueError, match="'train' or 'validation'"):
        FamilyMixture("soccer_env/GoToBall-v0", ("crowd",), split="test")
    env.close()


def test_episodes_run_with_the_comparison_metrics():
    env = make_single_env(TrainConfig(scenario="generalisation:inside", perception="default"))
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    for _ in range(2000):
        obs, reward, terminated, truncated, info = env.step(
            rng.uniform(-1, 1, 4).astype(np.float32)
        )
        assert np.isfinite(reward)
        if terminated or truncated:
            assert "is_success" in info and "time_to_first_sight" in info["episode_metrics"]
            break
    else:
        pytest.fail("no episode ended within its 40 s limit")
    env.close()


def test_parse_families():
    assert parse_families("generalisation") == family_names()
    assert parse_families("generalisation:crowd, sudden") == ("crowd", "sudden")
    assert parse_families("rl_mix") is None
    with pytest.raises(ValueError, match="Did you mean 'crowd'"):
        parse_families("generalisation:crowds")
