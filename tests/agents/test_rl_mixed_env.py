"""``generalisation+PRESET[@share]``: family instances and library-like scenes in one training
env, in the asked proportion, replayable, with the validation split for model selection."""

from __future__ import annotations

import numpy as np
import pytest

from agents.rl.config import TrainConfig
from agents.rl.envs import make_single_env
from agents.rl.family_env import FamilyMixture
from agents.rl.mixed_env import SceneMixture, parse_mixture


def test_parse_mixture():
    assert parse_mixture("generalisation") is None
    assert parse_mixture("generalisation+rl_mix") == ("generalisation", "rl_mix", 0.25)
    assert parse_mixture("generalisation:crowd+rl_crowd@0.5") == (
        "generalisation:crowd",
        "rl_crowd",
        0.5,
    )
    for bad, message in [
        ("rl_mix+generalisation", "a mixture is"),
        ("generalisation+rl_mix@x", "must be a number"),
        ("generalisation+rl_mix@1.0", r"in \(0, 1\)"),
    ]:
        with pytest.raises(ValueError, match=message):
            parse_mixture(bad)


def _sources(env: SceneMixture, seed: int, n: int) -> list[bool]:
    out = []
    env.reset(seed=seed)
    out.append(env._current is env.second)
    for _ in range(n - 1):
        env.reset()
        out.append(env._current is env.second)
    return out


def test_mixture_draws_both_sources_in_proportion_and_replays():
    cfg = TrainConfig(scenario="generalisation+rl_mix@0.3", perception=None)
    env = make_single_env(cfg)
    assert isinstance(env, SceneMixture) and isinstance(env.first, FamilyMixture)
    assert env.first.split == "train"
    picks = _sources(env, 0, 200)
    assert 0.2 < np.mean(picks) < 0.4
    assert picks == _sources(env, 0, 200)  # same seed, same draws
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    evaluation = make_single_env(cfg, eval_env=True)
    assert evaluation.first.split == "validation"
