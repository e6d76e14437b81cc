"""The fast DAVG internals against their literal definitions (random, seeded, many cases).

- the Python and numpy active-region routines against the iterated ``polygons_touch_box`` loop on
  the vertex arrays (the original definition), for up to 40 obstacles;
- the (n, K, E) Cyrus–Beck clipping of the visibility graph against ``geometry.segments_cross``,
  including segments along polygon sides (zero denominators) and through vertices;
- the tangency table read from the half-plane values against the cross-product definition;
- the lazy A* on the augmented graph against a plain Dijkstra over all (edge, edge) transitions.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from planners.davg.active_region import _active_numpy, active_obstacles
from planners.davg.search import augmented_search
from planners.davg.visibility import _segments_cross, _tangent, build_graph, unit
from planners.geometry import polygons_touch_box, regular_polygons, segments_cross


def _reference_active(start, goal, polys, tol):
    delta = goal - start
    length = float(np.hypot(*delta))
    axis = delta / length
    perp = np.array([-axis[1], axis[0]])
    box = (0.0, length, 0.0, 0.0)
    active = polygons_touch_box(polys, start, axis, box, tol)
    while active.any():
        rel = polys.vertices[active].reshape(-1, 2) - start
        s, t = rel @ axis, rel @ perp
        box = (min(0.0, s.min()), max(length, s.max()), min(0.0, t.min()), max(0.0, t.max()))
        grown = polygons_touch_box(polys, start, axis, box, tol) | active
        if np.array_equal(grown, active):
            break
        active = grown
    return np.flatnonzero(active), box


@pytest.mark.parametrize("seed", range(4))
def test_active_region_matches_vertex_definition(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(250):
        k = int(rng.integers(0, 40))
        n = int(rng.choice([3, 4, 5, 10, 18]))
        circles = np.column_stack(
            [rng.uniform(-5, 5, k), rng.uniform(-4, 4, k), rng.uniform(0.0, 1.2, k)]
        )
        polys = regular_polygons(circles, n, float(rng.uniform(0, 0.3)), float(rng.uniform(-3, 3)))
        start, goal = rng.uniform(-6, 6, 2), rng.uniform(-6, 6, 2)
        want, want_box = _reference_active(start, goal, polys, 1e-9)
        for fn in (active_obstacles, _active_numpy):
            got, box = fn(start, goal, polys.centers, polys.apothems, polys.normals, 1e-9)
            assert got.tolist() == want.tolist(), fn.__name__
            np.testing.assert_allclose(box, want_box, rtol=0, atol=1e-12)


def test_visibility_clipping_matches_segments_cross() -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        k, n = int(rng.integers(1, 6)), int(rng.choice([3, 4, 6, 10]))
        circles = np.column_stack(
            [rng.uniform(-3, 3, k), rng.uniform(-3, 3, k), rng.uniform(0.2, 1.0, k)]
        )
        polys = regular_polygons(circles, n, phase=float(rng.choice([0.0, math.pi / 4, 0.3])))
        verts = polys.vertices.reshape(-1, 2)
        # Random segments, vertex-to-vertex chords (sides run along an edge: den == 0 or ~0) and
        # axis-aligned ones (exact zeros against the square's normals).
        pts = np.vstack([rng.uniform(-4, 4, (20, 2)), verts, [[-4, 0.5], [4, 0.5], [0.5, -4]]])
        i, j = np.triu_indices(pts.shape[0], 1)
        a, b = pts[i], pts[j]
        normals = polys.normals
        support = normals @ polys.centers.T + polys.apothems[None, :]
        got = _segments_cross(normals @ a.T, normals @ b.T, normals @ (b - a).T, support, 1e-9)
        want = segments_cross(a, b, polys).any(axis=1)
        assert np.array_equal(got, want)


def test_tangent_table_matches_cross_products() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        k, n = int(rng.integers(1, 5)), int(rng.choice([3, 4, 7, 10]))
        circles = np.column_stack(
            [rng.uniform(-3, 3, k), rng.uniform(-3, 3, k), rng.uniform(0.2, 1.0, k)]
        )
        polys = regular_polygons(circles, n, phase=float(rng.uniform(-1, 1)))
        verts = polys.vertices.reshape(-1, 2)
        points = np.vstack([rng.uniform(-4, 4, (30, 2)), verts])
        proj = polys.normals @ points.T
        support = polys.normals @ polys.centers.T + polys.apothems[None, :]
        half = proj[None, :, :] - support.T[:, :, None]
        dist = np.hypot(*(points[None, :, :] - verts[:, None, :]).transpose(2, 0, 1))
        got = _tangent(half, 1e-10 * dist.max() + 1e-12)  # (V, N)
        prev = np.roll(polys.vertices, 1, axis=1).reshape(-1, 2)
        nxt = np.roll(polys.vertices, -1, axis=1).reshape(-1, 2)
        for v in range(verts.shape[0]):
            d = points - verts[v]
            e1, e2 = prev[v] - verts[v], nxt[v] - verts[v]
            c1 = (d[:, 0] * e1[1] - d[:, 1] * e1[0]) / np.hypot(*e1)
            c2 = (d[:, 0] * e2[1] - d[:, 1] * e2[0]) / np.hypot(*e2)
            clear = np.minimum(abs(c1), abs(c2)) > 1e-6  # away from the margin: exact rule
            split = ((c1 > 0) & (c2 < 0)) | ((c1 < 0) & (c2 > 0))
            assert np.array_equal(got[v][clear], ~split[clear])


def _dijkstra(graph, theta, goal_heading, w):
    """All transitions, no heuristic, no laziness (the Algorithm 2 definition)."""

    def wrap(x):
        return abs(math.remainder(x, 2 * math.pi))

    tail, head = graph.tail.tolist(), graph.head.tolist()
    lengths, headings = graph.lengths.tolist(), graph.headings.tolist()
    dist = {e: lengths[e] + w * wrap(headings[e] - theta) for e in range(len(tail)) if tail[e] == 0}
    heap = [(c, e) for e, c in dist.items()]
    heapq.heapify(heap)
    best = math.inf
    while heap:
        c, e = heapq.heappop(heap)
        if c > dist[e]:
            continue
        if head[e] == 1:
            final = w * wrap(goal_heading - headings[e]) if goal_heading is not None else 0.0
            best = min(best, c + final)
            continue
        for f in range(len(tail)):
            if tail[f] == head[e]:
                c2 = c + lengths[f] + w * wrap(headings[f] - headings[e])
                if c2 < dist.get(f, math.inf):
                    dist[f] = c2
                    heapq.heappush(heap, (c2, f))
    return best


def test_lazy_astar_matches_dijkstra() -> None:
    rng = np.random.default_rng(11)
    for i in range(120):
        k = int(rng.integers(1, 6))
        circles = np.column_stack(
            [rng.uniform(-3, 3, k), rng.uniform(-2, 2, k), rng.uniform(0.2, 1.0, k)]
        )
        polys = regular_polygons(circles, int(rng.choice([4, 6, 10])))
        start, goal = np.array([-4.5, rng.uniform(-2, 2)]), np.array([4.5, rng.uniform(-2, 2)])
        theta = float(rng.uniform(-math.pi, math.pi))
        goal_heading = float(rng.uniform(-math.pi, math.pi)) if i % 2 else None
        w = float(rng.choice([0.0, 0.5, 3.0]))
        coming = unit(goal_heading + math.pi) if goal_heading is not None else unit(math.pi)
        graph = build_graph(start, goal, unit(theta), coming, polys, 1e-9, bool(i % 3))
        found = augmented_search(graph, theta, goal_heading, w)
        want = _dijkstra(graph, theta, goal_heading, w)
        if found is None:
            assert want == math.inf
        else:
            assert math.isclose(found[1], want, rel_tol=1e-12, abs_tol=1e-12)
