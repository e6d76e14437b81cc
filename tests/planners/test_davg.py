"""DAVG planner: API, input validation, edge cases and the Fig. 11 special cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.davg import STATUSES, DAVGConfig, DAVGPlanner, Path
from tests.planners.davg_oracle import assert_valid_path, oracle_plan


def plan(start, goal, obstacles, **kw):
    cfg = DAVGConfig(**kw)
    path = DAVGPlanner(cfg).plan(start=start, goal=goal, obstacles=np.asarray(obstacles, float))
    assert isinstance(path, Path) and path.status in STATUSES
    assert_valid_path(path, start, goal, obstacles, cfg)
    return path


def oracle_cost(start, goal, obstacles, **kw):
    cfg = DAVGConfig(**kw)
    return oracle_plan(
        start,
        goal,
        np.asarray(obstacles, float).reshape(-1, 3).tolist(),
        cfg.n_sides,
        cfg.turn_weight,
        cfg.inflation,
        cfg.phase,
        cfg.tolerance,
    )


def test_api_and_types() -> None:
    path = DAVGPlanner(DAVGConfig(n_sides=10, turn_weight=0.5, inflation=0.0)).plan(
        start=(0.0, 0.0, 0.0), goal=(6.0, 0.0), obstacles=np.array([[3.0, 0.0, 1.0]])
    )
    assert path.waypoints.dtype == float and path.waypoints.shape[1] == 2
    assert path.status == "ok"
    assert path.active_obstacles.tolist() == [0]
    assert path.length > 6.0 and path.turning > 0
    assert path.cost == pytest.approx(path.length + 0.5 * path.turning)
    assert DAVGPlanner().config == DAVGConfig()


def test_empty_obstacles_is_straight_line() -> None:
    path = plan((0, 0, math.pi / 2), (3, 4, 0.0), np.zeros((0, 3)), turn_weight=2.0)
    assert path.waypoints.tolist() == [[0, 0], [3, 4]]
    turn = (math.pi / 2 - math.atan2(4, 3)) + math.atan2(4, 3)
    assert path.cost == pytest.approx(5 + 2.0 * turn)
    assert plan((0, 0, 0), (1, 1), []).status == "ok"


def test_start_equals_goal_is_trivial() -> None:
    path = plan((1, 2, 0.0), (1, 2, math.pi / 2), [[1, 2, 0.5]], turn_weight=1.0)
    assert path.status == "trivial" and path.length == 0
    assert path.cost == pytest.approx(math.pi / 2)


def test_slides_along_edge_and_touches_vertex() -> None:
    square = [[0.0, 0.0, 1.0]]  # n=4, phase π/4: the square [-1, 1]²
    along = plan((-3, 1, 0), (3, 1), square, n_sides=4, phase=math.pi / 4, turn_weight=0)
    assert along.waypoints.shape[0] == 2 and along.length == pytest.approx(6)
    corner = plan((0, 2, 0), (2, 0), square, n_sides=4, phase=math.pi / 4, turn_weight=0)
    assert corner.length == pytest.approx(math.sqrt(8))  # straight, touching the corner (1, 1)


def test_zero_radius_and_duplicate_obstacles() -> None:
    obstacles = [[2, 0, 0.0], [2, 0, 0.0], [3, 0.5, 0.4], [3, 0.5, 0.4]]
    for w in (0.0, 0.7):
        path = plan((0, 0, 0), (5, 0), obstacles, turn_weight=w)
        assert path.cost == pytest.approx(
            oracle_cost((0, 0, 0), (5, 0), obstacles, turn_weight=w)["cost"], rel=1e-9
        )


def test_touching_and_overlapping_obstacles() -> None:
    touching = [[0, 0, 1], [2, 0, 1]]  # two squares sharing the edge x = 1
    path = plan((-3, 0, 0), (5, 0), touching, n_sides=4, phase=math.pi / 4, turn_weight=0.3)
    assert path.cost == pytest.approx(
        oracle_cost((-3, 0, 0), (5, 0), touching, n_sides=4, phase=math.pi / 4, turn_weight=0.3)[
            "cost"
        ]
    )
    assert np.all(np.abs(path.waypoints[1:-1, 1]) >= 1 - 1e-9)
    overlapping = [[0, 0, 1], [1.2, 0.3, 1], [0.5, -0.8, 0.7]]
    for w in (0.0, 1.0):
        p = plan((-3, 0.1, 0), (4, -0.2, 0), overlapping, turn_weight=w)
        o = oracle_cost((-3, 0.1, 0), (4, -0.2, 0), overlapping, turn_weight=w)
        assert p.status == o["status"] == "ok"
        assert p.cost == pytest.approx(o["cost"], rel=1e-9)


def test_unreachable_goal_in_ring() -> None:
    ring = [
        [3 * math.cos(a), 3 * math.sin(a), 0.9]
        for a in np.linspace(0, 2 * math.pi, 12, endpoint=False)
    ]
    path = plan((-6, 0, 0), (0, 0), ring)
    assert path.status == "unreachable" and not path.reached
    assert path.waypoints.tolist() == [[-6, 0], [0, 0]]
    assert oracle_cost((-6, 0, 0), (0, 0), ring)["status"] == "unreachable"


def test_active_region_excludes_far_obstacles() -> None:
    obstacles = [[3, 0, 1], [3, 6, 1], [-5, -5, 0.5], [3, 1.4, 0.5]]
    path = plan((0, 0, 0), (6, 0), obstacles)
    assert path.active_obstacles.tolist() == [0, 3]
    full = plan((0, 0, 0), (6, 0), obstacles, active_region=False)
    assert full.active_obstacles.tolist() == [0, 1, 2, 3]
    assert full.cost == pytest.approx(path.cost, rel=1e-12)


def test_deterministic() -> None:
    rng = np.random.default_rng(5)
    obs = np.column_stack([rng.uniform(-4, 4, 8), rng.uniform(-3, 3, 8), rng.uniform(0.3, 0.8, 8)])
    p1 = plan((-6, 0, 0.3), (6, 1), obs)
    p2 = plan((-6, 0, 0.3), (6, 1), obs.copy())
    assert np.array_equal(p1.waypoints, p2.waypoints) and p1.cost == p2.cost


# --- Fig. 11 (a)-(b): the start heading picks the side --------------------------------------
@pytest.mark.parametrize("n_sides", [4, 10, 18])
def test_fig11ab_start_heading_changes_side(n_sides: int) -> None:
    obstacles = [[3.0, 0.0, 1.0]]
    up = plan((0, 0, math.pi / 3), (6, 0), obstacles, n_sides=n_sides, turn_weight=1.0)
    down = plan((0, 0, -math.pi / 3), (6, 0), obstacles, n_sides=n_sides, turn_weight=1.0)
    assert np.all(up.waypoints[1:-1, 1] > 0) and np.all(down.waypoints[1:-1, 1] < 0)
    assert up.cost == pytest.approx(down.cost)  # mirror images
    # Without turn cost the heading is irrelevant to the choice: both pick the same side.
    a = plan((0, 0, math.pi / 3), (6, 0.2), obstacles, n_sides=n_sides, turn_weight=0.0)
    b = plan((0, 0, -math.pi / 3), (6, 0.2), obstacles, n_sides=n_sides, turn_weight=0.0)
    assert np.array_equal(a.waypoints, b.waypoints)


# --- Fig. 11 (c)-(d): exits from inside an obstacle --------------------------------------------
def _exit_expected(point, direction, obstacle, n):
    cfg = DAVGConfig(n_sides=n)
    x, y, r = obstacle
    rad = (r + cfg.inflation) / math.cos(math.pi / n)
    verts = [
        (x + rad * math.cos(2 * math.pi * k / n), y + rad * math.sin(2 * math.pi * k / n))
        for k in range(n)
    ]
    ahead = [
        v for v in verts if (v[0] - point[0]) * direction[0] + (v[1] - point[1]) * direction[1] > 0
    ]
    return min(ahead, key=lambda v: math.dist(v, point[:2]))


@pytest.mark.parametrize("heading", [0.0, 0.7, 2.0, -2.5, math.pi])
def test_fig11c_start_inside_exits_in_heading_direction(heading: float) -> None:
    obstacle = (0.3, 0.2, 1.0)
    start = (0.0, 0.0, heading)
    path = plan(start, (5.0, 1.0), [obstacle, (3.0, 3.0, 0.5)], turn_weight=0.5)
    assert path.status == "start_inside"
    direction = (math.cos(heading), math.sin(heading))
    exit_vertex = path.waypoints[1]
    assert (exit_vertex - start[:2]) @ direction > 0
    np.testing.assert_allclose(exit_vertex, _exit_expected(start, direction, obstacle, 10))


def test_fig11c_opposite_headings_exit_opposite_sides() -> None:
    east = plan((0, 0, 0.0), (0, 5), [(0.1, 0, 1)])
    west = plan((0, 0, math.pi), (0, 5), [(0.1, 0, 1)])
    assert east.waypoints[1, 0] > 0 > west.waypoints[1, 0]


def test_fig11d_goal_inside_enters_from_coming_direction() -> None:
    obstacle = (5.0, 0.3, 1.0)
    start = (0.0, 0.0, 0.0)
    goal = (5.2, 0.0)
    path = plan(start, goal, [obstacle])
    assert path.status == "goal_inside"
    coming = np.subtract(start[:2], goal) / math.dist(start[:2], goal)
    np.testing.assert_allclose(path.waypoints[-2], _exit_expected(goal, coming, obstacle, 10))
    # With a goal heading the last segment arrives along it: entry vertex behind the goal.
    posed = plan(start, (5.2, 0.0, math.pi), [obstacle])
    assert posed.waypoints[-2, 0] > 5.2
    np.testing.assert_allclose(posed.waypoints[-2], _exit_expected(goal, (1.0, 0.0), obstacle, 10))


def test_start_and_goal_inside() -> None:
    obstacles = [(0, 0, 1.0), (6, 0, 1.0), (3, 0, 0.8)]
    path = plan((0.2, 0, 0.0), (5.8, 0.1, 0.0), obstacles)
    assert path.status == "start_and_goal_inside"
    o = oracle_cost((0.2, 0, 0.0), (5.8, 0.1, 0.0), obstacles)
    assert o["status"] == path.status and path.cost == pytest.approx(o["cost"], rel=1e-9)


# --- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"start": (0, math.nan, 0)}, "start"),
        ({"start": (0, 0)}, "start"),
        ({"start": "abc"}, "start"),
        ({"goal": (math.inf, 0)}, "goal"),
        ({"goal": (1, 2, 3, 4)}, "goal"),
        ({"obstacles": [[1, 2, -0.1]]}, "obstacles"),
        ({"obstacles": [[1, 2]]}, "obstacles"),
        ({"obstacles": [1, 2, 3]}, "obstacles"),
        ({"obstacles": [[1, math.nan, 1]]}, "obstacles"),
        ({"obstacles": np.zeros((2, 3, 1))}, "obstacles"),
    ],
)
def test_bad_plan_input(kwargs: dict, name: str) -> None:
    args = {"start": (0, 0, 0), "goal": (1, 1), "obstacles": np.zeros((0, 3))} | kwargs
    with pytest.raises(ValueError, match=name):
        DAVGPlanner().plan(**args)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n_sides": 2}, "n_sides"),
        ({"n_sides": 4.0}, "n_sides"),
        ({"turn_weight": -1.0}, "turn_weight"),
        ({"turn_weight": math.nan}, "turn_weight"),
        ({"inflation": -0.1}, "inflation"),
        ({"phase": math.inf}, "phase"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"active_region": 1}, "active_region"),
    ],
)
def test_bad_config(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        DAVGConfig(**kwargs)
