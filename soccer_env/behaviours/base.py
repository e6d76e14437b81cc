"""Protocols and registry for built-in scripted actors (opponents, team-mates, humans)."""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from soccer_env.state import Percept, WorldState


class RobotBehaviour(Protocol):
    """A scripted robot. It sees only its own :class:`Percept` (the same noise as everyone)."""

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None: ...

    def act(self, index: int, state: WorldState, percept: Percept, dt: float) -> np.ndarray:
        """Command in SI units: ``(vx, vy, omega, kick)``, body frame; kick in {0, 1}. The env
        clips to the robot's limits. ``state`` is given for the behaviour's own bookkeeping
        (time, field); a fair behaviour reads positions from ``percept``."""
        ...


@dataclass
class HumanCommand:
    """What a scripted human does this control step."""

    velocity: np.ndarray  # (2,) world frame, m/s
    active: bool = True  # False: off the pitch, not collidable, not perceivable
    teleport: np.ndarray | None = None  # (2,) place the body here before moving (sudden obstacles)


class HumanBehaviour(Protocol):
    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None: ...

    def act(self, index: int, state: WorldState, dt: float) -> HumanCommand: ...


class Idle:
    """A robot that stands still."""

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        pass

    def act(self, index: int, state: WorldState, percept: Percept, dt: float) -> np.ndarray:
        return np.zeros(4)


class Standing:
    """A human who stands where they were placed."""

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        pass

    def act(self, index: int, state: WorldState, dt: float) -> HumanCommand:
        return HumanCommand(velocity=np.zeros(2))


ROBOT_BEHAVIOURS: dict[str, Callable[..., RobotBehaviour]] = {"idle": Idle}
HUMAN_BEHAVIOURS: dict[str, Callable[..., HumanBehaviour]] = {"standing": Standing}


def _lookup(table: dict[str, Callable[..., Any]], kind: str, name: str) -> Callable[..., Any]:
    if name not in table:
        close = difflib.get_close_matches(name, table, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown {kind} behaviour {name!r}; available: {sorted(table)}.{hint}")
    return table[name]


def make_robot_behaviour(name: str, **params: Any) -> RobotBehaviour:
    """Build a registered robot behaviour by name (``ValueError`` listing the valid names)."""
    return _lookup(ROBOT_BEHAVIOURS, "robot", name)(**params)


def make_human_behaviour(name: str, **params: Any) -> HumanBehaviour:
    return _lookup(HUMAN_BEHAVIOURS, "human", name)(**params)
