"""Scripted humans: referees walking waypoints, robot handlers, sudden obstacles (paper Fig. 13).

Humans are driven by ground truth (they are the scenario, not agents). An inactive human is
parked off the pitch at :func:`parking_spot` (teleported there on becoming inactive and at the
first step) and reported ``active=False``, so the env makes it non-collidable and imperceptible.
Registered in :data:`~soccer_env.behaviours.base.HUMAN_BEHAVIOURS` as ``referee``, ``handler``
and ``sudden``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real

import numpy as np

from soccer_env.behaviours.base import HUMAN_BEHAVIOURS, HumanCommand
from soccer_env.behaviours.skill import robot_index
from soccer_env.state import FieldGeometry, WorldState

_PARK_GAP = 0.7  # m: beyond the touchline, inside the run-off border, where handlers wait


def parking_spot(field: FieldGeometry, index: int) -> np.ndarray:
    """Off-pitch waiting place of human ``index``: spaced along the far (+y) touchline."""
    x = -field.half_length + 1.0 + 0.8 * index
    return np.array([min(x, field.half_length - 1.0), field.half_width + _PARK_GAP])


def _positive(name: str, value: object, allow_zero: bool = False, allow_inf: bool = False) -> float:
    # Rejects `value < 0` / `value <= 0`, i.e. `not value >= 0` / `not value > 0` once NaN is
    # excluded, written with < and <= because numbers.Real declares only __lt__ and __le__.
    if (
        not isinstance(value, Real)
        or isinstance(value, bool)
        or math.isnan(value)
        or (value < 0 if allow_zero else value <= 0)
        or not (allow_inf or math.isfinite(value))
    ):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(
            f"{name}: must be a {'' if allow_inf else 'finite '}number {bound}, got {value!r}"
        )
    return float(value)


def _point(name: str, value: object) -> np.ndarray:
    p = np.asarray(value, dtype=float) if value is not None else None
    if p is None or p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: expected a finite [x, y] in metres, got {value!r}")
    return p


def _walk(pos: np.ndarray, target: np.ndarray, speed: float, dt: float) -> tuple[np.ndarray, bool]:
    """Velocity toward ``target`` that lands on it exactly; True once there."""
    d = target - pos
    dist = float(np.hypot(d[0], d[1]))
    if dist <= 1e-3:
        return np.zeros(2), True
    return d / dist * min(speed, dist / dt), False


class Referee:
    """Walks through ``waypoints`` at ``speed``, pausing ``pause`` seconds at each, looping.

    :param waypoints: ``[[x, y], ...]`` (m), at least one.
    :param speed: walking speed (m/s, > 0).
    :param pause: wait at each waypoint (s, >= 0).
    :param loop: start again from the first waypoint after the last (else stay at the last).
    """

    def __init__(
        self,
        waypoints: Sequence[Sequence[float]] = ((0.0, 3.0), (0.0, -3.0)),
        speed: float = 1.0,
        pause: float = 1.0,
        loop: bool = True,
    ) -> None:
        wp = np.asarray(waypoints, dtype=float)
        if wp.ndim != 2 or wp.shape[0] < 1 or wp.shape[1] != 2 or not np.all(np.isfinite(wp)):
            raise ValueError(
                f"waypoints: expected [[x, y], ...] with at least one point, got {waypoints!r}"
            )
        self.waypoints = wp
        self.speed = _positive("speed", speed)
        self.pause = _positive("pause", pause, allow_zero=True)
        self.loop = bool(loop)

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        self._next = 0
        self._wait = 0.0
        self.visited: list[int] = []  # waypoint indices reached, in order (diagnostic)

    def act(self, index: int, state: WorldState, dt: float) -> HumanCommand:
        if self._wait > 1e-9:  # tolerance: a pause of n * dt lasts n steps, not n + 1
            self._wait -= dt
            return HumanCommand(velocity=np.zeros(2))
        pos = state.human_position[index]
        vel, there = _walk(pos, self.waypoints[self._next], self.speed, dt)
        if there:
            self.visited.append(self._next)
            self._wait = self.pause
            if self._next + 1 < len(self.waypoints):
                self._next += 1
            elif self.loop:
                self._next = 0
        return HumanCommand(velocity=vel)


class Handler:
    """A robot handler: off the pitch until ``entry_time``, then steps on at the nearest touchline
    point, walks to ``position`` and stays; at ``exit_time`` walks back off and becomes inactive.

    :param position: where on the pitch to stand ``[x, y]`` (m).
    :param entry_time: when to step on (s, >= 0).
    :param exit_time: when to start walking off (s, > entry_time; ``inf`` = never).
    :param speed: walking speed (m/s, > 0).
    """

    def __init__(
        self,
        position: Sequence[float] = (0.0, 3.5),
        entry_time: float = 0.0,
        exit_time: float = math.inf,
        speed: float = 1.0,
    ) -> None:
        self.position = _point("position", position)
        self.entry_time = _positive("entry_time", entry_time, allow_zero=True)
        self.exit_time = _positive("exit_time", exit_time, allow_inf=True)
        if self.exit_time <= self.entry_time:
            raise ValueError(
                f"exit_time: must be > entry_time ({self.entry_time}), got {self.exit_time!r}"
            )
        self.speed = _positive("speed", speed)

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        field = state.field
        side = 1.0 if self.position[1] >= 0.0 else -1.0
        self.gate = np.array([self.position[0], side * (field.half_width + 0.5)])
        self.park = parking_spot(field, index)
        self.phase = "waiting"  # waiting -> entering -> standing -> leaving -> gone
        self._parked = False

    def act(self, index: int, state: WorldState, dt: float) -> HumanCommand:
        t = state.time
        pos = state.human_position[index]
        if self.phase == "waiting":
            if t < self.entry_time:
                teleport = None if self._parked else self.park
                self._parked = True
                return HumanCommand(velocity=np.zeros(2), active=False, teleport=teleport)
            self.phase = "entering"
            pos = self.gate
            vel, _ = _walk(pos, self.position, self.speed, dt)
            return HumanCommand(velocity=vel, teleport=self.gate.copy())
        if self.phase in ("entering", "standing") and t >= self.exit_time:
            self.phase = "leaving"
        if self.phase == "entering":
            vel, there = _walk(pos, self.position, self.speed, dt)
            if there:
                self.phase = "standing"
            return HumanCommand(velocity=vel)
        if self.phase == "standing":
            return HumanCommand(velocity=np.zeros(2))
        if self.phase == "leaving":
            vel, there = _walk(pos, self.gate, self.speed, dt)
            if not there:
                return HumanCommand(velocity=vel)
            self.phase = "gone"
            return HumanCommand(velocity=np.zeros(2), active=False, teleport=self.park.copy())
        return HumanCommand(velocity=np.zeros(2), active=False)


class Sudden:
    """The paper's Fig. 13 test: an obstacle that appears in front of a robot.

    Inactive (parked) until ``time``; at the first step at or after it, teleports ``distance`` m
    in front of robot ``target`` along its true heading (clipped to the field lines), stands there
    for ``duration`` s, then is parked again.

    :param time: appearance time (s, >= 0).
    :param distance: centre distance in front of the target (m, > 0).
    :param duration: how long it stays (s, > 0; ``inf`` = for the rest of the episode).
    :param target: name of the robot it jumps in front of.
    """

    def __init__(
        self,
        time: float = 2.0,
        distance: float = 1.0,
        duration: float = 3.0,
        target: str = "blue_0",
    ) -> None:
        self.time = _positive("time", time, allow_zero=True)
        self.distance = _positive("distance", distance)
        self.duration = _positive("duration", duration, allow_inf=True)
        if not isinstance(target, str):
            raise ValueError(f"target: expected a robot name such as 'blue_0', got {target!r}")
        self.target = target

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        self.target_index = robot_index(state, self.target)
        self.park = parking_spot(state.field, index)
        self.appeared_at: float | None = None
        self.spot: np.ndarray | None = None
        self._parked = False
        self._left = False

    def act(self, index: int, state: WorldState, dt: float) -> HumanCommand:
        t = state.time
        still = np.zeros(2)
        if self.appeared_at is None:
            if t + 1e-9 < self.time:
                teleport = None if self._parked else self.park
                self._parked = True
                return HumanCommand(velocity=still, active=False, teleport=teleport)
            x, y, th = state.robot_pose[self.target_index]
            # In front of the target, but on the pitch (a robot facing a line from near it
            # would otherwise put the body in the run-off or the wall).
            f = state.field
            self.spot = np.array(
                [
                    min(max(x + self.distance * math.cos(th), -f.half_length), f.half_length),
                    min(max(y + self.distance * math.sin(th), -f.half_width), f.half_width),
                ]
            )
            self.appeared_at = t
            return HumanCommand(velocity=still, teleport=self.spot.copy())
        if t - self.appeared_at + 1e-9 < self.duration:
            return HumanCommand(velocity=still)
        if not self._left:
            self._left = True
            return HumanCommand(velocity=still, active=False, teleport=self.park.copy())
        return HumanCommand(velocity=still, active=False)


HUMAN_BEHAVIOURS.update({"referee": Referee, "handler": Handler, "sudden": Sudden})
