"""The default, vector-safe ``info[agent]``: one flat dict of fixed-shape numbers.

Every value is a Python ``float``/``int``/``bool`` or a float64/bool ``ndarray`` whose shape is
fixed for the env, and the key set is the same at reset and on every step of every episode, so
Gymnasium's vector envs, SB3, SuperSuit, TorchRL's specs and Tianshou's buffers take it as it is.
Per-body arrays are padded to a fixed number of rows with a boolean mask; a missing value is 0.0
with a flag that says so (never ``None`` and never NaN: PettingZoo's seed tests compare infos with
``allclose``, for which NaN != NaN, and Tianshou refuses NaN in its buffers). The structured,
variable-length view a planner reads is ``info_mode="full"`` (:mod:`soccer_env.envs.info_full`).

==================================== ===================== =======================================
key                                  shape / dtype         meaning
==================================== ===================== =======================================
``est_pose``, ``est_velocity``       (3,) float            own pose / velocity estimate (world)
``est_ball``                         (2,) float            last known ball (0 if never seen)
``est_ball_known``                   bool                  the ball has been seen this episode
``est_ball_visible``                 bool                  detected at this step
``est_ball_age``                     float                 s since last seen (0 if never seen)
``est_obstacles``                    (M, 3) float          perceived bodies: x, y, r
``est_obstacle_velocity``            (M, 2) float          their estimated velocities
``est_obstacle_age``                 (M,) float            s since each was last detected
``est_obstacle_mask``                (M,) bool             row holds a perceived body
``est_obstacle_count``               int                   bodies perceived (> M: nearest M kept)
``true_pose``, ``true_velocity``     (3,) float            ground truth (metrics, privileged use)
``true_ball``, ``true_ball_velocity`` (2,) float           ground truth
``true_obstacles``                   (N - 1, 3) float      every other body, x, y, r
``true_obstacle_velocity``           (N - 1, 2) float      their velocities
``true_obstacle_mask``               (N - 1,) bool         the body is on the pitch (active)
``target``, ``target_known``         (2,) float, bool      target (last known ball / goal centre)
``time``                             float                 s since reset
``cost``                             float                 per-step safety cost (0 unless set)
``reward_<term>``                    float                 the reward's terms (task's keys)
``metrics_*``                        int / float / bool    the episode metrics so far
==================================== ===================== =======================================

``N`` is the scenario's robots plus humans; ``M`` is ``info_max_obstacles`` (default ``N - 1 +
4``, room for a few false positives). ``metrics_*`` are
:meth:`soccer_env.tasks.metrics.EpisodeMetrics.flat`: present on every step, so the last info
holds the episode's metrics however it ended (a wrapper's ``TimeLimit`` too).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from soccer_env.sim.collisions import COLLISION_TYPES
from soccer_env.state import Percept
from soccer_env.tasks.base import StepContext, Task

GHOST_SLOTS = 4  # rows beyond the real bodies for false positives (default perception: ~0.02/step)


def metric_keys() -> tuple[str, ...]:
    types = tuple(f"metrics_collisions_{t}" for t in COLLISION_TYPES)
    return (
        "metrics_collisions",
        *types,
        "metrics_time_to_ball",
        "metrics_reached_ball",
        "metrics_time_to_first_sight",
        "metrics_ball_seen",
        "metrics_time_to_ball_lower_bound",
        "metrics_success",
        "metrics_path_length",
        "metrics_min_clearance",
        "metrics_min_clearance_known",
        "metrics_goals",
        "metrics_goals_conceded",
    )


class VectorInfo:
    """Builds the fixed-shape ``info`` of one env.

    :param n_bodies: N, robots plus humans of the scenario.
    :param max_obstacles: M, rows of ``est_obstacles`` (>= 0).
    :param reward_terms: the task's reward term names (``reward_<term>`` keys).
    """

    def __init__(self, n_bodies: int, max_obstacles: int, reward_terms: tuple[str, ...]) -> None:
        self.n_others = n_bodies - 1
        self.max_obstacles = max_obstacles
        self.reward_terms = reward_terms
        # Per robot i, the rows of every other body (the order of the true_* rows).
        self._others = [np.delete(np.arange(n_bodies), i) for i in range(n_bodies)]

    def keys(self) -> tuple[str, ...]:
        """The key set of every info this builder returns (in order)."""
        return (
            "est_pose",
            "est_velocity",
            "est_ball",
            "est_ball_known",
            "est_ball_visible",
            "est_ball_age",
            "est_obstacles",
            "est_obstacle_velocity",
            "est_obstacle_age",
            "est_obstacle_mask",
            "est_obstacle_count",
            "true_pose",
            "true_velocity",
            "true_ball",
            "true_ball_velocity",
            "true_obstacles",
            "true_obstacle_velocity",
            "true_obstacle_mask",
            "target",
            "target_known",
            "time",
            "cost",
            *(f"reward_{t}" for t in self.reward_terms),
            *metric_keys(),
        )

    def _estimate(self, p: Percept) -> dict[str, Any]:
        m = self.max_obstacles
        obst = np.zeros((m, 3))
        ovel = np.zeros((m, 2))
        age = np.zeros(m)
        mask = np.zeros(m, dtype=bool)
        k = len(p.obstacles)
        rows: slice | np.ndarray = slice(None)
        if k > m:  # keep the nearest M (by estimated distance to the robot's own estimate)
            d = np.hypot(p.obstacles[:, 0] - p.pose[0], p.obstacles[:, 1] - p.pose[1])
            rows = np.sort(np.argsort(d, kind="stable")[:m])
        n = min(k, m)
        obst[:n] = p.obstacles[rows]
        ovel[:n] = p.obstacle_velocity[rows]
        age[:n] = p.obstacle_age[rows]
        mask[:n] = True
        known = bool(np.isfinite(p.ball[0]))
        return {
            "est_pose": p.pose.copy(),
            "est_velocity": p.velocity.copy(),
            "est_ball": p.ball.copy() if known else np.zeros(2),
            "est_ball_known": known,
            "est_ball_visible": bool(p.ball_visible),
            "est_ball_age": float(p.ball_age) if known else 0.0,
            "est_obstacles": obst,
            "est_obstacle_velocity": ovel,
            "est_obstacle_age": age,
            "est_obstacle_mask": mask,
            "est_obstacle_count": int(k),
        }

    def build(
        self, ctx: StepContext, reward_terms: list[dict[str, float]], task: Task
    ) -> dict[str, dict[str, Any]]:
        """``info[agent]`` for each live agent of the step; every call returns new arrays.
        ``task`` gives the targets (None: the estimated ball) and the metrics so far."""
        state, percepts, goals = ctx.state, ctx.percepts, task.targets
        rows = state.body_rows()
        bodies, bvel, active = rows.xyr, rows.velocity, rows.active
        time = float(state.time)
        out = {}
        for agent, i, terms in zip(ctx.agents, ctx.robots, reward_terms, strict=True):
            p = percepts[i]
            info = self._estimate(p)
            others = self._others[i]
            info["true_pose"] = state.robot_pose[i].copy()
            info["true_velocity"] = state.robot_velocity[i].copy()
            info["true_ball"] = state.ball_position.copy()
            info["true_ball_velocity"] = state.ball_velocity.copy()
            # Inactive bodies (off the pitch) keep their row, zeroed and masked out.
            mask = active[others]  # fancy indexing: new arrays
            t_obst, t_vel = bodies[others], bvel[others]
            if not mask.all():
                t_obst[~mask] = 0.0
                t_vel[~mask] = 0.0
            info["true_obstacles"] = t_obst
            info["true_obstacle_velocity"] = t_vel
            info["true_obstacle_mask"] = mask
            if goals is not None:
                info["target"], info["target_known"] = goals[i].astype(float), True
            else:
                info["target"] = info["est_ball"].copy()
                info["target_known"] = info["est_ball_known"]
            info["time"] = time
            info["cost"] = 0.0
            for name in self.reward_terms:
                info[f"reward_{name}"] = float(terms[name])
            info.update(task.flat_metrics(i))
            out[agent] = info
        return out
