"""Per-term rewards of the two tasks (documented in ``SoccerParallelEnv``'s docstring).

gotoball: ``progress`` (reduction of the true robot-to-ball gap, m, x ``progress_weight``),
``collision`` (-``collision_penalty`` per new collision), ``time`` (-``time_penalty`` per step),
``success`` (+``success_bonus`` on reaching the ball). match: ``goal`` (+-``goal_reward`` for a goal
by / against the agent's team), ``ball_progress`` (the ball's approach to the opponent goal, m, x
``ball_progress_weight``), ``collision``, ``time``. The reward is the sum of the terms. On a
restart step the env passes the distances at the ball's position before the restart teleport.
"""

from __future__ import annotations

from soccer_env.config import TaskConfig


def gotoball_terms(
    task: TaskConfig, prev_gap: float, gap: float, new_collisions: int, reached_now: bool
) -> dict[str, float]:
    return {
        "progress": task.progress_weight * (prev_gap - gap),
        "collision": -task.collision_penalty * new_collisions,
        "time": -task.time_penalty,
        "success": task.success_bonus if reached_now else 0.0,
    }


def match_terms(
    task: TaskConfig,
    team: str,
    goal_for: str | None,
    prev_ball_to_goal: float,
    ball_to_goal: float,
    new_collisions: int,
) -> dict[str, float]:
    goal = 0.0
    if goal_for is not None:
        goal = task.goal_reward if goal_for == team else -task.goal_reward
    return {
        "goal": goal,
        "ball_progress": task.ball_progress_weight * (prev_ball_to_goal - ball_to_goal),
        "collision": -task.collision_penalty * new_collisions,
        "time": -task.time_penalty,
    }


def zero_terms(kind: str) -> dict[str, float]:
    """The terms at reset (all zero), with the task's keys."""
    keys = (
        ("progress", "collision", "time", "success")
        if kind == "gotoball"
        else ("goal", "ball_progress", "collision", "time")
    )
    return dict.fromkeys(keys, 0.0)


def gotoball_step(
    task: TaskConfig,
    agents: list[str],
    idx: list[int],
    prev_gap: list[float],
    gap: list[float],
    new_collisions: list[int],
    reached_now: list[bool],
) -> tuple[dict[str, float], list[dict[str, float]]]:
    """:func:`gotoball_terms` for several agents at once (robot-indexed lists): the summed
    reward per agent and the term dicts, in ``agents`` order (the per-step hot path)."""
    weight, penalty = task.progress_weight, -task.collision_penalty
    time_term, bonus = -task.time_penalty, task.success_bonus
    rewards, terms = {}, []
    for agent, i in zip(agents, idx, strict=True):
        progress = weight * (prev_gap[i] - gap[i])
        collision = penalty * new_collisions[i]
        success = bonus if reached_now[i] else 0.0
        terms.append(
            {"progress": progress, "collision": collision, "time": time_term, "success": success}
        )
        # The same additions, in the same order, as sum() over the dict's values.
        rewards[agent] = float(0.0 + progress + collision + time_term + success)
    return rewards, terms


def match_step(
    task: TaskConfig,
    agents: list[str],
    idx: list[int],
    teams: tuple[str, ...],
    goal_for: str | None,
    prev_ball_to_goal: list[float],
    ball_to_goal: list[float],
    new_collisions: list[int],
) -> tuple[dict[str, float], list[dict[str, float]]]:
    """:func:`match_terms` for several agents at once (robot-indexed lists), like
    :func:`gotoball_step`."""
    weight, penalty, time_term = (
        task.ball_progress_weight,
        -task.collision_penalty,
        -task.time_penalty,
    )
    rewards, terms = {}, []
    for agent, i in zip(agents, idx, strict=True):
        goal = 0.0
        if goal_for is not None:
            goal = task.goal_reward if goal_for == teams[i] else -task.goal_reward
        progress = weight * (prev_ball_to_goal[i] - ball_to_goal[i])
        collision = penalty * new_collisions[i]
        terms.append(
            {"goal": goal, "ball_progress": progress, "collision": collision, "time": time_term}
        )
        rewards[agent] = float(0.0 + goal + progress + collision + time_term)
    return rewards, terms
