"""The match: score in the opponent goal (blue attacks +x); with ``end_on_goal`` a goal ends the
episode for every agent, else the ball restarts at the centre.

Reward terms: ``goal`` (+-``goal_reward`` for a goal by / against the agent's team),
``ball_progress`` (``ball_progress_weight`` x the ball's approach to the opponent goal, m),
``collision`` and ``time`` as in go-to-ball; the reward is their sum. On a restart step, progress
is measured to the ball's position before the restart teleport.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from soccer_env.config import EnvConfig
from soccer_env.state import Percept, WorldState
from soccer_env.tasks.base import NO_CALL, BallCall, StepContext, Task, TaskOutcome

if TYPE_CHECKING:
    from soccer_env.sim.world import World


class Match(Task):
    kind = "match"
    reward_terms = ("goal", "ball_progress", "collision", "time")

    def __init__(self, config: EnvConfig, teams: tuple[str, ...]) -> None:
        super().__init__(config, teams)
        geometry = config.field.geometry
        self.targets = [geometry.opponent_goal(t) for t in teams]
        self.target_xy = [(float(g[0]), float(g[1])) for g in self.targets]
        sign = np.array([1.0 if t == "blue" else -1.0 for t in teams])
        self._goal_x = sign * geometry.half_length  # x of the goal each robot attacks

    def reset(self, state: WorldState, collisions: np.ndarray, percepts: list[Percept]) -> None:
        super().reset(state, collisions, percepts)
        self._ball_goal = self._ball_to_goal(*state.ball_position.tolist())

    def _ball_to_goal(self, bx: float, by: float) -> list[float]:
        """Per robot, the ball's distance (m) to the goal that robot's team attacks."""
        return np.hypot(self._goal_x - bx, by).tolist()

    def referee(self, world: World) -> BallCall:
        event = world.ball_event()
        if event is None:
            return NO_CALL
        if event not in ("blue", "red"):
            return self._ball_out(world)
        self.metrics.score(event)
        if self.config.end_on_goal:
            return BallCall(goal_for=event)
        before = world.ball_position()
        world.place_ball(np.zeros(2))
        return BallCall(goal_for=event, before=before)

    def _outcome(self, ctx: StepContext, ball_gap: list[float], new: list[int]) -> TaskOutcome:
        ball_goal = self._ball_to_goal(*ctx.state.ball_position.tolist())
        call = ctx.ball
        goal_now = ball_goal if call.before is None else self._ball_to_goal(*call.before)
        task, prev, teams, goal_for = self.config, self._ball_goal, self.teams, call.goal_for
        weight, penalty, time_term = (
            task.ball_progress_weight,
            -task.collision_penalty,
            -task.time_penalty,
        )
        rewards, terms = {}, []
        for agent, i in zip(ctx.agents, ctx.robots, strict=True):
            goal = 0.0
            if goal_for is not None:
                goal = task.goal_reward if goal_for == teams[i] else -task.goal_reward
            progress = weight * (prev[i] - goal_now[i])
            collision = penalty * new[i]
            terms.append(
                {"goal": goal, "ball_progress": progress, "collision": collision, "time": time_term}
            )
            rewards[agent] = float(0.0 + goal + progress + collision + time_term)
        self._ball_goal = ball_goal
        ended = (goal_for is not None and task.end_on_goal) or call.ended
        return TaskOutcome(rewards, terms, dict.fromkeys(ctx.agents, ended), new)

    def success(self, i: int) -> bool:
        goals = self.metrics.goals
        team = self.teams[i]
        return goals[team] > goals["red" if team == "blue" else "blue"]
