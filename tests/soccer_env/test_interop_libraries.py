"""Each example in examples/ at tiny scale: the paths users take to RL libraries (issue 15).

CleanRL-style PPO on ``gymnasium.make_vec``, SuperSuit + SB3, TorchRL and Tianshou run on every
CI run: their packages are in the ``interop`` extra, which ``all`` includes, so the import guards
below skip only in a venv without it (``scripts/ci_floors.sh``'s core-only venv). RLlib pins
gymnasium 1.2.2 and lives in its own venv (the ``rllib`` extra, not in ``all``): its test runs
only where RLlib imports.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _example(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def test_cleanrl_ppo_on_make_vec():
    ex = _example("cleanrl_make_vec")
    stats = ex.main(ex.Args(total_timesteps=128, num_steps=64, update_epochs=1))
    assert stats["episodes"] >= 0 and stats["successes"] <= stats["episodes"]


def test_supersuit_and_sb3_on_the_match():
    pytest.importorskip("supersuit")
    steps, action_shape = _example("supersuit_sb3").main(total_timesteps=128, copies=1)
    assert steps >= 128
    assert action_shape == (4, 4)  # one slot per robot of the 2 v 2 match


def test_torchrl_pettingzoo_wrapper_rollout():
    pytest.importorskip("torchrl")
    rollout = _example("torchrl_rollout").main(steps=5)
    assert rollout.batch_size[0] == 5
    # TensorDict iterates over its batch dimension: the keys need .keys()
    keys = rollout.keys()
    group = next(k for k in keys if k not in ("state", "done", "terminated", "next"))
    assert rollout[group, "info", "est_obstacles"].shape[-2:] == (9, 3)


def test_rllib_ppo_one_iteration():
    pytest.importorskip("ray.rllib.algorithms.ppo")  # the rllib extra: its own venv
    result = _example("rllib_ppo").main(iterations=1, batch=128)
    assert result.get("num_env_steps_sampled_lifetime", 0) >= 128


def test_tianshou_ppo_with_its_nan_check_on():
    pytest.importorskip("tianshou")
    stats, buffer = _example("tianshou_ppo").main(total_steps=512, num_envs=2)
    assert stats.train_step >= 512  # one collect of 256 steps per env, then one update
    assert buffer.info.est_obstacles.shape[1:] == (11, 3)  # crowded_ball: 7 bodies + 4 slots
    assert buffer.info.est_ball_known.dtype == bool  # stored as numbers, not Python objects
