"""Tianshou 2 PPO on ``soccer_env/GoToBall-v0`` with its own vector env and replay buffer.

Tianshou stores every ``info`` in its buffer and refuses ``None``, NaN and shapes that change
between steps: the env's default info (fixed shapes, numbers only, 0.0 plus a flag for a missing
value) goes in as it is, with the buffer's NaN check left on. Run
``python examples/tianshou_ppo.py --help``; the test suite runs it for a few thousand steps.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import torch
from tianshou.algorithm import PPO
from tianshou.algorithm.modelfree.reinforce import ProbabilisticActorPolicy
from tianshou.algorithm.optim import AdamOptimizerFactory
from tianshou.data import Collector, VectorReplayBuffer
from tianshou.env import DummyVectorEnv
from tianshou.trainer import OnPolicyTrainerParams
from tianshou.utils.net.common import Net
from tianshou.utils.net.continuous import ContinuousActorProbabilistic, ContinuousCritic
from torch.distributions import Independent, Normal

import soccer_env  # noqa: F401  (registers the Gymnasium ids)


def _make_env(scenario: str, perception: str):
    return lambda: gym.make("soccer_env/GoToBall-v0", scenario=scenario, perception=perception)


def main(total_steps: int = 2048, num_envs: int = 2, seed: int = 0, scenario: str = "crowded_ball"):
    torch.manual_seed(seed)
    envs = DummyVectorEnv([_make_env(scenario, "default") for _ in range(num_envs)])
    envs.seed(seed)
    probe = gym.make("soccer_env/GoToBall-v0")
    obs_shape, act_space = probe.observation_space.shape, probe.action_space
    actor = ContinuousActorProbabilistic(
        preprocess_net=Net(state_shape=obs_shape, hidden_sizes=[64, 64]),
        action_shape=act_space.shape,
        unbounded=True,
    )
    critic = ContinuousCritic(preprocess_net=Net(state_shape=obs_shape, hidden_sizes=[64, 64]))

    def dist_fn(loc_scale: tuple[torch.Tensor, torch.Tensor]) -> Independent:
        loc, scale = loc_scale
        return Independent(Normal(loc, scale), 1)

    policy = ProbabilisticActorPolicy(
        actor=actor,
        dist_fn=dist_fn,
        action_space=act_space,
        action_scaling=False,  # the env's actions are already in [-1, 1]
        action_bound_method="clip",
    )
    algorithm = PPO(policy=policy, critic=critic, optim=AdamOptimizerFactory(lr=3e-4))
    steps_per_collect = 256 * num_envs
    collector = Collector(
        algorithm,
        envs,
        VectorReplayBuffer(steps_per_collect, num_envs),
        raise_on_nan_in_buffer=True,
    )
    collector.reset()
    stats = algorithm.run_training(
        OnPolicyTrainerParams(
            training_collector=collector,
            max_epochs=1,
            epoch_num_steps=total_steps,
            collection_step_num_env_steps=steps_per_collect,
            batch_size=256,
            update_step_num_repetitions=1,
            test_in_training=False,
            verbose=False,
            show_progress=False,
        )
    )
    buffered = collector.buffer
    envs.close()
    print(f"Tianshou PPO: {stats.timing.total_time:.1f} s, {stats.train_step} env steps")
    return stats, buffered


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-steps", type=int, default=2048)
    parser.add_argument("--num-envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    main(a.total_steps, a.num_envs, a.seed)
