"""SuperSuit + Stable-Baselines3 on the 2 v 2 match: one shared PPO policy for all four robots.

``pettingzoo_env_to_vec_env_v1`` needs every agent present on every step; in the match all four
robots play until the goal or the time limit ends the episode for all of them at once.
``concat_vec_envs_v1`` then copies the env: it is seeded through the vector env after the copy
(seeding before it would clone one seeded state into every copy). Run
``python examples/supersuit_sb3.py --help``; the test suite runs it with a tiny budget.
"""

from __future__ import annotations

import argparse

import supersuit as ss
from stable_baselines3 import PPO
from stable_baselines3.common.utils import set_random_seed

import soccer_env


def main(total_timesteps: int = 2048, copies: int = 2, time_limit: float = 5.0, seed: int = 0):
    par = soccer_env.parallel_env(scenario="match_default", task={"time_limit": time_limit})
    assert par.config.task.kind == "match"  # the scenario declares its task
    venv = ss.pettingzoo_env_to_vec_env_v1(par)
    venv = ss.concat_vec_envs_v1(venv, copies, num_cpus=0, base_class="stable_baselines3")
    # SB3's wrapper has no working seed(); the concatenated env seeds copy i with seed + i, and
    # the env's later unseeded resets continue that seeded stream.
    venv.venv.reset(seed=seed)
    set_random_seed(seed)  # not PPO(seed=): that calls the wrapper's missing seed()
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, verbose=0)
    model.learn(total_timesteps=total_timesteps)
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    venv.close()
    print(f"trained {model.num_timesteps} steps on {venv.num_envs} robot slots")
    return model.num_timesteps, action.shape


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--total-timesteps", type=int, default=2048)
    parser.add_argument("--copies", type=int, default=2, help="env copies (x 4 robots)")
    parser.add_argument("--time-limit", type=float, default=5.0, help="s per match")
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    main(a.total_timesteps, a.copies, a.time_limit, a.seed)
