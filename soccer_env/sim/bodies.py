"""The pymunk bodies of the pitch: walls, velocity-driven robots, kinematic humans, the ball.

Each function adds its objects to the space in a fixed order (the order is part of the
simulation: pymunk solves contacts in it).
"""

from __future__ import annotations

import math

import pymunk

from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.sim.collisions import BALL, HUMAN, ROBOT, WALL

WALL_THICKNESS = 0.05  # m, segment radius
DRIVE_ACCEL = 30.0  # m/s^2, force cap of the drive joint per kg: how hard a robot can push


def new_space() -> pymunk.Space:
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)
    space.iterations = 10
    # pymunk's default slop (0.1) is meant for pixels; in metres it lets robots sink 10 cm.
    space.collision_slop = 0.005
    return space


def add_walls(space: pymunk.Space, field: FieldConfig) -> list[pymunk.Segment]:
    """The four wall segments around the pitch and its run-off border."""
    hx = field.length / 2 + field.border
    hy = field.width / 2 + field.border
    corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    walls = []
    for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
        seg = pymunk.Segment(space.static_body, a, b, WALL_THICKNESS)
        seg.collision_type = WALL
        seg.elasticity = 0.5
        seg.friction = 0.0
        walls.append(seg)
    space.add(*walls)
    return walls


def add_robot(
    space: pymunk.Space, cfg: RobotConfig
) -> tuple[pymunk.Body, pymunk.Circle, pymunk.Body]:
    """A robot disc (infinite moment: contacts never spin it) and its kinematic control body.

    Velocity control goes through a joint to the control body: the joint is solved together
    with the contacts, so a robot driven into a wall or a person stops at its surface.
    Overwriting ``body.velocity`` instead would be undone only after pymunk has already
    integrated positions, letting robots sink a few centimetres per substep.
    """
    body = pymunk.Body(cfg.mass, math.inf)
    shape = pymunk.Circle(body, cfg.radius)
    shape.collision_type = ROBOT
    shape.elasticity = 0.0
    shape.friction = 0.2
    control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    joint = pymunk.PivotJoint(control, body, (0.0, 0.0), (0.0, 0.0))
    joint.max_bias = 0.0  # velocity constraint only: no positional spring
    joint.max_force = cfg.mass * DRIVE_ACCEL
    joint.collide_bodies = False
    space.add(body, shape, control, joint)
    return body, shape, control


def add_human(space: pymunk.Space, radius: float) -> tuple[pymunk.Body, pymunk.Circle]:
    """A kinematic human disc: it walks where its behaviour says; robots cannot push it."""
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    shape = pymunk.Circle(body, radius)
    shape.collision_type = HUMAN
    shape.elasticity = 0.0
    shape.friction = 0.2
    space.add(body, shape)
    return body, shape


def add_ball(space: pymunk.Space, p: PhysicsConfig) -> tuple[pymunk.Body, pymunk.Circle]:
    """The ball: a dynamic disc (the world slows it with rolling resistance)."""
    moment = pymunk.moment_for_circle(p.ball_mass, 0.0, p.ball_radius)
    body = pymunk.Body(p.ball_mass, moment)
    shape = pymunk.Circle(body, p.ball_radius)
    shape.collision_type = BALL
    shape.elasticity = p.ball_elasticity
    shape.friction = 0.0
    space.add(body, shape)
    return body, shape
