"""Scenarios as data: who stands where, who is scripted, where the ball is, what perception.

A :class:`Scenario` lists robots per team (a start pose or a spawn region, and a behaviour name
with parameters or ``"external"`` for an agent the caller controls), humans (position or region,
radius, behaviour), the ball (position or region), an optional perception override and time limit.
Scenarios load from TOML (:func:`load_scenario`) or dicts (:func:`scenario_from_dict`); unknown keys
are rejected with the closest valid name.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from soccer_env.config import TASKS, FieldConfig, unknown_key_error
from soccer_env.validation import check_params, is_real

EXTERNAL = "external"
TEAMS = ("blue", "red")
# Perception memory grows with robots x (robots + humans): two full teams and 64 humans keep it
# small (docs/performance.md).
MAX_ROBOTS, MAX_HUMANS = 22, 64


def _tuple(name: str, value: Any, n: int) -> tuple[float, ...] | None:
    if value is None:
        return None
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
        raise ValueError(f"{name} must be {n} numbers, got {value!r}")
    items = tuple(value)
    if len(items) != n or not all(is_real(v) and math.isfinite(v) for v in items):
        raise ValueError(f"{name} must be {n} finite numbers, got {value!r}")
    return tuple(float(v) for v in items)


def _heading(name: str, value: Any) -> float | None:
    if value is None:
        return None
    if not (is_real(value) and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number (rad), got {value!r}")
    return float(value)


def _params(owner: str, behaviour: str, params: Any, kind: str) -> None:
    """A table of parameters with string keys; for a registered behaviour, names it takes."""
    if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        raise ValueError(f"{owner}.params must be a table/dict of named values, got {params!r}")
    import soccer_env.behaviours  # noqa: F401  (registers the built-in behaviours)
    from soccer_env.behaviours.base import HUMAN_BEHAVIOURS, ROBOT_BEHAVIOURS

    table = ROBOT_BEHAVIOURS if kind == "robot" else HUMAN_BEHAVIOURS
    if behaviour in table:  # an unknown name is the env's error (it may be registered later)
        try:
            check_params(f"{kind} behaviour {behaviour!r}", table[behaviour], params)
        except ValueError as exc:
            raise ValueError(f"{owner}.params: {exc}") from None


def _region(name: str, value: Any) -> tuple[float, ...] | None:
    """``(x_min, x_max, y_min, y_max)``, min <= max."""
    out = _tuple(name, value, 4)
    if out is not None and (out[0] > out[1] or out[2] > out[3]):
        raise ValueError(f"{name} must be (x_min, x_max, y_min, y_max) with min <= max, got {out}")
    return out


def _placement(owner: str, fixed: str, fixed_value: Any, region_value: Any) -> None:
    if (fixed_value is None) == (region_value is None):
        raise ValueError(f"{owner}: give exactly one of {fixed!r} or 'region'")


@dataclass(frozen=True)
class RobotSpec:
    """One robot. Robots are named ``<team>_<k>`` in order of appearance within their team."""

    team: str  # "blue" (attacks +x) | "red" (attacks -x)
    pose: tuple[float, float, float] | None = None  # x (m), y (m), theta (rad)
    region: tuple[float, float, float, float] | None = None  # x_min, x_max, y_min, y_max (m)
    heading: float | None = None  # rad, with ``region``; None: uniformly random
    behaviour: str = EXTERNAL  # "external" or a registered robot behaviour name
    params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.team not in TEAMS:
            raise ValueError(f"robot.team must be one of {list(TEAMS)}, got {self.team!r}")
        object.__setattr__(self, "pose", _tuple("robot.pose", self.pose, 3))
        object.__setattr__(self, "region", _region("robot.region", self.region))
        object.__setattr__(self, "heading", _heading("robot.heading", self.heading))
        _placement("robot", "pose", self.pose, self.region)
        if not isinstance(self.behaviour, str) or not self.behaviour:
            raise ValueError(f"robot.behaviour must be a non-empty name, got {self.behaviour!r}")
        if self.behaviour != EXTERNAL:
            _params("robot", self.behaviour, self.params, "robot")
        elif not isinstance(self.params, dict):
            raise ValueError(f"robot.params must be a table/dict, got {self.params!r}")

    @property
    def external(self) -> bool:
        return self.behaviour == EXTERNAL


OPPONENT_REGION = (-1.0, 5.0, -4.0, 4.0)  # m: the red side of midfield, beside the ball's region


def red_opponent(behaviour: str, tier: str, target: str = "blue_0", **params: Any) -> RobotSpec:
    """A scripted red robot starting anywhere in :data:`OPPONENT_REGION`, facing the blue goal;
    an interceptor or marker aims at ``target``; ``params`` are further behaviour parameters."""
    table: dict[str, Any] = {"tier": tier, **params}
    if behaviour in ("interceptor", "marker"):
        table["target"] = target
    return RobotSpec(
        team="red", region=OPPONENT_REGION, heading=math.pi, behaviour=behaviour, params=table
    )


@dataclass(frozen=True)
class HumanSpec:
    """A referee, handler or static obstacle: a moving (or standing) disc."""

    position: tuple[float, float] | None = None  # m
    region: tuple[float, float, float, float] | None = None  # x_min, x_max, y_min, y_max (m)
    radius: float = 0.25  # m
    behaviour: str = "standing"  # a registered human behaviour name
    params: dict[str, Any] = field(default_factory=dict)
    active: bool = True  # False: starts off the pitch (its behaviour may bring it on)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _tuple("human.position", self.position, 2))
        object.__setattr__(self, "region", _region("human.region", self.region))
        _placement("human", "position", self.position, self.region)
        if not (is_real(self.radius) and 0.05 <= self.radius <= 3.0):
            raise ValueError(f"human.radius must be in [0.05, 3.0] m, got {self.radius!r}")
        object.__setattr__(self, "radius", float(self.radius))
        if not isinstance(self.behaviour, str) or not self.behaviour:
            raise ValueError(f"human.behaviour must be a non-empty name, got {self.behaviour!r}")
        _params("human", self.behaviour, self.params, "human")
        if not isinstance(self.active, (bool, np.bool_)):
            raise ValueError(f"human.active must be true or false, got {self.active!r}")
        object.__setattr__(self, "active", bool(self.active))


@dataclass(frozen=True)
class Scenario:
    """A named starting situation. ``perception`` (if not None) replaces the env's perception
    config; ``time_limit`` (if not None) replaces the task's default (a time limit the caller
    gives wins); ``task`` (if not None) is the task kind the env builds when the caller names
    none."""

    name: str
    robots: tuple[RobotSpec, ...]
    humans: tuple[HumanSpec, ...] = ()
    ball: tuple[float, float] | None = None  # m
    ball_region: tuple[float, float, float, float] | None = None  # x_min, x_max, y_min, y_max
    perception: Any = None
    time_limit: float | None = None  # s
    description: str = ""
    task: str | None = None  # the task the scene is for ("gotoball" | "match"); None: either

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"scenario.name must be a non-empty string, got {self.name!r}")
        for kind, entries, most in (
            ("robots", self.robots, MAX_ROBOTS),
            ("humans", self.humans, MAX_HUMANS),
        ):
            if len(entries) > most:
                raise ValueError(f"scenario.{kind} must list at most {most}, got {len(entries)}")
        robots = tuple(_build(RobotSpec, r, "robot", i) for i, r in enumerate(self.robots))
        humans = tuple(_build(HumanSpec, h, "human", j) for j, h in enumerate(self.humans))
        if not robots:
            raise ValueError("scenario.robots must list at least one robot")
        object.__setattr__(self, "robots", robots)
        object.__setattr__(self, "humans", humans)
        object.__setattr__(self, "ball", _tuple("scenario.ball", self.ball, 2))
        object.__setattr__(self, "ball_region", _region("scenario.ball_region", self.ball_region))
        if self.ball is None and self.ball_region is None:
            object.__setattr__(self, "ball", (0.0, 0.0))
        elif self.ball is not None and self.ball_region is not None:
            raise ValueError("scenario: give at most one of 'ball' or 'ball_region'")
        if self.time_limit is not None and not (
            is_real(self.time_limit) and 0 < self.time_limit <= 1e6
        ):
            raise ValueError(f"scenario.time_limit must be in (0, 1e6] s, got {self.time_limit!r}")
        if self.task is not None and self.task not in TASKS:
            raise ValueError(
                f"scenario.task must be one of {list(TASKS)} or absent, got {self.task!r}"
            )

    def robot_names(self) -> tuple[str, ...]:
        counts = {t: 0 for t in TEAMS}
        names = []
        for r in self.robots:
            names.append(f"{r.team}_{counts[r.team]}")
            counts[r.team] += 1
        return tuple(names)

    def external_names(self) -> tuple[str, ...]:
        return tuple(n for n, r in zip(self.robot_names(), self.robots, strict=True) if r.external)

    def with_tier(self, tier: str) -> Scenario:
        """A copy with every scripted robot's skill ``tier`` param set (external robots kept)."""
        robots = tuple(
            r if r.external else dataclasses.replace(r, params={**r.params, "tier": tier})
            for r in self.robots
        )
        return dataclasses.replace(self, robots=robots)

    def with_behaviours(self, behaviours: dict[str, tuple[str, dict[str, Any]]]) -> Scenario:
        """A copy with some robots' behaviours replaced: ``{name: (behaviour, params)}``."""
        robots = []
        for name, r in zip(self.robot_names(), self.robots, strict=True):
            if name in behaviours:
                b, p = behaviours[name]
                r = dataclasses.replace(r, behaviour=b, params=dict(p))
            robots.append(r)
        return dataclasses.replace(self, robots=tuple(robots))


def _build(cls: type, value: Any, kind: str, index: int) -> Any:
    """``cls(**value)``; errors name the entry, as ``robots[1].pose`` or ``humans[0]``."""
    if isinstance(value, cls):
        return value
    entry = f"{kind}s[{index}]"
    if not isinstance(value, dict):
        raise ValueError(f"{entry} must be a table/dict, got {value!r}")
    fields = dataclasses.fields(cls)
    names = [f.name for f in fields]
    for key in value:
        if key not in names:
            raise ValueError(f"{entry}: {unknown_key_error(f'{kind} key', key, names)}")
    for f in fields:
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if required and f.name not in value:
            raise ValueError(f"{entry}: missing required key {f.name!r}")
    try:
        return cls(**value)
    except ValueError as exc:
        msg = str(exc)
        for sep in (".", ":", " "):
            if msg.startswith(kind + sep):
                raise ValueError(entry + msg[len(kind) :]) from None
        raise ValueError(f"{entry}: {msg}") from None


def scenario_from_dict(data: dict[str, Any]) -> Scenario:
    """A :class:`Scenario` from plain data (as loaded from TOML)."""
    names = [f.name for f in dataclasses.fields(Scenario)]
    for key in data:
        if key not in names:
            raise unknown_key_error("scenario key", key, names)
    return Scenario(
        **{**data, "robots": tuple(data.get("robots", ())), "humans": tuple(data.get("humans", ()))}
    )


def load_scenario(path: str | Path) -> Scenario:
    """A :class:`Scenario` from a TOML file (see ``soccer_env/scenarios/data`` for examples)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    try:
        return scenario_from_dict(data)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def check_scenario_fits(scenario: Scenario, field: FieldConfig) -> None:
    """``ValueError`` (naming the scenario, the entry and the allowed range) unless every start
    placement lies on the pitch: robot and ball positions and regions inside the field lines,
    humans (who may wait off the pitch, as at :func:`~soccer_env.behaviours.humans.parking_spot`)
    inside the walls of the run-off border: the whole disc of an active human, the centre of an
    inactive one (it is not in the physics space until it becomes active). The env calls this when
    it is built."""
    hl, hw = field.length / 2.0, field.width / 2.0

    def check(entry: str, where: str, xs: tuple[float, float], ys: tuple[float, float], margin):
        lx, ly = hl + margin, hw + margin
        if min(xs) < -lx or max(xs) > lx or min(ys) < -ly or max(ys) > ly:
            raise ValueError(
                f"scenario {scenario.name!r}: {entry} must lie {where}: x in [{-lx:g}, {lx:g}] m "
                f"and y in [{-ly:g}, {ly:g}] m, got x {_span(xs)}, y {_span(ys)}"
            )

    def spans(point: tuple[float, ...] | None, region: tuple[float, ...] | None):
        if point is not None:
            return (point[0], point[0]), (point[1], point[1]), "position"
        assert region is not None
        return (region[0], region[1]), (region[2], region[3]), "region"

    lines = "inside the field lines"
    for name, r in zip(scenario.robot_names(), scenario.robots, strict=True):
        xs, ys, kind = spans(r.pose, r.region)
        check(f"robot {name} {'pose' if kind == 'position' else kind}", lines, xs, ys, 0.0)
    for j, h in enumerate(scenario.humans):
        xs, ys, kind = spans(h.position, h.region)
        if h.active:  # a disc in the space: all of it inside the walls
            inside = f"inside the walls ({field.border:g} m run-off less its radius {h.radius:g} m)"
            margin = field.border - h.radius
        else:  # off the pitch and out of the space until its behaviour brings it on
            inside = f"inside the walls ({field.border:g} m run-off; inactive: centre only)"
            margin = field.border
        check(f"human {j} {kind}", inside, xs, ys, margin)
    xs, ys, kind = spans(scenario.ball, scenario.ball_region)
    check(f"ball {kind}", lines, xs, ys, 0.0)


def check_start_overlaps(scenario: Scenario, robot_radius: float, ball_radius: float) -> None:
    """``ValueError`` naming the scenario and both bodies if two fixed start placements overlap:
    robots, active humans (inactive ones are off the pitch at the start) and the ball. Spawn
    regions are drawn clear of everything by :func:`sample_start` and are not checked here."""
    discs: list[tuple[str, float, float, float]] = []
    for name, r in zip(scenario.robot_names(), scenario.robots, strict=True):
        if r.pose is not None:
            discs.append((f"robot {name}", r.pose[0], r.pose[1], robot_radius))
    for j, h in enumerate(scenario.humans):
        if h.position is not None and h.active:
            discs.append((f"human {j}", h.position[0], h.position[1], h.radius))
    if scenario.ball is not None:
        discs.append(("the ball", scenario.ball[0], scenario.ball[1], ball_radius))
    for a in range(len(discs)):
        na, xa, ya, ra = discs[a]
        for b in range(a + 1, len(discs)):
            nb, xb, yb, rb = discs[b]
            depth = ra + rb - math.hypot(xa - xb, ya - yb)
            if depth > 1e-9:
                raise ValueError(
                    f"scenario {scenario.name!r}: {na} at ({xa:g}, {ya:g}) overlaps {nb} at "
                    f"({xb:g}, {yb:g}) by {depth:.3f} m: move one of them"
                )


def _span(v: tuple[float, float]) -> str:
    return f"{v[0]:g}" if v[0] == v[1] else f"[{v[0]:g}, {v[1]:g}]"


def sample_start(
    scenario: Scenario, rng: np.random.Generator, robot_radius: float, ball_radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw a start: robot poses ``(n_r, 3)``, human positions ``(n_h, 2)``, ball ``(2,)``.

    Fixed placements are used as given; region placements are drawn uniformly, retrying (up to
    100 times) to keep 5 cm clear of everything placed before them; ``ValueError`` naming the
    scenario and the body if no draw is clear (the region is too crowded).
    """
    placed: list[tuple[float, float, float]] = []  # (x, y, r) of bodies placed so far
    fixed_r = [(r.pose[0], r.pose[1], robot_radius) for r in scenario.robots if r.pose]
    fixed_h = [(h.position[0], h.position[1], h.radius) for h in scenario.humans if h.position]
    placed += fixed_r + fixed_h
    if scenario.ball is not None:
        placed.append((scenario.ball[0], scenario.ball[1], ball_radius))

    def draw(region: tuple[float, ...] | None, radius: float, body: str) -> tuple[float, float]:
        # Called for bodies without a fixed position: _placement gave them a region.
        assert region is not None
        for _ in range(100):
            x = float(rng.uniform(region[0], region[1]))
            y = float(rng.uniform(region[2], region[3]))
            if all(math.hypot(x - px, y - py) >= radius + pr + 0.05 for px, py, pr in placed):
                placed.append((x, y, radius))
                return x, y
        raise ValueError(
            f"scenario {scenario.name!r}: no start for {body} in region {region} clear of the "
            "bodies placed before it (100 draws, 5 cm clearance): enlarge or move the region"
        )

    ball = np.array(scenario.ball if scenario.ball is not None else (0.0, 0.0), dtype=float)
    if scenario.ball_region is not None:
        ball = np.array(draw(scenario.ball_region, ball_radius, "the ball"))
    poses = np.zeros((len(scenario.robots), 3))
    names = scenario.robot_names()
    for i, r in enumerate(scenario.robots):
        if r.pose is not None:
            poses[i] = r.pose
        else:
            x, y = draw(r.region, robot_radius, f"robot {names[i]}")
            theta = r.heading if r.heading is not None else float(rng.uniform(-math.pi, math.pi))
            poses[i] = (x, y, theta)
    humans = np.zeros((len(scenario.humans), 2))
    for j, h in enumerate(scenario.humans):
        humans[j] = h.position if h.position is not None else draw(h.region, h.radius, f"human {j}")
    return poses, humans, ball
