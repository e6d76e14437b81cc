"""Frozen configuration dataclasses for the simulator, validated on construction.

Every section can be built from a plain dict (or a TOML table) with :func:`from_dict`; unknown keys
are rejected with the closest valid name, and out-of-range values raise ``ValueError`` naming the
field and its allowed range. Units: metres, seconds, radians, kilograms.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path
from typing import Any, TypeVar

from soccer_env.state import FieldGeometry
from soccer_env.validation import is_int, unknown_name_error

T = TypeVar("T")

TASKS = ("gotoball", "match")
MAX_OBS_BODIES = 64  # K: the observation vector and its buffers grow linearly with it


def _check(name: str, value: float, lo: float, hi: float, *, lo_open: bool = False) -> None:
    """Raise ``ValueError`` unless ``lo <= value <= hi`` (``lo < value`` when ``lo_open``)."""
    ok = (isinstance(value, (int, float)) and math.isfinite(value)) or value == math.inf
    if ok:
        ok = (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        left = "(" if lo_open else "["
        raise ValueError(f"{name} must be in {left}{lo}, {hi}], got {value!r}")


def unknown_key_error(kind: str, key: str, valid: list[str] | tuple[str, ...]) -> ValueError:
    """The error for an unknown option: names it, the closest valid name and the valid ones."""
    return unknown_name_error(kind, key, valid)


@dataclass(frozen=True)
class FieldConfig:
    """The pitch: RoboCup adult size by default."""

    length: float = 14.0  # m, goal line to goal line
    width: float = 9.0  # m, touch line to touch line
    goal_width: float = 2.6  # m, between the posts
    goal_depth: float = 0.6  # m, drawn behind the goal line
    border: float = 1.0  # m, run-off strip between the lines and the walls
    centre_circle_radius: float = 1.5  # m
    penalty_area_length: float = 3.0  # m, drawn only
    penalty_area_width: float = 6.0  # m, drawn only

    def __post_init__(self) -> None:
        _check("field.length", self.length, 2.0, 100.0)
        _check("field.width", self.width, 2.0, 100.0)
        _check("field.goal_width", self.goal_width, 0.0, self.width, lo_open=True)
        _check("field.goal_depth", self.goal_depth, 0.0, self.border)
        _check("field.border", self.border, 0.2, 10.0)
        _check("field.centre_circle_radius", self.centre_circle_radius, 0.0, self.width / 2)
        _check("field.penalty_area_length", self.penalty_area_length, 0.0, self.length / 2)
        _check("field.penalty_area_width", self.penalty_area_width, 0.0, self.width)

    @property
    def geometry(self) -> FieldGeometry:
        return FieldGeometry(length=self.length, width=self.width, goal_width=self.goal_width)


@dataclass(frozen=True)
class RobotConfig:
    """A humanoid as a disc with the paper's body-frame velocity model (section III-A)."""

    radius: float = 0.3  # m
    mass: float = 35.0  # kg
    vx_max: float = 2.0  # m/s, forward speed limit
    vx_min: float = -0.6  # m/s, backward speed limit (negative)
    vy_max: float = 0.6  # m/s, sideways speed limit (symmetric)
    omega_max: float = 2.0  # rad/s, turning rate limit (symmetric)
    ax_max: float = 1.5  # m/s^2, forward/backward acceleration limit
    ay_max: float = 1.0  # m/s^2, sideways acceleration limit
    alpha_max: float = 4.0  # rad/s^2, angular acceleration limit
    kick_reach: float = 0.15  # m, max gap between robot edge and ball edge for a kick
    kick_cone: float = 0.8  # rad, max bearing of the ball from the heading for a kick
    kick_speed: float = 4.0  # m/s, ball speed right after a kick
    kick_cooldown: float = 0.5  # s, between two kicks of the same robot
    reach_distance: float = 0.15  # m, robot-edge-to-ball-edge gap that counts as "at the ball"

    def __post_init__(self) -> None:
        _check("robot.radius", self.radius, 0.05, 2.0)
        _check("robot.mass", self.mass, 0.1, 1000.0)
        _check("robot.vx_max", self.vx_max, 0.0, 20.0, lo_open=True)
        _check("robot.vx_min", self.vx_min, -20.0, 0.0)
        _check("robot.vy_max", self.vy_max, 0.0, 20.0)
        _check("robot.omega_max", self.omega_max, 0.0, 50.0, lo_open=True)
        _check("robot.ax_max", self.ax_max, 0.0, 100.0, lo_open=True)
        _check("robot.ay_max", self.ay_max, 0.0, 100.0, lo_open=True)
        _check("robot.alpha_max", self.alpha_max, 0.0, 500.0, lo_open=True)
        _check("robot.kick_reach", self.kick_reach, 0.0, 2.0)
        _check("robot.kick_cone", self.kick_cone, 0.0, math.pi)
        _check("robot.kick_speed", self.kick_speed, 0.0, 30.0)
        _check("robot.kick_cooldown", self.kick_cooldown, 0.0, 10.0)
        _check("robot.reach_distance", self.reach_distance, 0.0, 2.0)


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation vs policy frequency and the ball's rolling resistance."""

    physics_hz: float = 100.0  # Hz, pymunk substep rate
    control_hz: float = 20.0  # Hz, one env step; physics_hz must be a multiple of it
    ball_radius: float = 0.11  # m, size-5 ball
    ball_mass: float = 0.43  # kg
    ball_rolling_decel: float = 0.6  # m/s^2, Coulomb rolling resistance (grass)
    ball_damping: float = 0.3  # 1/s, speed-proportional drag on top of it
    ball_elasticity: float = 0.6  # restitution against walls and bodies
    human_mass: float = 80.0  # kg (humans are kinematic; used for drawing only)

    def __post_init__(self) -> None:
        _check("physics.physics_hz", self.physics_hz, 1.0, 10_000.0)
        _check("physics.control_hz", self.control_hz, 0.1, self.physics_hz)
        ratio = self.physics_hz / self.control_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"physics.physics_hz must be an integer multiple of physics.control_hz, "
                f"got {self.physics_hz} / {self.control_hz} = {ratio}"
            )
        _check("physics.ball_radius", self.ball_radius, 0.01, 1.0)
        _check("physics.ball_mass", self.ball_mass, 0.01, 10.0)
        _check("physics.ball_rolling_decel", self.ball_rolling_decel, 0.0, 20.0)
        _check("physics.ball_damping", self.ball_damping, 0.0, 20.0)
        _check("physics.ball_elasticity", self.ball_elasticity, 0.0, 1.0)
        _check("physics.human_mass", self.human_mass, 1.0, 500.0)

    @property
    def substeps(self) -> int:
        return round(self.physics_hz / self.control_hz)

    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_hz


@dataclass(frozen=True)
class TaskConfig:
    """What the episode is about, when it ends, and the reward weights.

    ``gotoball``: reach the ball (robot edge within ``robot.reach_distance`` of the ball edge).
    ``match``: score in the opponent goal; the ball is dropped back in when it goes out.
    """

    kind: str = "gotoball"  # "gotoball" | "match"
    time_limit: float = 30.0  # s, truncation (a scenario may override it)
    end_on_goal: bool = True  # match: terminate on a goal (else restart from the centre)
    ball_out: str = "drop"  # ball over a line (not a goal): "drop" back in, or "end" the episode
    progress_weight: float = 1.0  # per metre of distance-to-ball reduction (gotoball)
    collision_penalty: float = 1.0  # per new collision
    time_penalty: float = 0.01  # per control step
    success_bonus: float = 10.0  # on reaching the ball (gotoball)
    goal_reward: float = 10.0  # match: +scored / -conceded
    ball_progress_weight: float = 0.5  # match: per metre the ball moves toward the opponent goal

    def __post_init__(self) -> None:
        if self.kind not in TASKS:
            raise ValueError(f"task.kind must be one of {list(TASKS)}, got {self.kind!r}")
        _check("task.time_limit", self.time_limit, 0.0, 1e6, lo_open=True)
        if self.ball_out not in ("drop", "end"):
            raise ValueError(f"task.ball_out must be one of ['drop', 'end'], got {self.ball_out!r}")
        for name in (
            "progress_weight",
            "collision_penalty",
            "time_penalty",
            "success_bonus",
            "goal_reward",
            "ball_progress_weight",
        ):
            _check(f"task.{name}", getattr(self, name), 0.0, 1e6)


@dataclass(frozen=True)
class EnvConfig:
    """Everything an env needs. ``scenario`` is a name, a ``Scenario`` or None (the task's
    default scenario); ``perception`` is passed untouched to ``make_perception`` (None = ground
    truth) unless the scenario overrides it."""

    field: FieldConfig = dc_field(default_factory=FieldConfig)
    robot: RobotConfig = dc_field(default_factory=RobotConfig)
    physics: PhysicsConfig = dc_field(default_factory=PhysicsConfig)
    task: TaskConfig = dc_field(default_factory=TaskConfig)
    perception: Any = None
    scenario: Any = None
    n_obs_bodies: int = 6  # K nearest perceived bodies in the observation vector

    def __post_init__(self) -> None:
        for name, cls in _SECTIONS.items():
            value = getattr(self, name)
            if isinstance(value, dict):
                object.__setattr__(self, name, from_dict(cls, value, prefix=name))
            elif not isinstance(value, cls):
                raise ValueError(f"{name} must be a {cls.__name__} or a dict, got {value!r}")
        k = self.n_obs_bodies
        if not is_int(k) or not 0 <= k <= MAX_OBS_BODIES:
            raise ValueError(
                f"n_obs_bodies must be an int in [0, {MAX_OBS_BODIES}] (bodies in the "
                f"observation vector, 6 entries each), got {k!r}"
            )
        object.__setattr__(self, "n_obs_bodies", int(k))


_SECTIONS: dict[str, type] = {
    "field": FieldConfig,
    "robot": RobotConfig,
    "physics": PhysicsConfig,
    "task": TaskConfig,
}


def from_dict(cls: type[T], data: dict[str, Any], *, prefix: str = "") -> T:
    """Build the dataclass ``cls`` from ``data``, rejecting unknown keys with the closest name."""
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    for key in data:
        if key not in names:
            raise unknown_key_error(f"{prefix or cls.__name__} option", key, names)
    return cls(**data)


def make_config(config: EnvConfig | dict[str, Any] | None = None, **overrides: Any) -> EnvConfig:
    """An :class:`EnvConfig` from a config (or dict) plus keyword overrides.

    Overrides of a section may be dicts that update only the given keys, e.g.
    ``make_config(robot={"vx_max": 1.5})``; the kind of task may be given as ``task="match"``.
    """
    if config is None:
        base = EnvConfig()
    elif isinstance(config, EnvConfig):
        base = config
    elif isinstance(config, dict):
        base = from_dict(EnvConfig, config, prefix="env")
    else:
        raise ValueError(f"config must be an EnvConfig, a dict or None, got {config!r}")
    names = [f.name for f in dataclasses.fields(EnvConfig)]
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in names:
            raise unknown_key_error("keyword argument", key, [*names, "render_mode"])
        if key == "task" and isinstance(value, str):
            value = {"kind": value}
        if key in _SECTIONS and isinstance(value, dict):
            current = getattr(base, key)
            for k in value:
                if k not in {f.name for f in dataclasses.fields(current)}:
                    names_k = [f.name for f in dataclasses.fields(current)]
                    raise unknown_key_error(f"{key} option", k, names_k)
            value = dataclasses.replace(current, **value)
        changes[key] = value
    return dataclasses.replace(base, **changes) if changes else base


def load_config_toml(path: str | Path) -> EnvConfig:
    """An :class:`EnvConfig` from a TOML file with optional tables [field], [robot], ..."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    return from_dict(EnvConfig, data, prefix="env")
