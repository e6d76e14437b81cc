"""Bounds on memory-sized parameters: refused at construction, naming the field and the range."""

from __future__ import annotations

import numpy as np
import pytest

import soccer_env
from soccer_env.config import EnvConfig, make_config
from soccer_env.perception.config import PerceptionConfig
from soccer_env.perception.model import NoisyPerception
from soccer_env.scenarios.spec import Scenario

# The documented bounds (soccer_env.config.MAX_OBS_BODIES, perception.config.MAX_LATENCY_STEPS and
# MAX_GHOST_RATE, scenarios.spec.MAX_ROBOTS and MAX_HUMANS), spelled out so a change is deliberate.
MAX_OBS_BODIES, MAX_LATENCY_STEPS, MAX_GHOST_RATE, MAX_ROBOTS, MAX_HUMANS = 64, 100, 100.0, 22, 64


def test_bounds_are_the_documented_ones():
    import soccer_env.config as env_config
    import soccer_env.perception.config as perception_config
    import soccer_env.scenarios.spec as spec

    assert env_config.MAX_OBS_BODIES == MAX_OBS_BODIES
    assert perception_config.MAX_LATENCY_STEPS == MAX_LATENCY_STEPS
    assert perception_config.MAX_GHOST_RATE == MAX_GHOST_RATE
    assert (spec.MAX_ROBOTS, spec.MAX_HUMANS) == (MAX_ROBOTS, MAX_HUMANS)


def test_latency_steps_is_bounded():
    assert PerceptionConfig(latency_steps=MAX_LATENCY_STEPS).latency_steps == MAX_LATENCY_STEPS
    for bad in (MAX_LATENCY_STEPS + 1, 10**6):
        with pytest.raises(ValueError, match=r"perception\.latency_steps: must be in \[0, 100\]"):
            PerceptionConfig(latency_steps=bad)
    with pytest.raises(ValueError, match="latency_steps"):  # before the env allocates anything
        soccer_env.parallel_env(perception={"latency_steps": 10**6})


def test_ghost_rate_is_bounded():
    assert PerceptionConfig(ghost_rate=MAX_GHOST_RATE).ghost_rate == MAX_GHOST_RATE
    with pytest.raises(ValueError, match=r"perception\.ghost_rate: must be in \[0, 100\]"):
        PerceptionConfig(ghost_rate=1e6)
    with pytest.raises(ValueError, match="ghost_rate"):
        PerceptionConfig.from_dict({"ghost_rate": 101.0})


def test_n_obs_bodies_is_an_int_in_range():
    assert EnvConfig(n_obs_bodies=np.int64(3)).n_obs_bodies == 3  # numpy ints are ints
    for bad in (True, MAX_OBS_BODIES + 1, 10**6, 2.0):
        with pytest.raises(ValueError, match=r"n_obs_bodies must be an int in \[0, 64\]"):
            make_config(n_obs_bodies=bad)


def test_scenario_body_counts_are_bounded():
    robot = {"team": "blue", "region": [-6.0, 6.0, -4.0, 4.0]}
    human = {"region": [-6.0, 6.0, -4.0, 4.0]}
    Scenario(name="full", robots=(robot,) * MAX_ROBOTS, humans=(human,) * MAX_HUMANS)
    with pytest.raises(ValueError, match=r"scenario\.robots must list at most 22, got 23"):
        Scenario(name="x", robots=(robot,) * (MAX_ROBOTS + 1))
    with pytest.raises(ValueError, match=r"scenario\.humans must list at most 64, got 1000"):
        Scenario(name="x", robots=(robot,), humans=(human,) * 1000)


class _NoSpawn:
    """A generator-like object without ``spawn`` (as numpy < 1.25's Generator)."""

    def __init__(self, seed: int) -> None:
        self._g = np.random.default_rng(seed)

    def __getattr__(self, name):
        if name == "spawn":
            raise AttributeError(name)
        return getattr(self._g, name)


def test_perception_reset_falls_back_when_rng_cannot_spawn():
    env = soccer_env.parallel_env(perception="default")
    env.reset(seed=0)
    state = env.unwrapped._state
    model = NoisyPerception(PerceptionConfig(), dt=0.05)
    model.reset(state, _NoSpawn(1))  # the AttributeError used to escape the fallback
    percepts = model.perceive(state)
    assert len(percepts) == state.n_robots
