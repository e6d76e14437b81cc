"""Figures 10 and 11 (a–d) of the paper: DAVG paths drawn with matplotlib (Agg backend).

Fig. 10: six obstacles of varied size between robot and goal, 18-sided polygons, the optimal path
with the robot's poses at the path vertices (strong) and along the timed reference (faint).
Fig. 11 (a)/(b): one scene, two start headings, the augmented graph picks opposite sides.
Fig. 11 (c)/(d): start inside an obstacle (exit towards the heading) / goal inside one (entry from
the coming direction).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from pathlib import Path as FilePath

import numpy as np

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from planners.davg import DAVGConfig, DAVGPlanner
from planners.geometry import regular_polygons
from planners.trajectory import TrajectoryConfig, sample_path
from scripts.figures.scenes import FIG10_GOAL, FIG10_OBSTACLES, FIG10_START

FIELD = (14.0, 9.0)  # m


def _draw(ax, start, goal, obstacles, cfg: DAVGConfig, title: str) -> None:
    path = DAVGPlanner(cfg).plan(start, goal, obstacles)
    polys = regular_polygons(obstacles, cfg.n_sides, cfg.inflation, cfg.phase)
    active = set(path.active_obstacles.tolist())
    for k, (circle, verts) in enumerate(zip(obstacles, polys.vertices, strict=True)):
        colour = "tab:orange" if k in active else "tab:gray"
        ax.add_patch(plt.Polygon(verts, closed=True, fc=colour, ec="k", alpha=0.35, lw=0.8))
        ax.add_patch(plt.Circle(circle[:2], circle[2], fc="none", ec="k", lw=0.6, ls=":"))
    wp = path.waypoints
    ax.plot(wp[:, 0], wp[:, 1], "-", color="tab:red", lw=1.8, label="DAVG path")
    goal_heading = goal[2] if len(goal) == 3 else None
    ref = sample_path(wp, start[2], 0.25, 400, TrajectoryConfig(), goal_heading)
    xs = ref.x[::2]
    ax.quiver(
        xs[:, 0],
        xs[:, 1],
        np.cos(xs[:, 2]),
        np.sin(xs[:, 2]),
        color="tab:red",
        alpha=0.2,
        scale=28,
        width=0.004,
    )
    # Pose at every path vertex: heading of the segment leaving it (goal: goal heading if given).
    seg = np.diff(wp, axis=0)
    heads = np.concatenate(
        [
            [start[2]],
            np.arctan2(seg[1:, 1], seg[1:, 0]),
            [goal_heading if goal_heading is not None else math.atan2(seg[-1, 1], seg[-1, 0])],
        ]
    )
    ax.quiver(
        wp[:, 0],
        wp[:, 1],
        np.cos(heads),
        np.sin(heads),
        color="tab:red",
        alpha=0.9,
        scale=18,
        width=0.006,
    )
    ax.plot(*start[:2], "o", color="tab:blue", ms=8, label="start")
    ax.plot(*goal[:2], "*", color="tab:green", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{title}\ncost {path.cost:.2f} (length {path.length:.2f} m, "
        f"turning {math.degrees(path.turning):.0f}°), {path.status}",
        fontsize=9,
    )


def _save(fig, out: FilePath, name: str) -> FilePath:
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{name}.png"
    fig.savefig(target, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return target


def fig10(out: FilePath) -> FilePath:
    fig, ax = plt.subplots(figsize=(9, 6))
    hx, hy = FIELD[0] / 2, FIELD[1] / 2
    ax.add_patch(plt.Rectangle((-hx, -hy), FIELD[0], FIELD[1], fc="#e8f5e0", ec="k", lw=1))
    _draw(
        ax,
        FIG10_START,
        FIG10_GOAL,
        FIG10_OBSTACLES,
        DAVGConfig(n_sides=18, turn_weight=0.5),
        "Fig. 10: DAVG, 6 obstacles, 18-sided polygons",
    )
    ax.set_xlim(-hx - 0.3, hx + 0.3)
    ax.set_ylim(-hy - 0.3, hy + 0.3)
    ax.legend(loc="lower right", fontsize=8)
    return _save(fig, out, "fig10")


_SCENE_AB = np.array([[0.0, 0.0, 1.0], [2.2, 1.8, 0.5], [2.4, -2.0, 0.6]])


def _fig11ab(heading: float, name: str, label: str) -> Callable[[FilePath], FilePath]:
    def make(out: FilePath) -> FilePath:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        _draw(
            ax,
            (-4.0, 0.0, heading),
            (4.0, 0.0),
            _SCENE_AB,
            DAVGConfig(n_sides=10, turn_weight=1.0),
            f"Fig. 11 ({label}): start heading {math.degrees(heading):.0f}°",
        )
        return _save(fig, out, name)

    return make


def fig11c(out: FilePath) -> FilePath:
    fig, ax = plt.subplots(figsize=(6, 4.5))
    obstacles = np.array([[-3.6, 0.2, 1.0], [0.0, -0.3, 0.9], [2.0, 1.5, 0.5]])
    _draw(
        ax,
        (-3.3, -0.1, 1.4),
        (4.0, 0.5),
        obstacles,
        DAVGConfig(n_sides=10, turn_weight=0.5),
        "Fig. 11 (c): start inside an obstacle, exit towards the heading",
    )
    return _save(fig, out, "fig11c")


def fig11d(out: FilePath) -> FilePath:
    fig, ax = plt.subplots(figsize=(6, 4.5))
    obstacles = np.array([[3.7, 0.1, 1.0], [0.0, 0.3, 0.9], [-2.0, -1.5, 0.5]])
    _draw(
        ax,
        (-4.0, 0.0, 0.0),
        (3.9, 0.4),
        obstacles,
        DAVGConfig(n_sides=10, turn_weight=0.5),
        "Fig. 11 (d): goal inside an obstacle, entry from the coming direction",
    )
    return _save(fig, out, "fig11d")


FIGURES: dict[str, Callable[[FilePath], FilePath]] = {
    "fig10": fig10,
    "fig11a": _fig11ab(math.radians(60), "fig11a", "a"),
    "fig11b": _fig11ab(math.radians(-60), "fig11b", "b"),
    "fig11c": fig11c,
    "fig11d": fig11d,
}
