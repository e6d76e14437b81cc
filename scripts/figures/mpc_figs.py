"""Fig. 12 of the paper: the linear cf-MPC tracking the DAVG path of Fig. 10 in closed loop.

Same scene as Fig. 10 (``davg_figs.fig10``): DAVG plans once; each tick the timed reference
(``planners.trajectory.sample_path``) is sampled over the horizon from the elapsed time, the LMPC
(N = 10, dt = 0.25 s, section IV-B) solves with the six obstacles as keep-out circles, and its
first input drives the discrete model of section III-A. Left: path, reference, executed poses and
a few predicted horizons; right: the control output (the paper's "actual control output").
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path as FilePath

import numpy as np

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from planners.davg import DAVGConfig, DAVGPlanner
from planners.models import step
from planners.mpc import LinearMPC, MPCConfig
from planners.trajectory import TrajectoryConfig, path_duration, sample_path
from scripts.figures.scenes import FIG10_GOAL, FIG10_OBSTACLES, FIG10_START

FIELD = (14.0, 9.0)  # m
# The scene of Fig. 10 (scripts/figures/davg_figs.py).


def track_fig10(extra_ticks: int = 12) -> dict[str, np.ndarray]:
    """Closed loop of the LMPC on the Fig. 10 path; returns states, commands, references, plans."""
    path = DAVGPlanner(DAVGConfig(n_sides=18, turn_weight=0.5)).plan(
        FIG10_START, FIG10_GOAL, FIG10_OBSTACLES
    )
    cfg = MPCConfig()
    traj = TrajectoryConfig()
    n, dt = cfg.horizon, cfg.dt
    ticks = (
        int(np.ceil(path_duration(path.waypoints, FIG10_START[2], traj, FIG10_GOAL[2]) / dt))
        + extra_ticks
    )
    mpc = LinearMPC(cfg)
    x = np.array(FIG10_START, dtype=float)
    xs, cmds, refs, plans, status = [x], [], [], [], []
    for t in range(ticks):
        ref = sample_path(
            path.waypoints, FIG10_START[2], dt, n, traj, FIG10_GOAL[2], elapsed=t * dt
        )
        sol = mpc.solve(x, ref.x, ref.u, FIG10_OBSTACLES)
        x = step(x, sol.command, dt)
        xs.append(x)
        cmds.append(sol.command)
        refs.append(ref.x[0])
        plans.append(sol.x)
        status.append(sol.status.value)
    return {
        "waypoints": path.waypoints,
        "x": np.array(xs),
        "u": np.array(cmds),
        "ref": np.array(refs),
        "plans": np.array(plans),
        "status": np.array(status),
        "dt": np.array(dt),
    }


def fig12(out: FilePath) -> FilePath:
    run = track_fig10()
    xs, us, ref, dt = run["x"], run["u"], run["ref"], float(run["dt"])
    clearance = (
        np.hypot(xs[:, None, 0] - FIG10_OBSTACLES[:, 0], xs[:, None, 1] - FIG10_OBSTACLES[:, 1])
        - FIG10_OBSTACLES[:, 2]
    ).min()
    err = np.hypot(*(xs[: ref.shape[0], :2] - ref[:, :2]).T)

    fig, (ax, ac) = plt.subplots(1, 2, figsize=(15, 5.6), gridspec_kw={"width_ratios": [1.6, 1]})
    hx, hy = FIELD[0] / 2, FIELD[1] / 2
    ax.add_patch(plt.Rectangle((-hx, -hy), FIELD[0], FIELD[1], fc="#e8f5e0", ec="k", lw=1))
    for ox, oy, r in FIG10_OBSTACLES:
        ax.add_patch(plt.Circle((ox, oy), r, fc="#d9534f", ec="#a12", alpha=0.45))
    wp = run["waypoints"]
    ax.plot(xs[:, 0], xs[:, 1], "-", color="#1f5fbf", lw=4, alpha=0.45, label="LMPC closed loop")
    k = slice(None, None, 6)
    ax.quiver(
        xs[k, 0],
        xs[k, 1],
        np.cos(xs[k, 2]),
        np.sin(xs[k, 2]),
        color="#1f5fbf",
        scale=40,
        width=0.0025,
        label="robot heading (every 1.5 s)",
    )
    ax.plot(wp[:, 0], wp[:, 1], "k--", lw=1, label="DAVG path")
    ax.plot(ref[:, 0], ref[:, 1], ".", color="#333", ms=2.5, label="reference samples")
    for plan in run["plans"][4::10]:
        ax.plot(plan[:, 0], plan[:, 1], ".-", color="#e67e00", lw=1, ms=3)
    ax.plot([], [], ".-", color="#e67e00", label="predicted horizons (every 2.5 s)")
    ax.set_aspect("equal")
    ax.set_xlim(-hx - 0.3, hx + 0.3)
    ax.set_ylim(-hy - 0.3, hy + 0.3)
    ax.set_title(
        f"Fig. 12: linear cf-MPC tracking the Fig. 10 path (N = 10, dt = {dt} s)\n"
        f"max tracking error {err.max():.2f} m, min obstacle clearance {clearance:.3f} m"
    )
    ax.legend(loc="lower right", fontsize=8)

    t = dt * np.arange(us.shape[0])
    cfg = MPCConfig()
    for i, (name, colour) in enumerate(
        (("$v_x$ (m/s)", "#1f5fbf"), ("$v_y$ (m/s)", "#5cb85c"), ("$\\omega$ (rad/s)", "#d9534f"))
    ):
        ac.step(t, us[:, i], where="post", color=colour, label=name)
        for bound in (cfg.u_min[i], cfg.u_max[i]):
            ac.axhline(bound, color=colour, lw=0.6, ls=":")
    ac.set_xlabel("time (s)")
    ac.set_title("control output (dotted: bounds of eq. 2)")
    ac.legend(fontsize=8)
    ac.grid(alpha=0.3)
    out.mkdir(parents=True, exist_ok=True)
    target = out / "fig12.png"
    fig.savefig(target, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return target


FIGURES: dict[str, Callable[[FilePath], FilePath]] = {"fig12": fig12}
