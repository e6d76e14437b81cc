"""The tasks: what an episode is for. Each owns its reward terms, termination, success and the
episode metrics' bookkeeping (:mod:`~soccer_env.tasks.base`); adding a task is adding a module
and an entry in :data:`TASKS` (and the kind to ``TaskConfig``'s allowed values)."""

from __future__ import annotations

from soccer_env.config import EnvConfig
from soccer_env.tasks.base import BallCall, StepContext, Task, TaskOutcome
from soccer_env.tasks.gotoball import GoToBall
from soccer_env.tasks.match import Match
from soccer_env.tasks.metrics import EpisodeMetrics

TASKS: dict[str, type[Task]] = {"gotoball": GoToBall, "match": Match}


def make_task(config: EnvConfig, teams: tuple[str, ...]) -> Task:
    """The task ``config.task.kind`` names, for robots of ``teams``."""
    return TASKS[config.task.kind](config, teams)


__all__ = [
    "TASKS",
    "BallCall",
    "EpisodeMetrics",
    "GoToBall",
    "Match",
    "StepContext",
    "Task",
    "TaskOutcome",
    "make_task",
]
