"""Skill parameters and tiers of scripted robots, the reaction-delay buffer and motion primitives.

A scripted robot acts on its own :class:`Percept` (the same noise as everyone). Its *reaction
delay* applies to what it sees of the world (ball, other bodies): it decides on the percept that
old. Its own pose estimate is the current one, as a robot's walking controller closes its own
loop much faster than its game-level decisions.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from numbers import Real

import numpy as np

from soccer_env.geometry import wrap_angle
from soccer_env.state import Percept, WorldState

# The env's default robot limits (issue 2, paper section III-A); the env clips to the robot's own.
VX_MIN, VX_MAX = -0.6, 2.0  # m/s, body-frame forward/backward
VY_MAX = 0.6  # m/s, body-frame sideways
OMEGA_MAX = 2.0  # rad/s
BALL_RADIUS = 0.11  # m, size-5 ball
KICK_MARGIN = 0.15  # m, reach beyond robot radius + ball radius
BRAKE = 1.0  # m/s^2, planned deceleration: below the env's default limits (1.5 fwd, 1.0 side)


def _is_real(x: object) -> bool:
    return isinstance(x, Real) and not isinstance(x, bool) and not math.isnan(x)


@dataclass(frozen=True)
class Skill:
    """How good a scripted robot is."""

    speed_fraction: float = 0.75  # (0, 1], fraction of every velocity limit it uses
    reaction_delay: float = 0.2  # s >= 0, age of the percept it decides on
    aggressiveness: float = 0.5  # [0, 1], how close it goes / how hard it commits

    def __post_init__(self) -> None:
        sf, rd, ag = self.speed_fraction, self.reaction_delay, self.aggressiveness
        if not (_is_real(sf) and 0.0 < sf <= 1.0):
            raise ValueError(f"speed_fraction: must be in (0, 1], got {sf!r}")
        if not (_is_real(rd) and math.isfinite(rd) and rd >= 0.0):
            raise ValueError(f"reaction_delay: must be a finite number >= 0 s, got {rd!r}")
        if not (_is_real(ag) and 0.0 <= ag <= 1.0):
            raise ValueError(f"aggressiveness: must be in [0, 1], got {ag!r}")


TIERS: dict[str, Skill] = {
    "easy": Skill(speed_fraction=0.5, reaction_delay=0.4, aggressiveness=0.2),
    "medium": Skill(speed_fraction=0.75, reaction_delay=0.2, aggressiveness=0.5),
    "hard": Skill(speed_fraction=1.0, reaction_delay=0.05, aggressiveness=0.9),
}


def resolve_skill(
    tier: str = "medium",
    speed_fraction: float | None = None,
    reaction_delay: float | None = None,
    aggressiveness: float | None = None,
) -> Skill:
    """The tier's defaults with any explicit parameter overriding it (validated)."""
    if tier not in TIERS:
        raise ValueError(f"tier: unknown tier {tier!r}; valid tiers: {list(TIERS)}")
    base = TIERS[tier]
    return Skill(
        speed_fraction=base.speed_fraction if speed_fraction is None else speed_fraction,
        reaction_delay=base.reaction_delay if reaction_delay is None else reaction_delay,
        aggressiveness=base.aggressiveness if aggressiveness is None else aggressiveness,
    )


def robot_index(state: WorldState, name: str, field: str = "target") -> int:
    """Index of robot ``name`` (``ValueError`` naming ``field`` and the available robots)."""
    if name not in state.robot_names:
        raise ValueError(f"{field}: no robot named {name!r}; available: {list(state.robot_names)}")
    return state.robot_names.index(name)


class ScriptedRobot:
    """Base of the skilled opponents: reaction-delay ring buffer, limits, safe output.

    Subclasses implement :meth:`decide` and return an unclipped SI body-frame command.
    """

    def __init__(
        self,
        tier: str = "medium",
        speed_fraction: float | None = None,
        reaction_delay: float | None = None,
        aggressiveness: float | None = None,
    ) -> None:
        self.skill = resolve_skill(tier, speed_fraction, reaction_delay, aggressiveness)
        self._buffer: deque[Percept] = deque()
        self._buffer_len = 0

    @property
    def v_max(self) -> float:
        return VX_MAX * self.skill.speed_fraction

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        self.rng = rng
        self.team = state.robot_team[index]
        self.radius = float(state.robot_radius[index])
        self._buffer = deque()
        self._buffer_len = 0

    def act(self, index: int, state: WorldState, percept: Percept, dt: float) -> np.ndarray:
        if self._buffer_len == 0:
            self._buffer_len = round(self.skill.reaction_delay / dt) + 1
            self._buffer = deque(maxlen=self._buffer_len)
        self._buffer.append(percept)
        seen = self._buffer[0]  # reaction_delay old once the buffer is full
        cmd = np.asarray(self.decide(index, state, percept, seen, dt), dtype=float)
        if cmd.shape != (4,) or not np.all(np.isfinite(cmd)):
            return np.zeros(4)  # inside the control loop: a safe stop, never an exception
        sf = self.skill.speed_fraction
        cmd[0] = min(max(cmd[0], VX_MIN * sf), VX_MAX * sf)
        cmd[1] = min(max(cmd[1], -VY_MAX * sf), VY_MAX * sf)
        cmd[2] = min(max(cmd[2], -OMEGA_MAX * sf), OMEGA_MAX * sf)
        cmd[3] = 1.0 if cmd[3] > 0.5 else 0.0
        return cmd

    def decide(
        self, index: int, state: WorldState, own: Percept, seen: Percept, dt: float
    ) -> np.ndarray:
        raise NotImplementedError


def turn_and_run(
    pose: np.ndarray, target: np.ndarray, v_max: float, slow_radius: float = 0.5
) -> np.ndarray:
    """Fastest way for a humanoid to cover ground: face the target and walk forward.

    Forward speed falls off with the heading error (no walking away from the target) and within
    ``slow_radius`` of it; a small sideways term removes the lateral offset while turning."""
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    dist = math.hypot(dx, dy)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    bx, by = c * dx + s * dy, -s * dx + c * dy
    err = math.atan2(by, bx)
    omega = 3.0 * err
    # Arrive, don't overshoot: never faster than what braking at BRAKE can stop within dist.
    v_arrive = min(v_max, math.sqrt(2.0 * BRAKE * dist))
    vx = v_arrive * max(0.0, math.cos(err)) ** 2 * min(1.0, dist / max(slow_radius, 1e-6))
    vy = max(-VY_MAX, min(VY_MAX, 1.5 * by))
    return np.array([vx, vy, omega, 0.0])


def hold(pose: np.ndarray, target: np.ndarray, face: np.ndarray, v_max: float) -> np.ndarray:
    """Holonomic station keeping: walk to ``target`` in any direction while facing ``face``."""
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    dist = math.hypot(dx, dy)
    speed = min(v_max, 2.5 * dist, math.sqrt(2.0 * BRAKE * dist))
    wx, wy = (dx / dist * speed, dy / dist * speed) if dist > 1e-9 else (0.0, 0.0)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    vx, vy = c * wx + s * wy, -s * wx + c * wy
    # Keep the walking direction when a limit bites (sideways/backward are slower than forward).
    scale = 1.0
    if vx > VX_MAX:
        scale = min(scale, VX_MAX / vx)
    if vx < VX_MIN:
        scale = min(scale, VX_MIN / vx)
    if abs(vy) > VY_MAX:
        scale = min(scale, VY_MAX / abs(vy))
    heading = math.atan2(face[1] - pose[1], face[0] - pose[0])
    omega = 3.0 * wrap_angle(heading - pose[2])
    return np.array([vx * scale, vy * scale, omega, 0.0])


def go_to(
    pose: np.ndarray, target: np.ndarray, face: np.ndarray, v_max: float, near: float = 1.0
) -> np.ndarray:
    """Turn and run while far from ``target``, hold it (facing ``face``) once within ``near``."""
    if math.hypot(target[0] - pose[0], target[1] - pose[1]) > near:
        return turn_and_run(pose, target, v_max, slow_radius=near)
    return hold(pose, target, face, v_max)


def search(pose: np.ndarray, fast: bool = False) -> np.ndarray:
    """Nothing known to act on: turn on the spot to sweep the camera."""
    return np.array([0.0, 0.0, (1.0 if fast else 0.6) * OMEGA_MAX, 0.0])
