"""Scripted humans: referee waypoints, handler and sudden-obstacle timing, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from soccer_env.behaviours import HUMAN_BEHAVIOURS, make_human_behaviour, parking_spot
from tests.soccer_env.kinematic_world import KinematicWorld

DT = 0.05


def world(humans=((0.0, 0.0),), robot=(-2.0, 1.0, 0.5)) -> KinematicWorld:
    return KinematicWorld([robot], ["blue"], human_position=humans, ball=(3.0, 0.0), dt=DT)


def run(w: KinematicWorld, behaviour, steps: int, seed: int = 0):
    state = w.state()
    behaviour.reset(0, state, np.random.default_rng(seed))
    log = []
    for _ in range(steps):
        cmd = behaviour.act(0, state, DT)
        assert np.all(np.isfinite(cmd.velocity)) and cmd.velocity.shape == (2,)
        state = w.step(None, [cmd])
        log.append((state.time, state.human_position[0].copy(), bool(state.human_active[0])))
    return log


def test_registered_under_their_names() -> None:
    for name in ("standing", "referee", "handler", "sudden"):
        assert name in HUMAN_BEHAVIOURS
    with pytest.raises(ValueError, match=r"unknown human behaviour 'refree'.*'referee'"):
        make_human_behaviour("refree")


@pytest.mark.parametrize(
    ("name", "params", "message"),
    [
        ("referee", {"waypoints": []}, "waypoints"),
        ("referee", {"waypoints": [[0, 0, 0]]}, "waypoints"),
        ("referee", {"speed": 0.0}, "speed: must be a finite number > 0"),
        ("referee", {"pause": -1.0}, "pause: must be a finite number >= 0"),
        ("handler", {"position": [0.0]}, "position"),
        ("handler", {"entry_time": -1.0}, "entry_time"),
        ("handler", {"entry_time": 5.0, "exit_time": 2.0}, "exit_time: must be > entry_time"),
        ("handler", {"speed": math.nan}, "speed"),
        ("sudden", {"time": -0.5}, "time: must be a finite number >= 0"),
        ("sudden", {"distance": 0.0}, "distance: must be a finite number > 0"),
        ("sudden", {"duration": 0.0}, "duration: must be a number > 0"),
        ("sudden", {"target": 3}, "target"),
    ],
)
def test_invalid_params_name_the_field(name: str, params: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_human_behaviour(name, **params)


def test_referee_visits_waypoints_in_order_at_speed_and_loops() -> None:
    wps = [[1.0, 0.0], [1.0, 2.0], [-1.0, 2.0]]
    ref = make_human_behaviour("referee", waypoints=wps, speed=1.2, pause=0.5)
    log = run(world(), ref, steps=400)
    pos = np.array([p for _, p, _ in log])
    for w in wps:
        assert np.min(np.hypot(*(pos - w).T)) < 1e-6
    assert ref.visited[:7] == [0, 1, 2, 0, 1, 2, 0]
    speeds = np.hypot(*np.diff(pos, axis=0).T) / DT
    assert speeds.max() <= 1.2 + 1e-9
    # A pause: ~0.5 s standing at the first waypoint.
    at_first = np.flatnonzero(np.hypot(*(pos - wps[0]).T) < 1e-6)
    run_end = np.flatnonzero(np.diff(at_first) > 1)
    first_stay = (run_end[0] + 1 if run_end.size else at_first.size) * DT
    assert 0.5 - 1e-9 <= first_stay <= 0.5 + 2 * DT + 1e-9
    assert all(active for _, _, active in log)


def test_referee_without_loop_stays_at_the_last_waypoint() -> None:
    ref = make_human_behaviour("referee", waypoints=[[0.5, 0.0], [0.5, 1.0]], pause=0.0, loop=False)
    log = run(world(), ref, steps=100)
    np.testing.assert_allclose(log[-1][1], [0.5, 1.0])


def test_handler_enters_stands_and_leaves_on_time() -> None:
    w = world(humans=((5.0, -5.0),))
    h = make_human_behaviour("handler", position=[1.0, 3.0], entry_time=2.0, exit_time=6.0)
    log = run(w, h, steps=260)
    park = parking_spot(w.field, 0)
    for t, p, active in log:
        if t <= 2.0 - 1e-9:
            assert not active
            np.testing.assert_allclose(p, park)
            assert abs(p[1]) > w.field.half_width  # parked off the pitch
    entered = [t for t, _, a in log if a]
    assert entered[0] == pytest.approx(2.0 + DT)  # first active state is after the entry step
    on_spot = [t for t, p, a in log if a and np.hypot(*(p - [1.0, 3.0])) < 1e-6]
    assert on_spot and 4.0 - 1e-6 < on_spot[0] < 4.0 + 3 * DT  # 2 m from the gate at 1 m/s
    standing = [p for t, p, a in log if on_spot[0] <= t <= 6.0]
    np.testing.assert_allclose(standing, [[1.0, 3.0]] * len(standing))
    inactive_after = [t for t, _, a in log if t > 6.0 and not a]
    # The gate is 0.5 m beyond the touchline (y = 5): a 2 m walk at 1 m/s, then gone.
    assert inactive_after and 8.0 < inactive_after[0] < 8.0 + 3 * DT
    assert all(not a for t, _, a in log if t >= inactive_after[0])
    np.testing.assert_allclose(log[-1][1], park)


def test_sudden_obstacle_appears_in_front_of_the_target() -> None:
    robot = (-2.0, 1.0, 0.5)
    w = world(humans=((5.0, -5.0),), robot=robot)
    s = make_human_behaviour("sudden", time=1.0, distance=1.2, duration=2.0, target="blue_0")
    turn = np.array([[0.5, 0.0, 0.3, 0.0]])  # the target walks and turns: the spot is taken live
    state = w.state()
    s.reset(0, state, np.random.default_rng(0))
    appeared = None
    for _ in range(100):
        cmd = s.act(0, state, DT)
        pose_then = state.robot_pose[0].copy()
        state = w.step(turn, [cmd])
        if state.human_active[0] and appeared is None:
            appeared = state.time - DT
            expect = pose_then[:2] + 1.2 * np.array(
                [math.cos(pose_then[2]), math.sin(pose_then[2])]
            )
            np.testing.assert_allclose(state.human_position[0], expect, atol=1e-12)
            spot = state.human_position[0].copy()
        t = state.time - DT  # the time the command was issued for
        if t < 1.0 - 1e-9:
            assert not state.human_active[0]
            assert abs(state.human_position[0][1]) > w.field.half_width
        elif t < 3.0 - 1e-9:
            assert state.human_active[0]
            np.testing.assert_allclose(state.human_position[0], spot)
        else:
            assert not state.human_active[0]
            assert abs(state.human_position[0][1]) > w.field.half_width
    assert appeared == pytest.approx(1.0)


def test_sudden_obstacle_stays_on_the_pitch_in_front_of_a_robot_facing_a_line() -> None:
    w = world(humans=((5.0, -5.0),), robot=(6.2, 4.0, 0.6))  # near the corner, facing out
    s = make_human_behaviour("sudden", time=0.0, distance=2.0, duration=2.0, target="blue_0")
    state = w.state()
    s.reset(0, state, np.random.default_rng(0))
    state = w.step(np.zeros((1, 4)), [s.act(0, state, DT)])
    assert state.human_active[0]
    np.testing.assert_allclose(
        state.human_position[0], [w.field.half_length, w.field.half_width], atol=1e-9
    )


def test_sudden_unknown_target() -> None:
    s = make_human_behaviour("sudden", target="red_3")
    with pytest.raises(ValueError, match=r"target: no robot named 'red_3'"):
        s.reset(0, world().state(), np.random.default_rng(0))


def test_humans_are_deterministic() -> None:
    def trace():
        h = make_human_behaviour("referee", waypoints=[[2.0, 2.0], [-2.0, 1.0]], speed=0.9)
        return np.array([p for _, p, _ in run(world(), h, steps=120)])

    np.testing.assert_array_equal(trace(), trace())
