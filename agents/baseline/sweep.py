"""Gap-width sweep: where the baseline starts to go through a gap between two bodies.

Two standing bodies of radius ``radius`` sit across the robot-ball line, leaving ``width`` of
free space between their surfaces; the robot starts 4 m before them facing the ball, the ball
is 3 m behind them. An episode *passes* when the robot's true centre crosses the bodies' line
between them, and counts the env's collisions. The straight line through the gap is the
shortest path; a detour round the pair is the baseline treating the gap as closed.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

START_X, GAP_X, BALL_X = -4.0, 0.0, 3.0  # m, along the robot-ball line


def gap_scene(width: float, radius: float = 0.4, time_limit: float = 20.0) -> dict[str, Any]:
    """The sweep's scene as scenario data: free ``width`` [m] between two bodies of ``radius``."""
    y = 0.5 * width + radius
    return {
        "name": f"gap_{width:.2f}",
        "robots": [{"team": "blue", "pose": [START_X, 0.0, 0.0]}],
        "humans": [
            {"position": [GAP_X, y], "radius": radius},
            {"position": [GAP_X, -y], "radius": radius},
        ],
        "ball": [BALL_X, 0.0],
        "time_limit": time_limit,
    }


@dataclass(frozen=True)
class GapResult:
    """One sweep row: ``width`` [m], episodes, how many went through, collisions, successes
    and the mean time to the ball of the successful ones [s] (NaN: none)."""

    width: float
    episodes: int
    passed: int
    collisions: int
    successes: int
    time_to_ball: float


def run_gap(
    make_controller: Callable[[], Any],
    width: float,
    seeds: Iterable[int],
    perception: str = "default",
    radius: float = 0.4,
) -> GapResult:
    """Episodes of the gap scene of ``width`` [m], one per seed (env and controller seeded
    alike), with a fresh controller from ``make_controller``."""
    import gymnasium

    import soccer_env  # noqa: F401  (registers the envs)
    from soccer_env.scenarios import scenario_from_dict

    y_half = 0.5 * width + radius
    env = gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=scenario_from_dict(gap_scene(width, radius)),
        perception=perception,
        disable_env_checker=True,
        info_mode="full",  # the controllers' structured info
    )
    n = passed = collisions = successes = 0
    times = []
    try:
        for seed in seeds:
            ctrl = make_controller()
            obs, info = env.reset(seed=seed)
            ctrl.reset(seed, info)
            through = False
            prev = np.asarray(info["truth"]["pose"], dtype=float)[:2]
            while True:
                obs, _, term, trunc, info = env.step(ctrl.act(obs, info))
                pos = np.asarray(info["truth"]["pose"], dtype=float)[:2]
                if prev[0] < GAP_X <= pos[0]:  # crossed the bodies' line: where?
                    f = (GAP_X - prev[0]) / (pos[0] - prev[0])
                    through |= abs(prev[1] + f * (pos[1] - prev[1])) < y_half
                prev = pos
                if term or trunc:
                    break
            m = info["episode_metrics"]
            n += 1
            passed += through
            collisions += int(m["collisions"])
            if m["success"]:
                successes += 1
                times.append(float(m["time_to_ball"]))
    finally:
        env.close()
    ttb = float(np.mean(times)) if times else float("nan")
    return GapResult(width, n, passed, collisions, successes, ttb)


def gap_sweep(
    make_controller: Callable[[], Any],
    widths: Iterable[float],
    seeds: Iterable[int],
    perception: str = "default",
    radius: float = 0.4,
) -> list[GapResult]:
    """:func:`run_gap` for each of ``widths`` [m] on the same ``seeds``."""
    seeds = list(seeds)
    return [run_gap(make_controller, w, seeds, perception, radius) for w in widths]


def format_sweep(rows: dict[str, list[GapResult]]) -> str:
    """A plain-text table: per width, ``passed/episodes (collisions)`` per controller label."""
    labels = list(rows)
    widths = [r.width for r in rows[labels[0]]]
    head = f"{'free width [m]':>14s}  " + "  ".join(f"{k:>22s}" for k in labels)
    lines = [head, "-" * len(head)]
    for i, w in enumerate(widths):
        cells = []
        for k in labels:
            r = rows[k][i]
            cells.append(f"{r.passed}/{r.episodes} through, {r.collisions} coll")
        lines.append(f"{w:14.2f}  " + "  ".join(f"{c:>22s}" for c in cells))
    return "\n".join(lines)
