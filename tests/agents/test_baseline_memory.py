"""The obstacle memory's handling of rows the perception reports from its own memory
(``BaselineConfig.memory_stale``) and the cf-MPC's wall rows (``BaselineConfig.walls``)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.baseline import BaselineConfig
from agents.baseline.obstacles import WALL_RADIUS, ObstacleMemory, wall_rows


def _walk_out_of_view(stale_rows: bool) -> list[int]:
    """A body walks past the robot at 1 m/s and leaves the camera's view at t = 0.5 s; the
    perception then reports it where it was last seen (age growing, velocity 0) for 0.5 s and
    drops it. Returns the number of bodies the memory gives at each tick until t = 3 s."""
    mem = ObstacleMemory(horizon=3.0, moving_horizon=0.5, stale_rows=stale_rows)
    pose = np.array([0.0, 0.0, 0.0])  # facing +x; the body is beside the robot at y = 1.5
    counts = []
    last = None
    for k in range(61):
        t = 0.05 * k
        if t <= 0.5:  # in view, moving
            last = np.array([[2.0 - 2.0 * t, 1.5, 0.3]])
            det, vel, age = last, np.array([[-1.0, 0.0]]), np.zeros(1)
        elif t <= 1.0:  # the perception's own memory: where it was, velocity 0, age > 0
            det, vel, age = last, np.zeros((1, 2)), np.array([t - 0.5])
        else:
            det, vel, age = np.zeros((0, 3)), np.zeros((0, 2)), np.zeros(0)
        counts.append(len(mem(det, pose, t, vel, age)))
    return counts


def test_stale_rows_keep_a_moving_body_moving_not_a_standing_phantom():
    old = _walk_out_of_view(stale_rows=False)
    new = _walk_out_of_view(stale_rows=True)
    # Both keep the body while the perception reports it.
    assert all(c == 1 for c in old[:21]) and all(c == 1 for c in new[:21])
    # Old: each stale report is a fresh sighting of a standing body -> a phantom for 3 s more.
    assert old[-1] == 1
    # New: last seen at t = 0.5 s moving, so it is gone 0.5 s after that (memory_moving)...
    assert new[-1] == 0
    # ...but kept while the perception still reports it (t <= 1.0 s).
    assert new[20] == 1


def test_stale_rows_carry_the_speed_of_the_sighting_they_continue():
    mem = ObstacleMemory(horizon=3.0, stale_rows=True)
    pose = np.zeros(3)
    body = np.array([[1.0, 1.5, 0.3]])
    mem(body, pose, 0.0, np.array([[-1.2, 0.0]]), np.zeros(1))
    mem(body, pose, 0.05, np.zeros((1, 2)), np.array([0.05]))
    assert mem.speeds[0] == pytest.approx(1.2)
    plain = ObstacleMemory(horizon=3.0)
    plain(body, pose, 0.0, np.array([[-1.2, 0.0]]), np.zeros(1))
    plain(body, pose, 0.05, np.zeros((1, 2)), np.array([0.05]))
    assert plain.speeds[0] == 0.0


def test_wall_rows_are_the_walls_moved_in_by_the_clearance():
    rows = wall_rows(np.array([7.5, 0.0]), (8.0, 5.5), 0.45, 1.0)
    assert rows.shape == (1, 3)  # only the +x wall is within 1 m
    cx, cy, r = rows[0]
    assert cy == 0.0 and r == pytest.approx(WALL_RADIUS + 0.45)
    # The circle's boundary nearest the robot is the wall at x = 8 moved in by 0.45 m.
    assert cx - r == pytest.approx(8.0 - 0.45)
    # A robot already within the clearance gets "no closer": the row passes through it.
    inside = wall_rows(np.array([7.8, 0.0]), (8.0, 5.5), 0.45, 1.0)
    assert inside[0, 0] - inside[0, 2] == pytest.approx(7.8)
    assert wall_rows(np.zeros(2), (8.0, 5.5), 0.45, 1.0).shape == (0, 3)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"walls": (8.0,)}, "walls must be None or two numbers"),
        ({"walls": (8.0, -1.0)}, "walls must be None or two numbers"),
        ({"wall_range": 0.0}, "wall_range must be a finite number > 0"),
        ({"memory_stale": 1}, "memory_stale must be a bool"),
        ({"speed_margin": -0.1}, "speed_margin must be a finite number >= 0"),
    ],
)
def test_new_fields_are_checked(kwargs, match):
    with pytest.raises(ValueError, match=match):
        BaselineConfig(**kwargs)


def test_speed_margin_grows_only_moving_bodies_circles():
    from agents.baseline.obstacles import ObstacleConverter

    conv = ObstacleConverter(0.3, 0.1, speed_margin=0.25)
    bodies = np.array([[1.0, 0.0, 0.3], [0.0, 2.0, 0.3], [3.0, 0.0, 0.3]])
    out = conv(bodies, np.zeros(2), np.array([0.0, 0.2, 1.2]))
    # 0.3 + 0.3 + 0.1; a standing body's velocity noise (0.2 m/s) adds nothing; 1.2 m/s: 0.3 m.
    np.testing.assert_allclose(out[:, 2], [0.7, 0.7, 1.0])
    plain = ObstacleConverter(0.3, 0.1)(bodies, np.zeros(2), np.array([0.0, 0.2, 1.2]))
    np.testing.assert_allclose(plain[:, 2], 0.7)


def test_mpc_rows_add_walls_and_cut_a_circle_the_robot_is_inside():
    from agents.baseline import DAVGMPCController

    ctrl = DAVGMPCController(walls=(8.0, 5.5), inside_push=0.05)
    keep_out = np.array([[7.0, 0.5, 0.8], [5.0, 0.0, 0.7]])
    pose = np.array([7.3, 0.0, 0.0])  # 0.58 m from the first centre, inside its 0.8 m circle
    rows = ctrl._with_walls(pose, keep_out)
    assert rows.shape == (3, 3)  # the two bodies and the +x wall (0.7 m away)
    assert rows[0, 2] == pytest.approx(np.hypot(0.3, 0.5) + 0.05)
    assert rows[1, 2] == 0.7  # not inside: unchanged
    assert keep_out[0, 2] == 0.8  # the planner's circles are not modified
    assert rows[2, 0] - rows[2, 2] == pytest.approx(8.0 - 0.3 - 0.15)
    # Off by default: the rows are the keep-out circles themselves.
    assert DAVGMPCController()._with_walls(pose, keep_out) is keep_out
