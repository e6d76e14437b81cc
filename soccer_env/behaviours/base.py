"""Protocols and registry for built-in scripted actors (opponents, team-mates, humans)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from soccer_env.state import Percept, WorldState
from soccer_env.validation import check_params, closest_hint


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
        hint = closest_hint(name, table)
        raise ValueError(f"unknown {kind} behaviour {name!r}; available: {sorted(table)}.{hint}")
    return table[name]


def check_behaviour_params(kind: str, name: str, params: dict[str, Any]) -> None:
    """``ValueError`` (with "did you mean") for a parameter the ``kind`` ("robot" or "human")
    behaviour ``name`` does not take, checked against its constructor's signature; an unknown
    behaviour name is the same error as :func:`make_robot_behaviour` gives."""
    table = ROBOT_BEHAVIOURS if kind == "robot" else HUMAN_BEHAVIOURS
    check_params(f"{kind} behaviour {name!r}", _lookup(table, kind, name), params)


def make_robot_behaviour(name: str, **params: Any) -> RobotBehaviour:
    """Build a registered robot behaviour by name (``ValueError`` listing the valid names, or
    naming an unknown parameter with the closest valid one)."""
    check_behaviour_params("robot", name, params)
    return ROBOT_BEHAVIOURS[name](**params)


def make_human_behaviour(name: str, **params: Any) -> HumanBehaviour:
    """Build a registered human behaviour by name (errors as :func:`make_robot_behaviour`)."""
    check_behaviour_params("human", name, params)
    return HUMAN_BEHAVIOURS[name](**params)
