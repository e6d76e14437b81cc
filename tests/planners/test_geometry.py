"""Geometry primitives against direct constructions and dense-sampling brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.geometry import (
    penetration,
    points_inside,
    polygons_touch_box,
    regular_polygons,
    segments_cross,
    wrap_angle,
)


@pytest.mark.parametrize("n", [3, 4, 10, 18])
def test_polygon_circumscribes_inflated_circle(n: int) -> None:
    polys = regular_polygons(np.array([[1.0, -2.0, 0.5]]), n, inflation=0.25, phase=0.3)
    verts = polys.vertices[0]
    radii = np.hypot(*(verts - [1.0, -2.0]).T)
    np.testing.assert_allclose(radii, 0.75 / math.cos(math.pi / n))
    angles = np.arctan2(*(verts - [1.0, -2.0]).T[::-1])
    np.testing.assert_allclose(
        wrap_angle(angles - 0.3 - 2 * math.pi * np.arange(n) / n), 0.0, atol=1e-12
    )
    mid = 0.5 * (verts + np.roll(verts, -1, axis=0))
    np.testing.assert_allclose(np.hypot(*(mid - [1.0, -2.0]).T), 0.75)  # edges touch the circle
    # Vertices are on the boundary: zero depth, and not "inside".
    np.testing.assert_allclose(penetration(verts, polys)[:, 0], 0.0, atol=1e-12)
    assert not points_inside(verts, polys).any()


def test_points_inside_boundary_rule() -> None:
    polys = regular_polygons(np.array([[0.0, 0.0, 1.0]]), 4, phase=math.pi / 4)  # square [-1, 1]²
    pts = np.array([[0, 0], [0.999, 0], [1.0, 0.3], [1.0 - 1e-12, 0.0], [1.1, 0], [1, 1]])
    assert points_inside(pts, polys)[:, 0].tolist() == [True, True, False, False, False, False]


def test_segment_cross_cases() -> None:
    polys = regular_polygons(np.array([[0.0, 0.0, 1.0]]), 4, phase=math.pi / 4)  # square [-1, 1]²
    segs = {
        "through": ([-2, 0], [2, 0], True),
        "along_edge": ([-3, 1], [3, 1], False),
        "on_edge_part": ([-0.5, 1], [0.5, 1], False),
        "corner_touch": ([0, 2], [2, 0], False),
        "diagonal": ([-1, -1], [1, 1], True),
        "outside": ([2, -3], [2, 3], False),
        "ends_inside": ([0.2, 0.2], [0.3, 0.1], True),
        "enters": ([0.5, 0.0], [3.0, 0.0], True),
        "just_outside": ([-2, 1 + 1e-6], [2, 1 + 1e-6], False),
        "shallow_in": ([-2, 1 - 1e-6], [2, 1 - 1e-6], True),
        "edge_to_edge_vertex": ([1, 1], [1, -1], False),
    }
    a = np.array([v[0] for v in segs.values()], dtype=float)
    b = np.array([v[1] for v in segs.values()], dtype=float)
    got = segments_cross(a, b, polys)[:, 0]
    assert dict(zip(segs, got.tolist(), strict=True)) == {k: v[2] for k, v in segs.items()}


def test_segment_cross_matches_dense_sampling() -> None:
    rng = np.random.default_rng(3)
    circles = np.column_stack(
        [rng.uniform(-2, 2, 5), rng.uniform(-2, 2, 5), rng.uniform(0.2, 1, 5)]
    )
    polys = regular_polygons(circles, 7, phase=0.1)
    a = rng.uniform(-3, 3, (300, 2))
    b = rng.uniform(-3, 3, (300, 2))
    got = segments_cross(a, b, polys)
    s = np.linspace(0, 1, 2001)[:, None, None]
    pts = (a[None] + s * (b - a)[None]).reshape(-1, 2)
    depth = penetration(pts, polys).reshape(s.shape[0], a.shape[0], -1)
    deep = (depth < -1e-3).any(axis=0)  # clearly inside somewhere
    shallow = (depth < 0).any(axis=0)
    assert np.all(got[deep])
    assert not np.any(got & ~shallow)
    assert got.any() and (~got).any()


def test_polygons_touch_box() -> None:
    circles = np.array([[0.0, 2.0, 0.5], [5.0, 0.0, 0.5], [2.0, 0.4, 0.5], [2.0, -1.5, 0.5]])
    polys = regular_polygons(circles, 4, phase=math.pi / 4)  # squares of half-side 0.5
    axis = np.array([1.0, 0.0])
    seg = polygons_touch_box(polys, np.zeros(2), axis, (0.0, 4.0, 0.0, 0.0))
    assert seg.tolist() == [False, False, True, False]
    box = polygons_touch_box(polys, np.zeros(2), axis, (0.0, 4.0, -1.0, 1.0))
    assert box.tolist() == [False, False, True, True]  # the last one touches t = -1 exactly
    rot = polygons_touch_box(polys, np.zeros(2), np.array([0.0, 1.0]), (0.0, 3.0, -0.1, 0.1))
    assert rot.tolist() == [True, False, False, False]


def test_wrap_angle_range() -> None:
    a = np.array([-3 * math.pi, -math.pi, 0.0, math.pi, 3 * math.pi, 7.0, -7.0])
    w = wrap_angle(a)
    assert np.all((w > -math.pi) & (w <= math.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
