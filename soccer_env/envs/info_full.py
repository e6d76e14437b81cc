"""The structured ``info[agent]`` of ``info_mode="full"`` (estimate vs truth, clearly separated).

This is the one route to the variable-length data a planner reads (the controllers in ``agents``
need it); the default ``info_mode="vector"`` is :mod:`soccer_env.envs.info_vector`. Layout (also in
``SoccerParallelEnv``'s docstring): ``estimate`` (the robot's Percept's own arrays, not copied),
``truth`` (ground truth, for metrics and privileged learning), ``robot`` (radius, team, camera,
limits), ``target`` (None until the ball is seen, in gotoball), ``time``, ``cost`` (per-step
safety cost), ``rewards`` (per term), and ``episode_metrics`` at the agent's last step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from soccer_env.config import RobotConfig
from soccer_env.tasks.base import StepContext


def robot_info(cfg: RobotConfig, team: str, camera: tuple[float, float]) -> dict[str, Any]:
    """The static ``info["robot"]`` entry a planner needs.

    :param camera: the perception's ``camera`` (full field of view [rad], detection range [m]).
    """
    return {
        "radius": cfg.radius,
        "team": team,
        "camera": {"fov": float(camera[0]), "max_range": float(camera[1])},
        "limits": {
            "vx_min": cfg.vx_min,
            "vx_max": cfg.vx_max,
            "vy_max": cfg.vy_max,
            "omega_max": cfg.omega_max,
            "ax_max": cfg.ax_max,
            "ay_max": cfg.ay_max,
            "alpha_max": cfg.alpha_max,
        },
    }


class FullInfo:
    """Builds ``info[agent]`` of ``info_mode="full"`` for one env.

    :param robots: per agent the static ``info["robot"]`` entry (:func:`robot_info`).
    :param targets: per robot the fixed target (match), or None to target the estimated ball.
    """

    def __init__(self, robots: dict[str, dict[str, Any]], targets: list[np.ndarray] | None) -> None:
        self.robots = robots
        self.targets = targets

    def build(
        self, ctx: StepContext, reward_terms: list[dict[str, float]]
    ) -> dict[str, dict[str, Any]]:
        """``info[agent]`` for each live agent of the step (the per-step hot path), with the
        arrays every agent needs gathered once; every call returns new objects (users may keep
        them)."""
        state, percepts, goals = ctx.state, ctx.percepts, self.targets
        rows = state.body_rows()
        bodies, bvel, others, gather = rows.xyr, rows.velocity, rows.others, rows.gather
        # One copy of the ground truth per step; agents get disjoint rows (new every call).
        pose, vel = state.robot_pose.copy(), state.robot_velocity.copy()
        balls = np.empty((len(ctx.agents), 2, 2))  # per agent: true ball position and velocity
        balls[:, 0] = state.ball_position
        balls[:, 1] = state.ball_velocity
        time = float(state.time)
        isfinite = math.isfinite
        if gather is not None:  # every robot's true obstacles in two gathers (disjoint rows)
            t_obst, t_ovel = bodies[gather], bvel[gather]
        out = {}
        for n, (agent, i, terms) in enumerate(
            zip(ctx.agents, ctx.robots, reward_terms, strict=True)
        ):
            p = percepts[i]
            # A never-seen ball is None rather than NaN: NaN != NaN would make identical infos
            # compare unequal (and silently poison a planner's arithmetic).
            pb = p.ball
            est_ball = pb.copy() if isfinite(pb[0]) else None
            if goals is not None:
                target = goals[i].copy()
            else:
                target = None if est_ball is None else est_ball.copy()
            static = self.robots[agent]
            robot = static.copy()
            robot["limits"] = static["limits"].copy()
            robot["camera"] = static["camera"].copy()
            if gather is not None:
                truth_obst, truth_ovel = t_obst[i], t_ovel[i]
            else:
                ids = others[i]
                truth_obst, truth_ovel = bodies[ids], bvel[ids]
            out[agent] = {
                "estimate": {
                    "pose": p.pose,
                    "velocity": p.velocity,
                    "ball": est_ball,
                    "ball_visible": bool(p.ball_visible),
                    "ball_age": float(p.ball_age),
                    "obstacles": p.obstacles,
                    "obstacle_velocity": p.obstacle_velocity,
                    "obstacle_age": p.obstacle_age,
                },
                "truth": {
                    "pose": pose[i],
                    "velocity": vel[i],
                    "ball": balls[n, 0],
                    "ball_velocity": balls[n, 1],
                    "obstacles": truth_obst,
                    "obstacle_velocity": truth_ovel,
                },
                "robot": robot,
                "target": target,
                "time": time,
                "cost": 0.0,
                "rewards": terms,
            }
        return out
