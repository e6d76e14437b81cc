"""Families of people: ``crowd`` (standing, walking referees, handlers stepping on and off) and
``sudden`` (bodies that appear in front of the robot: the paper's Fig. 13 test)."""

from __future__ import annotations

import math
from typing import Any

from soccer_env.scenarios.families.layout import BALL_RADIUS, HALF_W, ROBOT_RADIUS, Layout
from soccer_env.scenarios.families.static import BALL_CLEARANCE, add_static

#: Kinds of people in ``crowd`` and their probabilities.
PEOPLE = {"standing": 0.35, "referee": 0.40, "handler": 0.25}


def _clear_of_ball(lay: Layout, r: float):
    assert lay.ball is not None
    bx, by = lay.ball

    def accept(x: float, y: float) -> bool:
        return math.hypot(x - bx, y - by) - r - BALL_RADIUS >= BALL_CLEARANCE

    return accept


def add_person(lay: Layout, kind: str) -> None:
    """One person of ``kind`` (see :data:`PEOPLE`) somewhere on the pitch."""
    rng = lay.rng
    r = float(rng.uniform(0.22, 0.4))
    label = f"human {len(lay.humans)}"
    if kind == "standing":
        x, y = lay.draw(label, r, lambda: lay.uniform(r), accept=_clear_of_ball(lay, r))
        lay.add_human(x, y, r)
    elif kind == "referee":
        x, y = lay.draw(label, r, lambda: lay.uniform(r), accept=_clear_of_ball(lay, r))
        n = int(rng.integers(2, 5))
        route: list[tuple[float, ...]] = [(round(x, 3), round(y, 3))]
        route += [tuple(round(v, 3) for v in lay.uniform(0.4)) for _ in range(n - 1)]
        params = {
            "waypoints": [list(p) for p in route],
            "speed": round(float(rng.uniform(0.5, 1.5)), 3),
            "pause": round(float(rng.uniform(0.0, 2.0)), 3),
        }
        lay.add_human(x, y, r, "referee", params)
    elif kind == "handler":
        # Where it will stand: on the pitch, clear of the ball and of the robot's start.
        robot = lay.discs[0]

        def accept(x: float, y: float) -> bool:
            if math.hypot(x - robot.x, y - robot.y) - r - ROBOT_RADIUS < 0.5:
                return False
            return _clear_of_ball(lay, r)(x, y)

        spot = lay.draw(label, r, lambda: lay.uniform(r), clearance=-math.inf, accept=accept)
        entry = float(rng.uniform(0.0, 12.0))
        params = {
            "position": [round(spot[0], 3), round(spot[1], 3)],
            "entry_time": round(entry, 3),
            "exit_time": round(entry + float(rng.uniform(3.0, 15.0)), 3),
            "speed": round(float(rng.uniform(0.7, 1.3)), 3),
        }
        side = 1.0 if spot[1] >= 0 else -1.0  # waits beyond the nearer touch line
        lay.add_human(spot[0], side * (HALF_W + 0.7), r, "handler", params, active=False)
    else:
        raise ValueError(f"unknown person kind {kind!r}; valid: {list(PEOPLE)}")


def crowd(lay: Layout) -> None:
    """6-14 people: standing, referees walking 2-4 waypoints at 0.5-1.5 m/s, handlers stepping
    onto the pitch (at 0-12 s) and off again (3-15 s later)."""
    rng = lay.rng
    robot = lay.external_robot()
    lay.ball_at_distance(robot, 3.0, 10.0)
    count = int(rng.integers(6, 15))
    kinds = [str(k) for k in rng.choice(list(PEOPLE), size=count, p=list(PEOPLE.values()))]
    for kind in kinds:
        add_person(lay, kind)
    lay.params["count"] = count
    lay.params["kinds"] = kinds


def add_sudden(lay: Layout, *, earliest: float = 0.5) -> dict[str, float]:
    """A body that appears 0.8-2.5 m in front of blue_0, 0-4.5 s after ``earliest`` (s), and
    stays 1.5-6 s."""
    rng = lay.rng
    params: dict[str, Any] = {
        "target": "blue_0",
        "time": round(earliest + float(rng.uniform(0.0, 4.5)), 3),
        "distance": round(float(rng.uniform(0.8, 2.5)), 3),
        "duration": round(float(rng.uniform(1.5, 6.0)), 3),
    }
    r = float(rng.uniform(0.25, 0.5))
    j = len(lay.humans)
    lay.add_human(-6.0 + 0.8 * j, HALF_W + 0.7, r, "sudden", params, active=False)
    return {k: v for k, v in params.items() if k != "target"}


def sudden(lay: Layout) -> None:
    """One or two bodies that appear in front of the robot on its way (Fig. 13), at varied
    distances and times, among 0-3 standing bodies; the ball 4-10 m away."""
    rng = lay.rng
    robot = lay.external_robot()
    ball = lay.ball_at_distance(robot, 4.0, 10.0)
    add_static(lay, robot, ball, int(rng.integers(0, 4)), near_line=0.3)
    events = [add_sudden(lay)]
    if rng.random() < 0.35:
        events.append(add_sudden(lay, earliest=events[0]["time"] + 1.0))
    lay.params["events"] = events
