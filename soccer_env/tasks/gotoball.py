"""Go to the ball: each robot's episode ends when its edge is within ``reach_distance`` of the
ball's.

Reward terms: ``progress`` (``progress_weight`` x the reduction of the true robot-to-ball gap, m),
``collision`` (-``collision_penalty`` per new collision), ``time`` (-``time_penalty`` per step),
``success`` (+``success_bonus`` on reaching the ball); the reward is their sum. On a step whose
ball was dropped back in, progress is measured to the ball's position before the jump. A goal
counts as the ball going out.
"""

from __future__ import annotations

import numpy as np

from soccer_env.state import Percept, WorldState
from soccer_env.tasks.base import StepContext, Task, TaskOutcome


class GoToBall(Task):
    kind = "gotoball"
    reward_terms = ("progress", "collision", "time", "success")

    def reset(self, state: WorldState, collisions: np.ndarray, percepts: list[Percept]) -> None:
        super().reset(state, collisions, percepts)
        reach = self.reach
        self.reached = [g <= reach for g in self.ball_gap]  # per robot, so far

    def _outcome(self, ctx: StepContext, ball_gap: list[float], new: list[int]) -> TaskOutcome:
        reach, reached = self.reach, self.reached
        reached_now = [g <= reach and not r for g, r in zip(ball_gap, reached, strict=True)]
        reached = self.reached = [r or g for r, g in zip(reached, reached_now, strict=True)]
        gap = ball_gap if ctx.ball.before is None else self._gap_at(ctx.state, ctx.ball.before)
        task, prev = self.config, self.ball_gap
        weight, penalty = task.progress_weight, -task.collision_penalty
        time_term, bonus = -task.time_penalty, task.success_bonus
        rewards, terms = {}, []
        for agent, i in zip(ctx.agents, ctx.robots, strict=True):
            progress = weight * (prev[i] - gap[i])
            collision = penalty * new[i]
            success = bonus if reached_now[i] else 0.0
            terms.append(
                {
                    "progress": progress,
                    "collision": collision,
                    "time": time_term,
                    "success": success,
                }
            )
            # The same additions, in the same order, as sum() over the dict's values.
            rewards[agent] = float(0.0 + progress + collision + time_term + success)
        ended = ctx.ball.ended
        terminated = {a: reached[i] or ended for a, i in zip(ctx.agents, ctx.robots, strict=True)}
        return TaskOutcome(rewards, terms, terminated, new)

    def _gap_at(self, state: WorldState, ball: tuple[float, float]) -> list[float]:
        """Each robot's edge-to-edge gap (m) to a ball at ``ball`` (as the metrics measure it)."""
        xy = state.robot_pose[:, :2]
        dist = np.hypot(xy[:, 0] - ball[0], xy[:, 1] - ball[1])
        return (dist - state.robot_radius - self.ball_radius).tolist()

    def success(self, i: int) -> bool:
        return bool(self.reached[i])
