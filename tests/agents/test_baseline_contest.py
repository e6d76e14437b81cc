"""The baseline at a contested ball: the free-side goal, the rolled-on ball, the guarded search
turn, constant-velocity circles for moving bodies, and route hysteresis (no oscillation between
the two sides of a body on the straight line, measured as path-length overhead)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import agents
import soccer_env  # noqa: F401  (registers the envs)
from agents.baseline import BaselineConfig, DAVGMPCController
from agents.baseline.ball_track import BallTrack
from agents.baseline.free_side import free_side_goal
from agents.baseline.replan import held_path
from planners.davg import DAVGPlanner
from planners.trajectory import TrajectoryConfig
from tests.agents.eval_helpers import family_episode
from tests.agents.test_baseline import ROBOT, make_info

REACH = 0.46  # m: robot 0.3 + ball 0.11 + gap 0.05


# ------------------------------------------------------------------------------ free side
def test_a_free_ball_is_walked_to_and_a_covered_one_from_its_free_side():
    ball = np.array([0.0, 0.0])
    robot = np.array([-3.0, 0.0])
    far = np.array([[2.0, 2.0, 0.7]])
    assert free_side_goal(ball, robot, far, REACH, far[:, 2]) is None
    # An opponent just past the ball: its circle covers the ball, not the robot's side of it.
    ko = np.array([[0.4, 0.0, 0.7]])
    goal = free_side_goal(ball, robot, ko, REACH, ko[:, 2])
    assert goal is not None
    assert np.hypot(*goal) <= REACH + 1e-9  # reaches the ball from there
    assert np.hypot(*(goal - ko[0, :2])) >= ko[0, 2]  # outside the circle
    assert goal[0] < -0.2 and abs(goal[1]) < 0.2  # on the robot's side


def test_a_ball_inside_a_cluster_waits_at_its_edge_only_when_bodies_move():
    ball = np.array([0.0, 0.0])
    robot = np.array([-3.0, 0.5])
    ring = np.array([[0.45 * math.cos(a), 0.45 * math.sin(a), 0.8] for a in (0, 2.1, 4.2)])
    standing = free_side_goal(ball, robot, ring, REACH, ring[:, 2])
    assert standing is None  # standing bodies: walk to the ball (enter at the end, Fig. 5)
    moving = np.ones(3, dtype=bool)
    wait = free_side_goal(ball, robot, ring, REACH, ring[:, 2], moving=moving)
    assert wait is not None and np.hypot(*wait) > REACH
    assert (np.hypot(*(wait[None] - ring[:, :2]).T) >= ring[:, 2]).all()


def test_the_free_side_goal_sticks_to_its_side_of_a_symmetric_cluster():
    ball = np.array([0.0, 0.0])
    robot = np.array([-3.0, 0.0])
    ko = np.array([[-0.35, 0.0, 0.7]])  # on the robot's side: both flanks are as near
    first = free_side_goal(ball, robot, ko, REACH, ko[:, 2])
    assert first is not None
    mirrored = first * np.array([1.0, -1.0])
    again = free_side_goal(
        ball, robot + np.array([0.0, 1e-3 * -np.sign(first[1])]), ko, REACH, ko[:, 2], first
    )
    assert np.allclose(again, first) and not np.allclose(again, mirrored)


# ------------------------------------------------------------------------------ ball track
def _roll(v0: float, t: float, a: float = 0.6, k: float = 0.3, dt: float = 1e-4) -> float:
    s, v = 0.0, v0
    for _ in range(int(t / dt)):
        if v <= 0:
            break
        s += v * dt
        v -= (a + k * v) * dt
    return s


@pytest.mark.parametrize(("speed", "age"), [(3.0, 0.5), (3.0, 4.0), (1.0, 2.0)])
def test_a_ball_seen_rolling_is_predicted_where_the_pitch_slows_it_to(speed, age):
    track = BallTrack(half_length=50.0, half_width=50.0)
    rng = np.random.default_rng(0)
    for k in range(10):  # 0.5 s of sightings at 20 Hz, 3 cm noise
        t = 0.05 * k
        track.update(np.array([speed * t, 0.0]) + rng.normal(0, 0.03, 2), True, t)
    assert track.velocity == pytest.approx([speed, 0.0], abs=0.25)
    track.update(None, False, 0.5)
    guess = track.predict(0.45 + age)
    want = 0.45 * speed + _roll(speed, age)
    assert guess[0] == pytest.approx(want, abs=0.15 + 0.1 * want)
    assert track.rolled(speed, 60.0) == pytest.approx(_roll(speed, 60.0), rel=1e-3)


def test_a_standing_ball_is_not_predicted_and_the_prediction_stays_on_the_pitch():
    track = BallTrack()
    for k in range(10):
        track.update(np.array([1.0, 0.0]), True, 0.05 * k)
    assert track.predict(2.0) is None  # below min_speed
    track.reset()
    for k in range(10):
        track.update(np.array([5.0 + 0.2 * k, 0.0]), True, 0.05 * k)  # 4 m/s toward the line
    assert track.predict(5.0)[0] <= track.half_length


def test_a_ball_kicked_out_of_view_is_looked_for_where_it_rolled():
    ctrl = DAVGMPCController()
    info = make_info(0.0, 0.0, 0.0, [], goal=(1.0, 0.0))
    ctrl.reset(0, info)
    for k in range(10):  # the ball rolls away to the robot's left at 3 m/s
        xy = (1.0, 0.15 * k)
        ctrl.act(None, make_info(0.0, 0.0, 0.0, [], goal=xy, t=0.05 * k))
    stale = make_info(0.0, 0.0, 0.0, [], goal=(1.0, 1.35), t=0.75)
    stale["estimate"]["ball_visible"] = False
    ctrl.act(None, stale)
    assert ctrl._goals.is_ball and ctrl.path[-1][1] > 1.8  # ahead of the stale estimate
    off = DAVGMPCController(ball_predict=False)
    off.reset(0, info)
    off.act(None, stale)
    assert np.allclose(off.path[-1], (1.0, 1.35))


# ------------------------------------------------------------------------------ search turn
def test_a_search_turn_next_to_a_body_is_tracked_by_the_mpc_and_steps_away():
    body = [(0.0, 0.65, 0.3)]  # keep-out 0.7 m: the estimate is 0.05 m inside it
    blind = make_info(0.0, 0.0, 0.0, body, goal=None)
    guarded = DAVGMPCController()
    guarded.reset(0, blind)
    a = guarded.act(None, blind)
    assert guarded.solution is not None and a[1] < -0.05  # sideways, away from the body
    plain = DAVGMPCController(spin_guard=0.0)
    plain.reset(0, blind)
    b = plain.act(None, blind)
    assert plain.solution is None and b[0] == b[1] == 0.0
    clear = make_info(0.0, 0.0, 0.0, [(0.0, 3.0, 0.3)], goal=None)
    far = DAVGMPCController()
    far.reset(0, clear)
    far.act(None, clear)
    assert far.solution is None  # nothing near: the plain turn (no QP)


def test_a_moving_body_gets_a_second_circle_where_it_is_going():
    info = make_info(-2.0, 0.0, 0.0, [(0.0, 1.5, 0.3)])
    info["estimate"]["obstacle_velocity"] = np.array([[0.0, -1.0]])  # walks toward the path
    ctrl = DAVGMPCController(predict_horizon=0.5)
    ctrl.reset(0, info)
    ctrl.act(None, info)
    assert len(ctrl.keep_out) == 2
    np.testing.assert_allclose(ctrl.keep_out[1, :2], (0.0, 1.0))
    off = DAVGMPCController()  # the default: off
    off.reset(0, info)
    off.act(None, info)
    assert len(off.keep_out) == 1


# ------------------------------------------------------------------------------ hysteresis
def test_held_path_keeps_the_route_unless_the_fresh_one_is_clearly_cheaper():
    body = np.array([[0.0, 0.0, 0.8]])
    planner = DAVGPlanner(BaselineConfig().davg)
    pose = np.array([-3.0, 0.0, 0.0])
    up = planner.plan(pose, (3.0, 0.0), body + np.array([0.0, -0.05, 0.0])).waypoints
    down = planner.plan(pose, (3.0, 0.0), body + np.array([0.0, 0.05, 0.0])).waypoints
    assert up[1, 1] > 0 > down[1, 1]
    goal = np.array([3.0, 0.0])
    kept = held_path(up, "ok", down, pose, goal, body, 0.5, 0.3, 0.25, 0.1)
    assert kept is not None and kept[1, 1] > 0
    assert held_path(up, "ok", down, pose, goal, body, 0.5, 0.0, 0.25, 0.1) is None
    blocked = np.vstack((body, [[0.0, 1.5, 1.0]]))  # a body now closes the kept route
    assert held_path(up, "ok", down, pose, goal, blocked, 0.5, 0.3, 0.25, 0.1) is None
    assert held_path(up, "ok", up, pose, goal, body, 0.5, 0.3, 0.25, 0.1) is None  # same route


def _symmetric_run(switch_cost: float, seed: int) -> tuple[float, int]:
    """A body right on the straight line, its estimate jittering 8 cm per axis per tick: the
    walked length and how often the planned route switched sides."""
    rng = np.random.default_rng(seed)
    ctrl = DAVGMPCController(switch_cost=switch_cost)
    body = np.array([0.0, 0.0, 0.4])
    pose = np.array([-3.0, 0.0, 0.0])
    ctrl.reset(0, make_info(*pose, [body]))
    lim = ROBOT["limits"]
    length, sides = 0.0, []
    for k in range(120):
        noisy = body + np.r_[rng.normal(0.0, 0.08, 2), 0.0]
        a = ctrl.act(None, make_info(*pose, [noisy], t=0.05 * k))
        vx = a[0] * (lim["vx_max"] if a[0] > 0 else -lim["vx_min"])
        vy, w = a[1] * lim["vy_max"], a[2] * lim["omega_max"]
        c, s = math.cos(pose[2]), math.sin(pose[2])
        step = 0.05 * np.array([c * vx - s * vy, s * vx + c * vy, w])
        length += float(np.hypot(step[0], step[1]))
        pose = pose + step
        if pose[0] < -1.0 and len(ctrl.path) > 2:
            sides.append(np.sign(ctrl.path[1, 1]))
        if np.hypot(pose[0] - 3.0, pose[1]) < 0.1:
            break
    assert np.hypot(pose[0] - 3.0, pose[1]) < 0.3  # arrived
    return length, int(np.count_nonzero(np.diff(sides)))


def test_no_oscillation_between_the_sides_of_a_body_on_the_straight_line():
    optimum = DAVGPlanner(BaselineConfig().davg).plan((-3.0, 0.0, 0.0), (3.0, 0.0), [(0, 0, 0.8)])
    held = [_symmetric_run(0.3, s) for s in range(3)]
    plain = [_symmetric_run(0.0, s) for s in range(3)]
    assert all(flips == 0 for _, flips in held), held
    assert sum(flips for _, flips in plain) >= 3, plain  # measured 6: the test can fail
    overhead = max(length for length, _ in held) / optimum.length - 1.0
    assert overhead < 0.03, overhead  # measured ~1 %


# ------------------------------------------------------------------------------ in the env
#: The baseline before the contested-ball work (issue 12's second pass): no free side, no
#: rolled-on ball, blind search turns, no route hysteresis, 0.6 m/s on the last metre.
BEFORE = {
    "free_side": False,
    "ball_predict": False,
    "spin_guard": 0.0,
    "switch_cost": 0.0,
    "contest_speed": 0.6,
    # the reference's turn rate before the third pass (now the robot's omega_max, 2.0 rad/s)
    "trajectory": TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5, speed_profile=True),
}


def _episode(kwargs: dict, index: int) -> dict:
    return family_episode(agents.make("davg_lmpc", **kwargs), "contested_ball", index)


def test_a_contested_ball_the_old_baseline_collided_at_is_reached_without_contact():
    # contested_ball train instance 3: two opponents at the ball; measured before 4 contacts
    # (6.7 s), now none (3.6 s), approaching from the ball's free side.
    before, now = _episode(BEFORE, 3), _episode({}, 3)
    assert before["collisions"] >= 1, before
    assert now["success"] and now["collisions"] == 0, now
    assert now["time_to_ball"] <= before["time_to_ball"], (now, before)
