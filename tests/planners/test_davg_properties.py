"""Property tests: the fast DAVG planner against the literal Algorithms 1–2 oracle.

Thousands of random scenes overall: four hypothesis properties (derandomized, bounded) plus a seeded
numpy loop on benchmark-like scenes. Costs must agree within 1e-9 relative, with and without the
active region, with and without turn cost and tangent pruning; every returned path must keep out of
obstacle interiors (independent dense-sampling check) and satisfy the cost definition.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planners.davg import DAVGConfig, DAVGPlanner
from scripts.bench.davg import random_scene
from tests.planners.davg_oracle import assert_valid_path, oracle_plan

SETTINGS = settings(
    max_examples=500,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

coord = st.floats(-4.0, 4.0, allow_nan=False, allow_infinity=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False, allow_infinity=False)
radius = st.floats(0.05, 1.5)
unit = st.floats(0.1, 0.9)
circle = st.tuples(coord, st.floats(-3.0, 3.0), radius)


@st.composite
def scenes(draw, max_obstacles: int = 4):
    """Start, goal (with or without heading) and circles; sometimes start/goal inside one."""
    obstacles = draw(st.lists(circle, min_size=0, max_size=max_obstacles))
    start = (draw(coord), draw(st.floats(-3.0, 3.0)), draw(angle))
    goal_xy = (draw(coord), draw(st.floats(-3.0, 3.0)))
    goal = (*goal_xy, draw(angle)) if draw(st.booleans()) else goal_xy
    # Obstacles across the S–G line make the search non-trivial.
    for t, side, r in draw(st.lists(st.tuples(unit, st.floats(-0.8, 0.8), radius), max_size=3)):
        along = (goal_xy[0] - start[0], goal_xy[1] - start[1])
        norm = math.hypot(*along) or 1.0
        obstacles.append(
            (
                start[0] + t * along[0] - side * along[1] / norm,
                start[1] + t * along[1] + side * along[0] / norm,
                r,
            )
        )
    cover = draw(st.sampled_from(["none"] * 4 + ["start", "goal", "both"]))
    offset = (draw(st.floats(-0.4, 0.4)), draw(st.floats(-0.4, 0.4)))
    if cover in ("start", "both"):
        obstacles.append((start[0] + offset[0], start[1] + offset[1], 0.7))
    if cover in ("goal", "both"):
        obstacles.append((goal[0] - offset[1], goal[1] + offset[0], 0.6))
    return start, goal, np.array(obstacles, dtype=float).reshape(-1, 3)


def check_against_oracle(start, goal, obstacles, n_sides, turn_weight, phase=0.0, inflation=0.0):
    oracle = oracle_plan(start, goal, obstacles.tolist(), n_sides, turn_weight, inflation, phase)
    for active in (True, False):
        cfg = DAVGConfig(
            n_sides=n_sides,
            turn_weight=turn_weight,
            inflation=inflation,
            phase=phase,
            active_region=active,
        )
        path = DAVGPlanner(cfg).plan(start, goal, obstacles)
        assert path.status == oracle["status"], (active, path.status, oracle["status"])
        assert math.isclose(path.cost, oracle["cost"], rel_tol=1e-9, abs_tol=1e-12), (
            active,
            path.cost,
            oracle["cost"],
        )
        assert_valid_path(path, start, goal, obstacles, cfg)


@SETTINGS
@given(scenes(), st.sampled_from([3, 4, 5, 6, 8]))
def test_shortest_path_matches_oracle(scene, n_sides) -> None:
    check_against_oracle(*scene, n_sides=n_sides, turn_weight=0.0)


@SETTINGS
@given(scenes(), st.sampled_from([3, 4, 6, 7]), st.floats(0.01, 5.0))
def test_turn_weighted_path_matches_oracle(scene, n_sides, turn_weight) -> None:
    check_against_oracle(*scene, n_sides=n_sides, turn_weight=turn_weight)


@SETTINGS
@given(scenes(), st.sampled_from([4, 5, 10]), angle, st.floats(0.0, 0.5), st.floats(0.0, 2.0))
def test_phase_and_inflation_match_oracle(scene, n_sides, phase, inflation, turn_weight) -> None:
    check_against_oracle(
        *scene, n_sides=n_sides, turn_weight=turn_weight, phase=phase, inflation=inflation
    )


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(scenes(max_obstacles=7), st.sampled_from([4, 6, 10]), st.floats(0.0, 3.0))
def test_pruning_and_active_region_do_not_change_cost(scene, n_sides, turn_weight) -> None:
    start, goal, obstacles = scene
    costs = []
    for active in (True, False):
        for prune in (True, False):
            cfg = DAVGConfig(
                n_sides=n_sides, turn_weight=turn_weight, active_region=active, prune_tangents=prune
            )
            path = DAVGPlanner(cfg).plan(start, goal, obstacles)
            assert_valid_path(path, start, goal, obstacles, cfg)
            costs.append(path.cost)
    assert max(costs) - min(costs) <= 1e-9 * max(1.0, min(costs)), costs


def test_benchmark_scenes_match_oracle() -> None:
    """Seeded loop over the benchmark's scene generator (overlaps included)."""
    rng = np.random.default_rng(2024)
    for i in range(500):
        start, goal, obstacles = random_scene(rng, int(rng.integers(1, 7)))
        if i % 3 == 0:
            goal = (*goal, float(rng.uniform(-math.pi, math.pi)))
        check_against_oracle(
            start,
            goal,
            obstacles,
            n_sides=int(rng.choice([4, 6, 8])),
            turn_weight=float(rng.choice([0.0, 0.5, 2.0])),
        )
