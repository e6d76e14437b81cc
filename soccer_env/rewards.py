"""Per-term rewards of the two tasks (documented in ``SoccerParallelEnv``'s docstring).

gotoball: ``progress`` (reduction of the true robot-to-ball gap, m, x ``progress_weight``),
``collision`` (-``collision_penalty`` per new collision), ``time`` (-``time_penalty`` per step),
``success`` (+``success_bonus`` on reaching the ball). match: ``goal`` (+-``goal_reward`` for a goal
by / against the agent's team), ``ball_progress`` (the ball's approach to the opponent goal, m, x
``ball_progress_weight``), ``collision``, ``time``. The reward is the sum of the terms.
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
