"""TorchRL's ``PettingZooWrapper`` (the route BenchMARL takes) on the 2 v 2 match.

The wrapper infers its specs from the first ``info``: the env's default info (fixed shapes,
numbers only, the same keys on every step) becomes one tensor per key and agent group. Run
``python examples/torchrl_rollout.py --help``; the test suite runs it with a tiny budget.
"""

from __future__ import annotations

import argparse

from torchrl.envs import PettingZooWrapper
from torchrl.envs.utils import check_env_specs

import soccer_env


def main(steps: int = 20, seed: int = 0):
    env = PettingZooWrapper(
        env=soccer_env.parallel_env(scenario="match_default", perception="default"),
        return_state=True,  # the global state() for centralised critics
        use_mask=False,  # every robot plays until the match ends
    )
    env.set_seed(seed)
    check_env_specs(env)
    rollout = env.rollout(steps)
    env.close()
    print(rollout)
    return rollout


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    a = parser.parse_args()
    main(a.steps, a.seed)
