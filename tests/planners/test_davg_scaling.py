"""The lazy visibility graph (what the planner searches) is the eager graph, edge for edge, and
the planner's results on many bodies are those of the eager graph and of the literal oracle.

Correctness only: plan times are measured by ``python -m scripts.benchmark davg`` (scaling row).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import planners.davg.lazy as lazy_module
import planners.davg.planner as planner_module
from planners.davg import DAVGConfig, DAVGPlanner
from planners.davg.lazy import LazyVisibilityGraph, build_lazy_graph, fan_pairs, near_pairs
from planners.davg.search import augmented_search
from planners.davg.visibility import build_graph, unit
from planners.geometry import regular_polygons
from tests.planners.davg_oracle import assert_valid_path, oracle_plan


def _scene(rng: np.random.Generator, n: int, half: float, radius=(0.3, 0.8)):
    """``n`` circles on a ``2·half`` × ``1.2·half`` m pitch, start and goal at its two ends."""
    start = (-half + 0.5, float(rng.uniform(-3, 3)), float(rng.uniform(-math.pi, math.pi)))
    goal = (half - 0.5, float(rng.uniform(-3, 3)))
    obstacles = np.column_stack(
        [
            rng.uniform(-half + 1.5, half - 1.5, n),
            rng.uniform(-0.6 * half, 0.6 * half, n),
            rng.uniform(*radius, n),
        ]
    )
    return start, goal, obstacles


def _both(start, goal, polys, prune, goal_heading=None):
    theta = start[2]
    coming = unit(goal_heading + math.pi) if goal_heading is not None else unit(math.pi)
    args = (np.array(start[:2]), np.array(goal[:2]), unit(theta), coming, polys, 1e-9, prune)
    return build_graph(*args), build_lazy_graph(*args)


def _assert_same_graph(eager, lazy: LazyVisibilityGraph) -> None:
    assert np.array_equal(eager.points, lazy.points)
    assert (eager.start_inside, eager.goal_inside) == (lazy.start_inside, lazy.goal_inside)
    n_nodes = eager.points.shape[0]
    for j in range(n_nodes):
        at = np.flatnonzero(eager.tail == j)
        keys, heads, lengths, headings = lazy.out_edges(j)
        assert heads == eager.head[at].tolist(), f"node {j}"
        assert lengths == eager.lengths[at].tolist() and headings == eager.headings[at].tolist()
        assert keys == [j * n_nodes + h for h in heads]


@pytest.mark.parametrize("seed", range(12))
def test_lazy_out_edges_equal_the_eager_graph(seed: int) -> None:
    """Every node's out-edges, lengths and headings, bit for bit: crowded scenes (covered
    vertices), start or goal inside an obstacle, pruning on and off."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 40))
    start, goal, obstacles = _scene(rng, n, float(rng.choice([4.0, 7.0])))
    if seed % 3 == 1:  # start inside a body
        obstacles[0] = (start[0] + 0.1, start[1], 0.6)
    if seed % 4 == 2:  # goal inside a body
        obstacles[-1] = (goal[0] - 0.1, goal[1], 0.6)
    polys = regular_polygons(obstacles, int(rng.choice([4, 6, 10])))
    eager, lazy = _both(start, goal, polys, prune=bool(seed % 5), goal_heading=0.3 * seed)
    _assert_same_graph(eager, lazy)


def test_search_on_the_lazy_graph_returns_the_eager_result() -> None:
    rng = np.random.default_rng(5)
    for i in range(20):
        start, goal, obstacles = _scene(rng, int(rng.integers(1, 25)), 6.0)
        polys = regular_polygons(obstacles, 8)
        gh = float(rng.uniform(-3, 3)) if i % 2 else None
        eager, lazy = _both(start, goal, polys, prune=True, goal_heading=gh)
        w = float(rng.choice([0.0, 0.5, 2.0]))
        assert augmented_search(eager, start[2], gh, w) == augmented_search(lazy, start[2], gh, w)


@pytest.mark.parametrize("half", [7.0, 20.0])
def test_plans_on_200_bodies_equal_the_eager_graph(monkeypatch, half: float) -> None:
    """200 bodies, crowded and spread: the planner's path equals the eager graph's exactly."""
    rng = np.random.default_rng(int(half))
    scenes = [_scene(rng, 200, half, (0.2, 0.4)) for _ in range(2)]
    cfg = DAVGConfig()
    lazy = [DAVGPlanner(cfg).plan(*s) for s in scenes]
    monkeypatch.setattr(planner_module, "build_lazy_graph", build_graph)
    eager = [DAVGPlanner(cfg).plan(*s) for s in scenes]
    for a, b, scene in zip(lazy, eager, scenes, strict=True):
        assert a.status == b.status and a.cost == b.cost
        assert np.array_equal(a.waypoints, b.waypoints)
        assert np.array_equal(a.active_obstacles, b.active_obstacles)
        assert_valid_path(a, *scene, cfg)


def test_many_bodies_match_the_oracle() -> None:
    rng = np.random.default_rng(2)
    cfg = DAVGConfig(n_sides=4, turn_weight=0.5)
    for _ in range(3):
        start, goal, obstacles = _scene(rng, 30, 6.0, (0.2, 0.5))
        path = DAVGPlanner(cfg).plan(start, goal, obstacles)
        want = oracle_plan(start, goal, obstacles.tolist(), 4, 0.5)
        assert path.status == want["status"]
        assert path.cost == pytest.approx(want["cost"], rel=1e-9)


@pytest.mark.parametrize("forced", ["windows", "tables"])
@pytest.mark.parametrize("seed", range(6))
def test_both_broad_phases_give_the_eager_graph(monkeypatch, forced: str, seed: int) -> None:
    """The angular fan windows and the x-strip near pairs (forced on for every node), and the
    whole tables (forced on for every size), each give the eager graph bit for bit, on crowded
    scenes (up to 150 bodies on a small pitch: most vertices covered) and spread ones."""
    on = forced == "windows"
    monkeypatch.setattr(lazy_module, "FAN_MIN_PAIRS", 0 if on else 10**12)
    monkeypatch.setattr(lazy_module, "NEAR_TABLE_MAX", 0 if on else 10**12)
    rng = np.random.default_rng(100 + seed)
    prune = seed != 4  # unpruned: every pair of a small scene
    n = int(rng.integers(20, 150)) if prune else 25
    half = float(rng.choice([5.0, 7.0, 15.0]))
    start, goal, obstacles = _scene(rng, n, half, (0.2, 0.8))
    if seed % 2:  # start inside a body, goal heading set
        obstacles[0] = (start[0] + 0.1, start[1], 0.6)
    polys = regular_polygons(obstacles, int(rng.choice([4, 10, 18])))
    eager, lazy = _both(start, goal, polys, prune=prune, goal_heading=0.5 * seed)
    _assert_same_graph(eager, lazy)


def _segment_meets_disk(origin, rel, center, radius) -> bool:
    t = float(np.clip(np.dot(center - origin, rel) / np.dot(rel, rel), 0.0, 1.0))
    return float(np.linalg.norm(origin + t * rel - center)) <= radius


@pytest.mark.parametrize("seed", range(8))
def test_fan_pairs_hold_every_segment_disk_contact(seed: int) -> None:
    """fan_pairs is a superset of the (disk, segment) contacts found by brute force, including
    directions exactly at ±π, disks around the origin and segments ending on a disk."""
    rng = np.random.default_rng(seed)
    origin = rng.uniform(-3, 3, 2)
    rel = rng.uniform(-6, 6, (int(rng.integers(1, 60)), 2))
    rel[0] = (-2.0, 0.0)  # angle +π
    rel[-1] = (-3.0, -0.0)  # angle -π
    centers = rng.uniform(-8, 8, (int(rng.integers(1, 80)), 2))
    reach = rng.uniform(0.1, 1.5, centers.shape[0])
    centers[0] = origin + np.array([0.05, 0.0])  # contains the origin
    centers[-1] = origin + rel[1] + np.array([0.0, reach[-1]])  # touched at a segment's end
    k_idx, e_idx = fan_pairs(origin, rel, centers, reach)
    got = set(zip(k_idx.tolist(), e_idx.tolist(), strict=True))
    assert len(got) == k_idx.size  # no pair twice
    for k in range(centers.shape[0]):
        for e in range(rel.shape[0]):
            if _segment_meets_disk(origin, rel[e], centers[k], reach[k]):
                assert (k, e) in got, (k, e)


@pytest.mark.parametrize("seed", range(4))
def test_near_pairs_equal_the_table(monkeypatch, seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = rng.uniform(-10, 10, (int(rng.integers(1, 300)), 2))
    centers = rng.uniform(-10, 10, (int(rng.integers(1, 100)), 2))
    points[0] = centers[0]
    reach = rng.uniform(0.1, 2.0, centers.shape[0])
    want = near_pairs(points, centers, reach)  # whole table at this size or not, then forced
    monkeypatch.setattr(lazy_module, "NEAR_TABLE_MAX", 0)
    strip = near_pairs(points, centers, reach)
    monkeypatch.setattr(lazy_module, "NEAR_TABLE_MAX", 10**12)
    table = near_pairs(points, centers, reach)
    assert np.array_equal(table[0], strip[0])  # grouped by point, ascending
    as_set = {tuple(p) for p in np.column_stack(table).tolist()}
    assert as_set == {tuple(p) for p in np.column_stack(strip).tolist()}
    assert as_set == {tuple(p) for p in np.column_stack(want).tolist()}
