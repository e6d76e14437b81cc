"""Placing bodies for a family instance: rejection sampling on the pitch with clearance checks,
and the spec objects the placements turn into.

A :class:`Layout` collects discs (robots, people, the ball) in world coordinates. Every
``place_*`` draws candidates from a sampler until one keeps ``clearance`` from every disc placed
so far and lies on the pitch, and raises ``ValueError`` naming the family and the body when
``tries`` draws fail (a generator bug or an impossible parameter, never silently overlapping).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.scenarios.spec import HumanSpec, RobotSpec

ROBOT_RADIUS = RobotConfig().radius  # m
BALL_RADIUS = PhysicsConfig().ball_radius  # m
FIELD = FieldConfig()
HALF_L = FIELD.length / 2.0  # m
HALF_W = FIELD.width / 2.0  # m
TIERS = ("easy", "medium", "hard")
OPPONENT_KINDS = ("ball_chaser", "interceptor", "marker", "goalie")


def wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Disc:
    kind: str  # "robot" | "human" | "ball"
    label: str  # e.g. "robot blue_0", "human 3", "the ball"
    x: float
    y: float
    r: float


@dataclass
class Layout:
    """The discs of one instance as they are placed, and the specs built from them."""

    family: str
    rng: np.random.Generator
    discs: list[Disc] = field(default_factory=list)
    robots: list[RobotSpec] = field(default_factory=list)
    humans: list[HumanSpec] = field(default_factory=list)
    ball: tuple[float, float] | None = None
    params: dict[str, Any] = field(default_factory=dict)  # what was drawn (for tests and docs)

    # -- geometry -------------------------------------------------------------------------------

    def gap(self, x: float, y: float, r: float, ignore: tuple[str, ...] = ()) -> float:
        """Smallest edge-to-edge distance from disc (x, y, r) to every placed disc (inf if none)."""
        g = math.inf
        for d in self.discs:
            if d.label in ignore:
                continue
            g = min(g, math.hypot(x - d.x, y - d.y) - d.r - r)
        return g

    @staticmethod
    def on_pitch(x: float, y: float, margin: float) -> bool:
        """(x, y) at least ``margin`` inside the field lines."""
        return abs(x) <= HALF_L - margin and abs(y) <= HALF_W - margin

    def uniform(self, margin: float) -> tuple[float, float]:
        """A point drawn uniformly ``margin`` inside the field lines."""
        return (
            float(self.rng.uniform(-HALF_L + margin, HALF_L - margin)),
            float(self.rng.uniform(-HALF_W + margin, HALF_W - margin)),
        )

    def draw(
        self,
        label: str,
        r: float,
        sampler: Callable[[], tuple[float, float]],
        *,
        clearance: float = 0.3,
        margin: float | None = None,
        accept: Callable[[float, float], bool] | None = None,
        tries: int = 400,
    ) -> tuple[float, float]:
        """A point from ``sampler`` keeping ``clearance`` (edge to edge) from every disc, its
        disc ``margin`` (default: its radius) inside the lines, and passing ``accept``."""
        margin = r if margin is None else margin
        for _ in range(tries):
            x, y = sampler()
            if not self.on_pitch(x, y, margin):
                continue
            if self.gap(x, y, r) < clearance:
                continue
            if accept is not None and not accept(x, y):
                continue
            return x, y
        raise ValueError(
            f"family {self.family!r}: no place for {label} (radius {r:g} m) clear of the bodies "
            f"placed before it after {tries} draws"
        )

    # -- bodies ---------------------------------------------------------------------------------

    def add_disc(self, kind: str, label: str, x: float, y: float, r: float) -> None:
        for d in self.discs:
            g = math.hypot(x - d.x, y - d.y) - d.r - r
            if g < 0.0:
                raise ValueError(
                    f"family {self.family!r}: {label} at ({x:.2f}, {y:.2f}) overlaps {d.label} "
                    f"at ({d.x:.2f}, {d.y:.2f}) by {-g:.3f} m"
                )
        self.discs.append(Disc(kind, label, x, y, r))

    def robot_name(self, team: str) -> str:
        return f"{team}_{sum(1 for r in self.robots if r.team == team)}"

    def add_robot(
        self,
        team: str,
        x: float,
        y: float,
        heading: float,
        behaviour: str = "external",
        params: dict[str, Any] | None = None,
    ) -> str:
        name = self.robot_name(team)
        self.add_disc("robot", f"robot {name}", x, y, ROBOT_RADIUS)
        self.robots.append(
            RobotSpec(
                team=team,
                pose=(round(x, 3), round(y, 3), round(wrap(heading), 4)),
                behaviour=behaviour,
                params=dict(params or {}),
            )
        )
        return name

    def add_human(
        self,
        x: float,
        y: float,
        r: float,
        behaviour: str = "standing",
        params: dict[str, Any] | None = None,
        *,
        active: bool = True,
    ) -> int:
        """A person; inactive ones (handlers waiting, sudden bodies) take no room at the start."""
        j = len(self.humans)
        if active:
            self.add_disc("human", f"human {j}", x, y, r)
        self.humans.append(
            HumanSpec(
                position=(round(x, 3), round(y, 3)),
                radius=round(r, 3),
                behaviour=behaviour,
                params=dict(params or {}),
                active=active,
            )
        )
        return j

    def set_ball(self, x: float, y: float) -> None:
        self.add_disc("ball", "the ball", x, y, BALL_RADIUS)
        self.ball = (round(x, 3), round(y, 3))

    # -- common draws ---------------------------------------------------------------------------

    def external_robot(self, margin: float = 0.5) -> tuple[float, float, float]:
        """blue_0 (the controlled robot) anywhere on the pitch with any heading."""
        x, y = self.draw("robot blue_0", ROBOT_RADIUS, lambda: self.uniform(margin), margin=margin)
        heading = float(self.rng.uniform(-math.pi, math.pi))
        self.add_robot("blue", x, y, heading)
        return x, y, heading

    def ball_at_distance(
        self, robot: tuple[float, float, float], lo: float, hi: float, margin: float = 0.3
    ) -> tuple[float, float]:
        """The ball ``lo``..``hi`` m (centre to centre) from the robot in any direction."""

        def sample() -> tuple[float, float]:
            d = float(self.rng.uniform(lo, hi))
            a = float(self.rng.uniform(-math.pi, math.pi))
            return robot[0] + d * math.cos(a), robot[1] + d * math.sin(a)

        x, y = self.draw("the ball", BALL_RADIUS, sample, margin=margin, clearance=0.3)
        self.set_ball(x, y)
        return x, y

    def choice(self, options: tuple[Any, ...] | list[Any]) -> Any:
        return options[int(self.rng.integers(len(options)))]


def segment_distance(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]):
    """(distance from p to segment ab, position along it in [0, 1])."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    n2 = dx * dx + dy * dy
    t = 0.0 if n2 == 0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / n2))
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy), t


def in_view(robot: tuple[float, float, float], point: tuple[float, float], fov: float) -> bool:
    """Is ``point`` within the full field of view ``fov`` (rad) centred on the robot's heading?"""
    bearing = wrap(math.atan2(point[1] - robot[1], point[0] - robot[0]) - robot[2])
    return abs(bearing) <= fov / 2.0
