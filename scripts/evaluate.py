"""Run a short episode of the env and print its episode metrics as a table.

Usage: ``python -m scripts.evaluate [--scenario NAME] [--task gotoball|match] [--seed N]
[--controller straight|random|idle]``. The ``straight`` controller turns toward its target and walks
to it (no obstacle avoidance): a baseline until the evaluation pipeline replaces this script.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

import soccer_env
from soccer_env.actions import command_to_action

COLUMNS = (
    "agent",
    "success",
    "time_to_ball",
    "collisions",
    "by_type r/h/w",
    "path_length",
    "min_clearance",
    "goals",
)


def straight_action(info: dict, robot_cfg: soccer_env.RobotConfig) -> np.ndarray:
    """Turn toward the target and walk at it: an avoid-nothing baseline."""
    pose = info["estimate"]["pose"]
    target = info["target"]
    if target is None:  # ball never seen yet: turn on the spot to look for it
        return command_to_action(np.array([0.0, 0.0, robot_cfg.omega_max, 0.0]), robot_cfg)
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    bearing = (math.atan2(dy, dx) - pose[2] + math.pi) % (2 * math.pi) - math.pi
    speed = robot_cfg.vx_max * max(0.0, math.cos(bearing)) ** 2
    return command_to_action(np.array([speed, 0.0, 2.5 * bearing, 1.0]), robot_cfg)


def run_episode(
    scenario: str | None, task: str, seed: int, controller: str, max_steps: int | None = None
) -> dict[str, dict]:
    """Roll out one episode; returns the episode metrics per agent."""
    env = soccer_env.parallel_env(scenario=scenario, task=task)
    _, infos = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    metrics: dict[str, dict] = {}
    steps = 0
    while env.agents and (max_steps is None or steps < max_steps):
        actions = {}
        for a in env.agents:
            if controller == "straight":
                actions[a] = straight_action(infos[a], env.config.robot)
            elif controller == "random":
                actions[a] = rng.uniform(-1, 1, 4).astype(np.float32)
            else:
                actions[a] = np.zeros(4, np.float32)
        _, _, _, _, infos = env.step(actions)
        steps += 1
        for a, info in infos.items():
            if "episode_metrics" in info:
                metrics[a] = info["episode_metrics"]
    env.close()
    return metrics


def format_table(metrics: dict[str, dict]) -> str:
    def fmt(v: object) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.2f}"
        return str(v)

    rows = [COLUMNS]
    for agent, m in sorted(metrics.items()):
        t = m["collisions_by_type"]
        rows.append(
            (
                agent,
                fmt(m["success"]),
                fmt(m["time_to_ball"]),
                fmt(m["collisions"]),
                f"{t['robot']}/{t['human']}/{t['wall']}",
                fmt(m["path_length"]),
                fmt(m["min_clearance"]),
                fmt(m["goals"]),
            )
        )
    widths = [max(len(r[c]) for r in rows) for c in range(len(COLUMNS))]
    lines = ["  ".join(cell.rjust(w) for cell, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default=None, help="scenario name (default: the task's)")
    parser.add_argument("--task", default="gotoball", choices=["gotoball", "match"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controller", default="straight", choices=["straight", "random", "idle"])
    parser.add_argument("--max-steps", type=int, default=None)
    args = parser.parse_args(argv)
    metrics = run_episode(args.scenario, args.task, args.seed, args.controller, args.max_steps)
    name = args.scenario or f"{args.task}_default"
    print(f"scenario {name}, task {args.task}, seed {args.seed}, controller {args.controller}")
    print(format_table(metrics))


if __name__ == "__main__":
    main()
