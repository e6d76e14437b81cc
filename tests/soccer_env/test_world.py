"""Physics without the env: ball rolling resistance, collision counting, kicks, pickling."""

from __future__ import annotations

import itertools
import pickle

import numpy as np

from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.sim.world import World
from soccer_env.tasks.metrics import clearances


def make_world(robots, humans=(), radius=0.3, ball=(5.0, 3.0)):
    n = len(robots)
    names = tuple(f"blue_{i}" for i in range(n))
    w = World(
        FieldConfig(),
        RobotConfig(),
        PhysicsConfig(),
        names,
        ("blue",) * n,
        np.full(len(humans), radius),
    )
    w.reset(np.array(robots, float), np.array(humans, float).reshape(-1, 2), np.array(ball))
    return w


def drive(w, cmd, steps):
    for _ in range(steps):
        w.command_robots(np.array(cmd, float))
        w.step()


def test_ball_decelerates_and_stops():
    w = make_world([(-6.0, -4.0, 0.0)], ball=(-3.0, 0.0))
    w.ball_body.velocity = (4.0, 0.0)
    speeds = []
    for _ in range(200):
        drive(w, [[0, 0, 0]], 1)
        speeds.append(abs(w.ball_body.velocity.x))
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(speeds))
    assert speeds[-1] == 0.0
    travelled = w.ball_body.position.x + 3.0
    # Coulomb 0.6 m/s^2 plus 0.3/s drag: between the pure-drag and pure-Coulomb distances.
    assert 2.0 < travelled < 4.0**2 / (2 * 0.6)
    stopped_at = next(i for i, s in enumerate(speeds) if s == 0.0)
    assert stopped_at * 0.05 < 4.0 / 0.6


def test_robot_pushed_into_wall_counts_one_collision():
    w = make_world([(6.5, 0.0, 0.0)])
    drive(w, [[2.0, 0.0, 0.0]], 80)  # 4 s of pushing against the wall at x = 8 m
    assert w.collisions.tolist() == [[0, 0, 1]]
    x = w.state().robot_pose[0, 0]
    assert 7.6 < x < 8.0 - 0.05 - 0.3 + 0.01  # stopped at the wall's surface (slop 5 mm)


def test_robot_robot_contact_counts_once_for_both():
    w = make_world([(-1.0, 0.0, 0.0), (1.0, 0.0, np.pi)])
    drive(w, [[1.0, 0, 0], [1.0, 0, 0]], 60)  # head-on, then keep pushing
    assert w.collisions[:, 0].tolist() == [1, 1]
    assert w.collisions[:, 1:].sum() == 0


def test_human_collision_and_no_deep_penetration():
    w = make_world([(0.0, 0.0, 0.0)], humans=[(2.0, 0.1)])
    worst = np.inf
    for _ in range(60):
        drive(w, [[2.0, 0, 0]], 1)
        worst = min(worst, clearances(w.state())[0])
    assert w.collisions.tolist() == [[0, 1, 0]]
    assert worst > -0.02


def test_inactive_human_is_not_collidable():
    w = make_world([(0.0, 0.0, 0.0)], humans=[(1.5, 0.0)])
    w.set_human_active(0, False)
    drive(w, [[2.0, 0, 0]], 40)
    assert w.collisions.sum() == 0
    assert w.state().robot_pose[0, 0] > 2.5


def test_kick_only_when_ball_in_front_and_in_reach():
    w = make_world([(0.0, 0.0, 0.0)], ball=(0.45, 0.0))
    assert w.kick(0)
    assert np.isclose(w.ball_body.velocity.x, RobotConfig().kick_speed)
    assert not w.kick(0)  # cooldown
    w2 = make_world([(0.0, 0.0, np.pi)], ball=(0.45, 0.0))
    assert not w2.kick(0)  # ball behind
    w3 = make_world([(0.0, 0.0, 0.0)], ball=(1.5, 0.0))
    assert not w3.kick(0)  # out of reach


def test_goal_and_out_events():
    w = make_world([(0.0, 0.0, 0.0)], ball=(7.3, 0.5))
    assert w.ball_event() == "blue"
    w.place_ball(np.array([-7.3, -0.2]))
    assert w.ball_event() == "red"
    w.place_ball(np.array([7.3, 3.0]))
    assert w.ball_event() == "out"
    w.drop_ball_in()
    assert w.ball_event() is None
    assert np.allclose(tuple(w.ball_body.position), (6.7, 3.0))


def test_world_pickles_mid_motion():
    w = make_world([(0.0, 0.0, 0.2)], humans=[(3.0, 3.0)])
    drive(w, [[1.5, 0.2, 0.5]], 10)
    w2 = pickle.loads(pickle.dumps(w))
    drive(w, [[1.5, 0.2, 0.5]], 10)
    drive(w2, [[1.5, 0.2, 0.5]], 10)
    np.testing.assert_allclose(w.state().robot_pose, w2.state().robot_pose, atol=1e-9)


def test_corner_is_one_wall_collision_and_pickle_does_not_recount():
    w = make_world([(6.5, 3.5, np.pi / 4)])
    drive(w, [[2.0, 0.0, 0.0]], 60)  # into the (8, 5.5) corner: touches two wall segments
    x, y, _ = w.state().robot_pose[0]
    assert x > 7.6 and y > 5.1
    assert w.collisions.tolist() == [[0, 0, 1]]
    w2 = pickle.loads(pickle.dumps(w))
    drive(w2, [[2.0, 0.0, 0.0]], 20)  # still pressed into the corner after the rebuild
    assert w2.collisions.tolist() == [[0, 0, 1]]
    drive(w2, [[-0.6, 0.0, 0.0]], 40)  # back off, then hit it again: a new collision
    drive(w2, [[2.0, 0.0, 0.0]], 40)
    assert w2.collisions.tolist() == [[0, 0, 2]]
