"""What a task is to the env: a referee for the ball, reward terms, termination, success and the
episode metrics' bookkeeping, all behind one small base class.

The env calls :meth:`Task.reset` once per episode and, every control step, :meth:`Task.referee`
(after the physics) and :meth:`Task.step` (after perception) with a :class:`StepContext`. A new
task is a subclass in its own module, registered in :data:`soccer_env.tasks.TASKS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np

from soccer_env.config import EnvConfig
from soccer_env.state import Percept, WorldState
from soccer_env.tasks.metrics import EpisodeMetrics

if TYPE_CHECKING:
    from soccer_env.sim.world import World


class BallCall(NamedTuple):
    """The referee's decision on one step's ball."""

    goal_for: str | None = None  # team that scored this step
    ended: bool = False  # the ball went out and the task ends the episode for it
    before: tuple[float, float] | None = None  # where the ball was before a restart teleport


NO_CALL = BallCall()


@dataclass(slots=True)
class StepContext:
    """One control step as the task and the info builders see it."""

    agents: list[str]  # the live agents, in ``env.agents`` order
    robots: list[int]  # their robot indices
    state: WorldState  # ground truth after the step (with its body rows)
    percepts: list[Percept]  # every robot's, in robot order
    collisions: np.ndarray  # (n_robots, 3) contact-begins so far
    ball: BallCall = NO_CALL


@dataclass(slots=True)
class TaskOutcome:
    """What a task makes of one step."""

    rewards: dict[str, float]  # per live agent, the sum of its terms
    reward_terms: list[dict[str, float]]  # per live agent (``StepContext.agents`` order)
    terminated: dict[str, bool]  # per live agent
    new_collisions: list[int]  # per robot, this step's


class Task:
    """Base of the tasks: the shared bookkeeping (episode metrics, new collisions, the ball-out
    rule); subclasses define :attr:`kind`, :attr:`reward_terms`, :meth:`_outcome` and
    :meth:`success`.

    :param config: the env's config (its ``task`` is this task's settings).
    :param teams: every robot's team, in robot order.
    """

    kind: ClassVar[str]
    reward_terms: ClassVar[tuple[str, ...]]
    #: per robot the fixed target (the observation's and info's ``target``), or None for the
    #: robot's own estimate of the ball
    targets: list[np.ndarray] | None = None
    target_xy: list[tuple[float, float]] | None = None  # ``targets`` as float pairs

    def __init__(self, config: EnvConfig, teams: tuple[str, ...]) -> None:
        self.config = config.task
        self.teams = teams
        self.reach = config.robot.reach_distance
        self.ball_radius = config.physics.ball_radius
        self.metrics = EpisodeMetrics(self.ball_radius, self.reach, config.robot.vx_max)

    def zero_terms(self) -> dict[str, float]:
        """The reward terms at reset (all zero)."""
        return dict.fromkeys(self.reward_terms, 0.0)

    def reset(self, state: WorldState, collisions: np.ndarray, percepts: list[Percept]) -> None:
        self.metrics.reset(state, self.teams)
        self.ball_gap = self.metrics.update(state, collisions, percepts)  # per robot (m)
        self._collisions = [0] * state.n_robots

    def referee(self, world: World) -> BallCall:
        """Apply the ball rules after the physics step: here a ball over any line is out."""
        event = world.ball_event()
        return NO_CALL if event is None else self._ball_out(world)

    def _ball_out(self, world: World) -> BallCall:
        if self.config.ball_out == "end":
            return BallCall(ended=True)
        before = world.ball_position()
        world.drop_ball_in()
        return BallCall(before=before)

    def step(self, ctx: StepContext) -> TaskOutcome:
        """Fold the step into the metrics and score it."""
        ball_gap = self.metrics.update(ctx.state, ctx.collisions, ctx.percepts)
        total = [sum(row) for row in ctx.collisions.tolist()]
        new = [t - p for t, p in zip(total, self._collisions, strict=True)]
        self._collisions = total
        outcome = self._outcome(ctx, ball_gap, new)
        self.ball_gap = ball_gap
        return outcome

    def _outcome(self, ctx: StepContext, ball_gap: list[float], new: list[int]) -> TaskOutcome:
        """Rewards and terminations, from this step's ball gaps and new collisions (per robot),
        before ``self.ball_gap`` moves on to them."""
        raise NotImplementedError

    def success(self, i: int) -> bool:
        raise NotImplementedError

    def episode_metrics(self, i: int) -> dict[str, Any]:
        """Robot ``i``'s ``episode_metrics`` so far."""
        return self.metrics.result(i, self.success(i))

    def flat_metrics(self, i: int) -> dict[str, Any]:
        """Robot ``i``'s metrics so far as the vector info's ``metrics_*`` entries."""
        return self.metrics.flat(i, self.success(i))
