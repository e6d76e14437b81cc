"""Backing off after a felt contact (``BaselineConfig.bump_retreat``,
:mod:`agents.baseline.bump`): the contact signal is the robot's own collision reward, the goal
steps away from the known body touched, and grown circles take a pressed robot off the body."""

from __future__ import annotations

import numpy as np
import pytest

from agents.baseline import BaselineConfig, DAVGMPCController
from agents.baseline.bump import BumpGuard, bumped
from planners.models import step

TOUCH = 0.6  # body 0.3 + robot 0.3 [m]: closer is a contact


def test_the_contact_flag_is_the_collision_reward():
    assert bumped({"rewards": {"collision": -1.0, "time": -0.01}})
    assert not bumped({"rewards": {"collision": 0.0}})
    assert not bumped({"rewards": {}})
    assert not bumped({})


def test_the_back_off_goal_is_away_from_the_body_touched_and_expires():
    guard = BumpGuard(duration=0.25, distance=0.5)
    pose = np.array([0.0, 0.0, 0.0])
    bodies = np.array([[0.6, 0.0, 0.3], [-3.0, 0.0, 0.3]])  # one touching ahead, one far
    hit = {"rewards": {"collision": -1.0}}
    quiet = {"rewards": {"collision": 0.0}}
    goal = guard(hit, pose, bodies, 0.3, 1.0, 1.0)
    assert goal is not None and np.allclose(goal, [-0.5, 0.0])
    # Holds while the duration lasts, from where the contact was, then ends.
    moved = pose + np.array([0.1, 0.0, 0.0])
    assert np.allclose(guard(quiet, moved, bodies, 0.3, -0.5, 1.2), [-0.5, 0.0])
    assert guard(quiet, pose, bodies, 0.3, 0.0, 1.25) is None
    assert guard.count == 1
    # No known body within reach: no guess at the direction (the body may be anywhere).
    assert guard(hit, pose, bodies[1:], 0.3, 1.0, 2.0) is None
    # Off.
    assert BumpGuard(0.0, 0.5)(hit, pose, bodies, 0.3, 1.0, 0.0) is None


def test_bump_options_are_checked():
    with pytest.raises(ValueError, match="bump_retreat must be a finite number >= 0"):
        BaselineConfig(bump_retreat=-0.1)
    with pytest.raises(ValueError, match="bump_distance must be a finite number > 0"):
        BaselineConfig(bump_distance=0.0)


def _pressed(**options: float) -> tuple[int, float]:
    """A body walks at 0.6 m/s into the robot, which wants the ball just beyond the body's
    start; contact pushes the robot out (the body does not yield). Contacts are counted like
    the env's (again only after the pair was apart for 0.25 s) and fed back as the collision
    reward.
    Returns (contacts in 3 s, the least clearance [m] over the last second)."""
    ctrl = DAVGMPCController(**options)
    x = np.array([0.0, 0.0, 0.0])
    body, vel = np.array([0.62, 0.05]), np.array([-0.6, 0.0])
    contacts, last, in_contact, least, flag = 0, -np.inf, False, np.inf, 0.0
    for k in range(60):  # 3 s at 20 Hz
        t = 0.05 * k
        info = {
            "time": t,
            "estimate": {
                "pose": x.copy(),
                "obstacles": np.array([[body[0], body[1], 0.3]]),
                "obstacle_velocity": vel[None].copy(),
                "obstacle_age": np.zeros(1),
            },
            "target": [1.6, 0.0],
            "robot": {"radius": 0.3},
            "rewards": {"collision": flag},
        }
        if k == 0:
            ctrl.reset(0, info)
        ctrl.act(np.zeros(1), info)
        assert ctrl.stats.errors == 0
        u = ctrl.solution.u[0] if ctrl.solution is not None else np.zeros(3)
        x = step(x, u, 0.05)
        body = body + 0.05 * vel
        rel = x[:2] - body
        d = float(np.hypot(*rel))
        if d < TOUCH:  # pushed out along the line of centres
            x[:2] = body + rel / d * TOUCH
            d = TOUCH
        touching = d < TOUCH + 0.01
        flag = 0.0
        if touching and not in_contact and t - last >= 0.25:  # apart long enough: a new one
            contacts, flag = contacts + 1, -1.0
        if touching:
            last = t  # the pair's last touching time
        in_contact = touching
        if k >= 40:
            least = min(least, d - TOUCH)
    return contacts, least


def test_grown_circles_take_the_robot_off_a_body_pressing_it():
    """Without the option the robot stays pressed against the walking body for the last second
    (clearance 0; the env counts that as one contact); with the circles at hand grown for 1 s
    after a felt contact it gets 0.27 m clear of it. The price, as measured on the benchmark:
    getting off and back on is a second contact (1 -> 2 here)."""
    off_contacts, off_clear = _pressed()
    on_contacts, on_clear = _pressed(bump_retreat=1.0, bump_margin=0.2)
    assert off_contacts == 1 and off_clear < 0.01
    assert on_clear > 0.1
    assert on_contacts >= off_contacts


def test_the_back_off_goal_replaces_the_ball_after_a_contact():
    """``bump_retreat`` alone: on the tick a contact is felt the DAVG goal is the back-off
    point, not the ball."""
    ctrl = DAVGMPCController(bump_retreat=0.5)
    info = {
        "time": 0.0,
        "estimate": {
            "pose": [0.0, 0.0, 0.0],
            "obstacles": np.array([[0.6, 0.0, 0.3]]),
            "obstacle_velocity": np.zeros((1, 2)),
            "obstacle_age": np.zeros(1),
        },
        "target": [3.0, 0.0],
        "robot": {"radius": 0.3},
        "rewards": {"collision": -1.0},
    }
    ctrl.reset(0, info)
    ctrl.act(np.zeros(1), info)
    assert ctrl.stats.errors == 0
    assert ctrl._path_goal is not None and np.allclose(ctrl._path_goal, [-0.5, 0.0])
    plain = DAVGMPCController()
    plain.reset(0, info)
    plain.act(np.zeros(1), info)
    assert plain._path_goal is not None and plain._path_goal[0] > 1.0


def test_the_sideways_back_off_steps_out_of_a_walking_body_s_way():
    """``bump_sideways``: from a body walking at the robot the back-off is mostly across its
    velocity (out of its way), on the robot's side of it; a standing body: straight away."""
    guard = BumpGuard(duration=0.5, distance=0.5, sideways=True)
    pose = np.array([0.0, 0.0, 0.0])
    bodies = np.array([[0.6, 0.1, 0.3]])
    hit = {"rewards": {"collision": -1.0}}
    goal = guard(hit, pose, bodies, 0.3, 1.0, 0.0, np.array([[-1.0, 0.0]]))
    assert goal is not None
    assert goal[1] < -0.4 and goal[0] > -0.3  # out of its line, on the robot's side (-y)
    straight = BumpGuard(duration=0.5, distance=0.5, sideways=True)
    goal = straight(hit, pose, bodies, 0.3, 1.0, 0.0, np.zeros((1, 2)))
    assert goal is not None and goal[0] < -0.45
