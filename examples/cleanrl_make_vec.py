"""A CleanRL-style PPO loop on ``gymnasium.make_vec`` (sync or async sub-envs).

The env's default info is fixed-shape numbers, so the vector env batches it like the observation:
``info["metrics_success"]`` is a ``(num_envs,)`` bool array on every step, and at an episode's end
it holds that episode's outcome. Run ``python examples/cleanrl_make_vec.py --help``; the test
suite runs it with a tiny budget.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import soccer_env  # noqa: F401  (registers the Gymnasium ids)


@dataclass
class Args:
    env_id: str = "soccer_env/GoToBall-v0"
    """the registered Gymnasium id"""
    scenario: str = "crowded_ball"
    """a library scenario (crowded_ball: handlers step on and off the pitch)"""
    perception: str = "default"
    """the perception preset"""
    vectorization_mode: str = "sync"
    """'sync' or 'async' (one process per sub-env)"""
    num_envs: int = 2
    """sub-envs"""
    num_steps: int = 128
    """steps per sub-env per rollout"""
    total_timesteps: int = 4096
    """environment steps in all"""
    update_epochs: int = 2
    """PPO epochs per rollout"""
    learning_rate: float = 3e-4
    """Adam step size"""
    gamma: float = 0.99
    """discount"""
    gae_lambda: float = 0.95
    """GAE lambda"""
    clip_coef: float = 0.2
    """PPO clip range"""
    seed: int = 1
    """seed of the env, the policy and the sampling"""


def parse_args() -> Args:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for f in dataclasses.fields(Args):
        flag = "--" + f.name.replace("_", "-")
        parser.add_argument(flag, type=type(f.default), default=f.default)
    return Args(**vars(parser.parse_args()))


class Agent(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int) -> None:
        super().__init__()
        self.critic = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 1))
        self.actor_mean = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, act_dim))
        self.actor_logstd = nn.Parameter(torch.full((1, act_dim), -0.5))

    def value(self, x: torch.Tensor) -> torch.Tensor:
        return self.critic(x)

    def action_and_value(self, x: torch.Tensor, action: torch.Tensor | None = None):
        mean = self.actor_mean(x)
        dist = torch.distributions.Normal(mean, self.actor_logstd.expand_as(mean).exp())
        if action is None:
            action = dist.sample()
        return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


def main(args: Args) -> dict[str, float]:
    torch.manual_seed(args.seed)
    envs = gym.make_vec(
        args.env_id,
        num_envs=args.num_envs,
        vectorization_mode=args.vectorization_mode,
        scenario=args.scenario,
        perception=args.perception,
    )
    obs_dim = envs.single_observation_space.shape[0]
    act_dim = envs.single_action_space.shape[0]
    agent = Agent(obs_dim, act_dim)
    optimizer = torch.optim.Adam(agent.parameters(), lr=args.learning_rate)
    n, e = args.num_steps, args.num_envs
    obs_buf = torch.zeros((n, e, obs_dim))
    act_buf = torch.zeros((n, e, act_dim))
    logp_buf, rew_buf, done_buf, val_buf = (torch.zeros((n, e)) for _ in range(4))
    episodes = successes = 0
    start = time.time()
    try:
        obs, _ = envs.reset(seed=args.seed)
        next_obs, next_done = torch.as_tensor(obs), torch.zeros(e)
        for _ in range(max(1, args.total_timesteps // (n * e))):
            for t in range(n):
                obs_buf[t], done_buf[t] = next_obs, next_done
                with torch.no_grad():
                    action, logp, _, value = agent.action_and_value(next_obs)
                act_buf[t], logp_buf[t], val_buf[t] = action, logp, value.flatten()
                clipped = np.clip(action.numpy(), -1.0, 1.0)
                obs, reward, term, trunc, info = envs.step(clipped)
                done = np.logical_or(term, trunc)
                rew_buf[t] = torch.as_tensor(reward, dtype=torch.float32)
                next_obs = torch.as_tensor(obs)
                next_done = torch.as_tensor(done, dtype=torch.float32)
                episodes += int(done.sum())
                successes += int(np.sum(info["metrics_success"] & done))
            with torch.no_grad():  # generalised advantage estimation
                next_value = agent.value(next_obs).flatten()
                adv = torch.zeros_like(rew_buf)
                last = torch.zeros(e)
                for t in reversed(range(n)):
                    nonterminal = 1.0 - (next_done if t == n - 1 else done_buf[t + 1])
                    nv = next_value if t == n - 1 else val_buf[t + 1]
                    delta = rew_buf[t] + args.gamma * nv * nonterminal - val_buf[t]
                    last = delta + args.gamma * args.gae_lambda * nonterminal * last
                    adv[t] = last
                ret = adv + val_buf
            b_obs, b_act = obs_buf.reshape(-1, obs_dim), act_buf.reshape(-1, act_dim)
            b_logp, b_adv, b_ret = logp_buf.reshape(-1), adv.reshape(-1), ret.reshape(-1)
            for _ in range(args.update_epochs):
                _, logp, _, value = agent.action_and_value(b_obs, b_act)
                ratio = (logp - b_logp).exp()
                norm_adv = (b_adv - b_adv.mean()) / (b_adv.std() + 1e-8)
                pg = torch.max(
                    -norm_adv * ratio,
                    -norm_adv * ratio.clamp(1 - args.clip_coef, 1 + args.clip_coef),
                ).mean()
                loss = pg + 0.5 * ((value.flatten() - b_ret) ** 2).mean()
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                optimizer.step()
    finally:
        envs.close()
    stats = {"episodes": episodes, "successes": successes, "wall_s": time.time() - start}
    print(f"charts/episodes={episodes} charts/successes={successes} losses/loss={loss.item():.3f}")
    return stats


if __name__ == "__main__":
    main(parse_args())
