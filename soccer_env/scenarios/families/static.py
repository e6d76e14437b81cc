"""Families without moving people: ``open_field``, ``static_clutter`` and ``inside``."""

from __future__ import annotations

import math

from soccer_env.scenarios.families.layout import (
    BALL_RADIUS,
    HALF_L,
    HALF_W,
    ROBOT_RADIUS,
    Layout,
    wrap,
)

#: Where ``open_field`` (and ``mixed``) put the ball, with their probabilities.
BALL_PLACES = {"anywhere": 0.35, "behind": 0.25, "corner": 0.15, "wall": 0.15, "far": 0.10}
CAMERA_RANGE = 7.0  # m, the default perception's detection range ("far" lies beyond it)
BALL_CLEARANCE = 0.5  # m, edge to edge, from bodies to the ball where no family says otherwise


def place_ball(lay: Layout, robot: tuple[float, float, float]) -> str:
    """The ball by one of :data:`BALL_PLACES` (drawn); returns the place's name."""
    rng = lay.rng
    place = str(rng.choice(list(BALL_PLACES), p=list(BALL_PLACES.values())))
    rx, ry, th = robot
    m = BALL_RADIUS + 0.02  # the ball's disc inside the lines

    def anywhere() -> tuple[float, float]:
        return lay.uniform(0.3)

    def behind() -> tuple[float, float]:
        a = th + math.pi + float(rng.uniform(-1.0, 1.0)) * math.radians(60.0)
        d = float(rng.uniform(1.0, 7.0))
        return rx + d * math.cos(a), ry + d * math.sin(a)

    def corner() -> tuple[float, float]:
        sx, sy = lay.choice((-1.0, 1.0)), lay.choice((-1.0, 1.0))
        return (
            sx * (HALF_L - float(rng.uniform(m, 1.2))),
            sy * (HALF_W - float(rng.uniform(m, 1.2))),
        )

    def wall() -> tuple[float, float]:
        inset = float(rng.uniform(m, 0.4))
        if rng.random() < 0.6:  # a touch line (the long sides)
            return float(rng.uniform(-HALF_L + m, HALF_L - m)), lay.choice((-1, 1)) * (
                HALF_W - inset
            )
        return lay.choice((-1, 1)) * (HALF_L - inset), float(rng.uniform(-HALF_W + m, HALF_W - m))

    def far() -> tuple[float, float]:
        return lay.uniform(0.3)

    sampler = {"anywhere": anywhere, "behind": behind, "corner": corner, "wall": wall, "far": far}
    accept = {
        "far": lambda x, y: math.hypot(x - rx, y - ry) > CAMERA_RANGE + 0.5,
        "anywhere": lambda x, y: math.hypot(x - rx, y - ry) > 1.0,
        "corner": lambda x, y: math.hypot(x - rx, y - ry) > 1.0,
        "wall": lambda x, y: math.hypot(x - rx, y - ry) > 1.0,
    }.get(place)
    try:
        x, y = lay.draw("the ball", BALL_RADIUS, sampler[place], margin=m, accept=accept)
    except ValueError:  # e.g. "far" from a robot at the centre spot: no such point
        place = "anywhere"
        x, y = lay.draw("the ball", BALL_RADIUS, anywhere, margin=m, accept=accept)
    lay.set_ball(x, y)
    return place


def open_field(lay: Layout) -> None:
    """Robot anywhere with any heading; the ball anywhere, behind it, in a corner, against a
    line or beyond camera range; nothing else on the pitch."""
    robot = lay.external_robot()
    lay.params["ball_place"] = place_ball(lay, robot)


def add_gate(
    lay: Layout,
    robot: tuple[float, float, float],
    ball: tuple[float, float],
    *,
    width: float,
    on_line: bool,
) -> bool:
    """Two static bodies leaving a free gap ``width`` (edge to edge) between them, across the
    robot-ball line (``on_line``) or 1.2-2.5 m beside it. False if it does not fit."""
    rng = lay.rng
    bx, by = ball
    dx, dy = bx - robot[0], by - robot[1]
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    nx, ny = -uy, ux
    for _ in range(60):
        t = float(rng.uniform(0.3, 0.7) if on_line else rng.uniform(0.2, 0.8))
        side = 0.0 if on_line else lay.choice((-1.0, 1.0)) * float(rng.uniform(1.2, 2.5))
        cx = robot[0] + t * dx + side * nx
        cy = robot[1] + t * dy + side * ny
        r1, r2 = (float(v) for v in rng.uniform(0.25, 0.6, 2))
        # The gate's axis is across the line (slightly skewed), the gap centred on (cx, cy).
        skew = float(rng.uniform(-0.4, 0.4))
        ax, ay = (
            nx * math.cos(skew) - ny * math.sin(skew),
            nx * math.sin(skew) + ny * math.cos(skew),
        )
        p1 = (cx + ax * (width / 2 + r1), cy + ay * (width / 2 + r1))
        p2 = (cx - ax * (width / 2 + r2), cy - ay * (width / 2 + r2))
        ok = all(
            lay.on_pitch(p[0], p[1], r) and lay.gap(p[0], p[1], r) >= clear
            for p, r, clear in ((p1, r1, 0.3), (p2, r2, 0.3))
        )
        if ok and math.hypot(*_sub(p1, ball)) - r1 - BALL_RADIUS < BALL_CLEARANCE:
            ok = False
        if ok and math.hypot(*_sub(p2, ball)) - r2 - BALL_RADIUS < BALL_CLEARANCE:
            ok = False
        if not ok:
            continue
        lay.add_human(*p1, r1)
        lay.add_human(*p2, r2)
        lay.params["gate"] = {
            "width": round(width, 3),
            "on_line": on_line,
            "centre": (round(cx, 3), round(cy, 3)),
            "members": (len(lay.humans) - 2, len(lay.humans) - 1),
        }
        return True
    return False


def _sub(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
    return a[0] - b[0], a[1] - b[1]


def add_static(
    lay: Layout,
    robot: tuple[float, float, float],
    ball: tuple[float, float],
    count: int,
    *,
    near_line: float = 0.4,
    radius: tuple[float, float] = (0.2, 0.6),
) -> None:
    """``count`` standing bodies: a share ``near_line`` within 1.2 m of the robot-ball segment,
    the rest anywhere; clear of the robot (0.3 m), the ball (0.5 m) and an existing gate's
    opening (0.6 m from its members, so the gate's width is the narrowest passage there)."""
    rng = lay.rng
    gate = lay.params.get("gate")
    gate_labels = tuple(f"human {j}" for j in gate["members"]) if gate else ()
    for _ in range(count):
        r = float(rng.uniform(*radius))
        near = rng.random() < near_line

        def sample(r: float = r, near: bool = near) -> tuple[float, float]:
            if not near:
                return lay.uniform(r)
            t = float(rng.uniform(0.15, 0.85))
            off = float(rng.uniform(-1.2, 1.2))
            dx, dy = ball[0] - robot[0], ball[1] - robot[1]
            n = math.hypot(dx, dy)
            return robot[0] + t * dx - off * dy / n, robot[1] + t * dy + off * dx / n

        def accept(x: float, y: float, r: float = r) -> bool:
            if math.hypot(x - ball[0], y - ball[1]) - r - BALL_RADIUS < BALL_CLEARANCE:
                return False
            if math.hypot(x - robot[0], y - robot[1]) - r - ROBOT_RADIUS < 0.3:
                return False
            return all(
                math.hypot(x - d.x, y - d.y) - d.r - r >= 0.6
                for d in lay.discs
                if d.label in gate_labels
            )

        try:
            x, y = lay.draw(f"human {len(lay.humans)}", r, sample, clearance=0.1, accept=accept)
        except ValueError:
            continue  # the pitch is full there: one body fewer (the count is in params)
        lay.add_human(x, y, r)


def static_clutter(lay: Layout) -> None:
    """3-10 standing bodies of radius 0.2-0.6 m; in 70 % of instances a gate of two of them
    whose free width ranges from 0.1 m under to 1.0 m over the robot's diameter, across the
    direct robot-ball line or beside it."""
    rng = lay.rng
    robot = lay.external_robot()
    ball = lay.ball_at_distance(robot, 4.0, 11.0)
    count = int(rng.integers(3, 11))
    lay.params["count"] = count
    if rng.random() < 0.7:
        width = 2.0 * ROBOT_RADIUS + float(rng.uniform(-0.1, 1.0))
        on_line = bool(rng.random() < 0.5)
        if add_gate(lay, robot, ball, width=width, on_line=on_line):
            count -= 2
    add_static(lay, robot, ball, max(count, 0))
    lay.params["placed"] = len(lay.humans)


def inside(lay: Layout) -> None:
    """The robot starts inside a body's keep-out zone (edge gap 0.02-0.14 m), or the ball lies
    inside one (ball edge 0.02-0.25 m from the body, so the robot cannot stand at the ball
    outside the keep-out), or both (the paper's exits); plus 0-4 other standing bodies."""
    rng = lay.rng
    variant = lay.choice(("start", "goal", "both"))
    lay.params["variant"] = variant
    robot = lay.external_robot(margin=1.3)
    if variant in ("start", "both"):
        r = float(rng.uniform(0.3, 0.7))
        gap = float(rng.uniform(0.02, 0.14))

        def around_robot(r: float = r, gap: float = gap) -> tuple[float, float]:
            a = float(rng.uniform(-math.pi, math.pi))
            d = ROBOT_RADIUS + gap + r
            return robot[0] + d * math.cos(a), robot[1] + d * math.sin(a)

        x, y = lay.draw("the start body", r, around_robot, clearance=0.0)
        lay.add_human(x, y, r)
        lay.params["start_gap"] = round(
            math.hypot(x - robot[0], y - robot[1]) - r - ROBOT_RADIUS, 4
        )
    if variant in ("goal", "both"):
        r = float(rng.uniform(0.3, 0.7))
        gap = float(rng.uniform(0.02, 0.25))

        def ball_place() -> tuple[float, float]:
            d = float(rng.uniform(3.0, 10.0))
            a = float(rng.uniform(-math.pi, math.pi))
            return robot[0] + d * math.cos(a), robot[1] + d * math.sin(a)

        for _ in range(200):
            bx, by = lay.draw("the ball", BALL_RADIUS, ball_place, margin=0.3, clearance=1.0)
            a = float(rng.uniform(-math.pi, math.pi))
            d = BALL_RADIUS + gap + r
            hx, hy = bx + d * math.cos(a), by + d * math.sin(a)
            if lay.on_pitch(hx, hy, r) and lay.gap(hx, hy, r) >= 0.3:
                break
        else:
            raise ValueError(f"family {lay.family!r}: no place for the ball's body")
        lay.set_ball(bx, by)
        lay.add_human(hx, hy, r)
        lay.params["ball_gap"] = round(math.hypot(hx - bx, hy - by) - r - BALL_RADIUS, 4)
    else:
        lay.ball_at_distance(robot, 3.0, 10.0)
    assert lay.ball is not None
    extra = int(rng.integers(0, 5))
    add_static(lay, robot, lay.ball, extra, near_line=0.5)
    lay.params["heading_to_ball"] = round(
        wrap(math.atan2(lay.ball[1] - robot[1], lay.ball[0] - robot[0]) - robot[2]), 4
    )
