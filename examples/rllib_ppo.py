"""RLlib multi-agent PPO on the 2 v 2 match through ``ParallelPettingZooEnv``, one shared policy.

RLlib 2.61 pins ``gymnasium==1.2.2``: install it in a venv of its own (``pip install -e
".[rllib]"``). Run ``python examples/rllib_ppo.py --help``; the test suite runs one training
iteration where RLlib is installed.
"""

from __future__ import annotations

import argparse

from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

import soccer_env


def make_env(config: dict) -> ParallelPettingZooEnv:
    par = soccer_env.parallel_env(
        scenario="match_default", task={"time_limit": float(config.get("time_limit", 5.0))}
    )
    return ParallelPettingZooEnv(par)


def main(iterations: int = 1, batch: int = 256, seed: int = 0) -> dict:
    register_env("soccer_match", make_env)
    config = (
        PPOConfig()
        .environment("soccer_match", env_config={"time_limit": 5.0})
        .env_runners(num_env_runners=0)
        .multi_agent(policies={"shared"}, policy_mapping_fn=lambda agent_id, *a, **k: "shared")
        .training(train_batch_size=batch, minibatch_size=64, num_epochs=1)
        .debugging(seed=seed)
    )
    algo = config.build_algo()
    try:
        for _ in range(iterations):
            result = algo.train()
    finally:
        algo.stop()
    steps = result.get("num_env_steps_sampled_lifetime")
    print(f"RLlib PPO: {iterations} iteration(s), {steps} env steps")
    return result


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=1)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    main(a.iterations, a.batch, a.seed)
