"""Families with scripted opponents: ``adversarial`` and ``contested_ball``.

Opponents are red robots (red attacks -x: a red ball chaser kicks toward the blue goal at -x).
``adversarial`` never starts an opponent where it would simply deliver the ball to blue_0: not in
the *push corridor* (the 1 m wide strip that extends the robot-ball line 3 m beyond the ball, where
walking to the ball shoves it toward the robot), and a ball chaser whose kick direction points
within 45 deg of the robot starts farther from the ball than the robot does.
"""

from __future__ import annotations

import math
from typing import Any

from soccer_env.scenarios.families.layout import (
    BALL_RADIUS,
    HALF_L,
    OPPONENT_KINDS,
    ROBOT_RADIUS,
    TIERS,
    Layout,
)

KICK_DIRECTION = (-1.0, 0.0)  # a red robot kicks toward the blue goal


def pushes_to_robot(
    kind: str, pos: tuple[float, float], robot: tuple[float, ...], ball: tuple[float, float]
) -> bool:
    """Would an opponent of ``kind`` starting at ``pos`` hand the ball to the robot?"""
    bx, by = ball
    ux, uy = bx - robot[0], by - robot[1]
    dist_rb = math.hypot(ux, uy)
    ux, uy = ux / dist_rb, uy / dist_rb
    px, py = pos[0] - bx, pos[1] - by
    along = px * ux + py * uy  # > 0: beyond the ball, seen from the robot
    across = abs(-px * uy + py * ux)
    if 0.0 < along <= 3.0 and across <= 0.5 + ROBOT_RADIUS:
        return True
    if kind == "ball_chaser":
        to_robot = (-ux, -uy)
        cos = to_robot[0] * KICK_DIRECTION[0] + to_robot[1] * KICK_DIRECTION[1]
        if cos > math.cos(math.radians(45.0)) and math.hypot(px, py) <= dist_rb:
            return True
    return False


def opponent_params(kind: str, tier: str) -> dict[str, Any]:
    params: dict[str, Any] = {"tier": tier}
    if kind in ("interceptor", "marker"):
        params["target"] = "blue_0"
    return params


def draw_opponent(lay: Layout) -> tuple[str, str, str]:
    """A kind, a tier and a side ("near" or "far" of the ball) for one opponent, uniformly."""
    return lay.choice(OPPONENT_KINDS), lay.choice(TIERS), lay.choice(("near", "far"))


def add_opponent(
    lay: Layout,
    kind: str,
    tier: str,
    robot: tuple[float, float, float],
    ball: tuple[float, float],
    *,
    side: str,
    check_push: bool = True,
    distance: tuple[float, float] = (1.5, 5.0),
) -> None:
    """A red ``kind`` on the robot's ``side`` of the ball ("near") or beyond it ("far"),
    ``distance`` m from the ball, facing it. A goalie starts in front of its goal (+x)."""
    rng = lay.rng
    bx, by = ball
    toward_robot = math.atan2(robot[1] - by, robot[0] - bx)
    label = f"robot {lay.robot_name('red')}"
    if kind == "goalie":

        def sample() -> tuple[float, float]:
            return HALF_L - float(rng.uniform(0.4, 1.2)), float(rng.uniform(-1.2, 1.2))

    else:

        def sample() -> tuple[float, float]:
            spread = float(rng.uniform(-0.5, 0.5)) * math.pi  # within 90 deg of the axis
            a = toward_robot + spread + (0.0 if side == "near" else math.pi)
            d = float(rng.uniform(*distance))
            return bx + d * math.cos(a), by + d * math.sin(a)

    def accept(x: float, y: float) -> bool:
        if math.hypot(x - bx, y - by) - ROBOT_RADIUS - BALL_RADIUS < 0.8:
            return False
        return not (check_push and pushes_to_robot(kind, (x, y), robot, ball))

    x, y = lay.draw(label, ROBOT_RADIUS, sample, clearance=0.4, accept=accept)
    heading = math.atan2(by - y, bx - x) + float(rng.uniform(-0.5, 0.5))
    lay.add_robot("red", x, y, heading, kind, opponent_params(kind, tier))


def adversarial(lay: Layout) -> None:
    """1-3 opponents of every scripted kind and tier, each starting on either side of the ball,
    1.5-5 m from it; the ball 3-9 m from the robot."""
    rng = lay.rng
    robot = lay.external_robot()
    ball = lay.ball_at_distance(robot, 3.0, 9.0)
    opponents = []
    for _ in range(int(rng.integers(1, 4))):
        kind, tier, side = draw_opponent(lay)
        try:
            add_opponent(lay, kind, tier, robot, ball, side=side)
        except ValueError:  # no admissible start on that side: try the other
            side = "far" if side == "near" else "near"
            add_opponent(lay, kind, tier, robot, ball, side=side)
        opponents.append({"kind": kind, "tier": tier, "side": side})
    lay.params["opponents"] = opponents


def contested_ball(lay: Layout) -> None:
    """Opponents at the ball (standing guard or ball chasers / interceptors with their body
    0.05-0.5 m from it, so their keep-out zones cover it) or converging on it from 2-5 m;
    the first one is always at the ball. The ball 2.5-8 m from the robot."""
    rng = lay.rng
    robot = lay.external_robot()
    ball = lay.ball_at_distance(robot, 2.5, 8.0)
    opponents = []
    for k in range(int(rng.integers(1, 4))):
        mode = "at" if k == 0 else lay.choice(("at", "converging"))
        tier = lay.choice(TIERS)
        if mode == "at":
            kind = lay.choice(("idle", "ball_chaser", "interceptor"))
            gap = float(rng.uniform(0.05, 0.5))

            def sample(gap: float = gap) -> tuple[float, float]:
                a = float(rng.uniform(-math.pi, math.pi))
                d = ROBOT_RADIUS + BALL_RADIUS + gap
                return ball[0] + d * math.cos(a), ball[1] + d * math.sin(a)

            x, y = lay.draw(f"robot {lay.robot_name('red')}", ROBOT_RADIUS, sample, clearance=0.0)
            params = {} if kind == "idle" else opponent_params(kind, tier)
            heading = math.atan2(ball[1] - y, ball[0] - x)
            lay.add_robot("red", x, y, heading, kind, params)
        else:
            kind = lay.choice(("ball_chaser", "interceptor"))
            add_opponent(
                lay,
                kind,
                tier,
                robot,
                ball,
                side=lay.choice(("near", "far")),
                check_push=False,
                distance=(2.0, 5.0),
            )
        opponents.append({"kind": kind, "tier": tier, "mode": mode})
    lay.params["opponents"] = opponents
