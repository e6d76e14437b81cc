"""Visibility graph of DAVG (paper Algorithm 1) with tangent pruning and exits from obstacles.

Nodes are S (index 0), G (index 1) and the polygon vertices not covered by another polygon, in
the order ``n·k + j`` (vertex j of polygon k). Candidate pairs are formed all at once with numpy
(a node-pair mask), pruned by the tangency test, then checked for visibility in one broadcast
(the Cyrus–Beck clipping of ``geometry.segments_cross``). For many bodies the planner uses the
same graph tested node by node as the search expands it (:mod:`planners.davg.lazy`).

**Tangent pruning is exact, also with turn cost.** Call an edge u–v *tangent at* a polygon vertex v
when both neighbours of v on its polygon lie on one side of (or on) the line uv. If it is not, the
line passes through the polygon's corner cone at v; since u–v itself is visible, it is the
continuation beyond v that enters the polygon, so a path using u→v must turn at v, by some Δ, to an
outgoing direction outside the cone. Rotating from the incoming direction to the outgoing one the
short way leaves the cone through one of its sides, and the cone (angle < π) lies entirely on the
far side of the incoming line from the outgoing segment. Hence for points a on u–v and b on v–w
close to v, the triangle a, v, b is obstacle-free (v is not within ``tol`` of any other polygon,
else we do not prune there), and replacing a→v→b by a→b is strictly shorter while its two turns,
both of the same sign, add up to exactly Δ. So the path is strictly improvable and no optimal path
uses the edge (the same cut removes corners at free points, so the graph optimum is the optimum
over all polygonal paths and a strictly improvable graph path is not optimal). Reversal gives the
same for the outgoing edge. The argument needs the obstacle to be
on the far side of the path locally, which fails at the exit vertex of a start inside a polygon (the
exit segment comes from the interior), so edges at exit/entry vertices are never pruned. Polygon
sides are tangent at both ends and are always kept.

**Start or goal inside an obstacle** (Fig. 5, Algorithm 1 lines 17–27): the start gets exactly
one edge, to the closest vertex of the polygon(s) containing it that lies in the heading direction
(``(v − S) · h > 1e-12`` m), the goal exactly one edge from the closest vertex lying in the coming
direction (``(v − G) · c > 1e-12`` m, with ``c`` opposite the goal heading when given, otherwise
pointing from G to S). Covered vertices are not candidates; if no candidate lies in the direction,
the closest uncovered vertex of the containing polygon(s) is used. Distance ties within 1e-9 m go
to the vertex furthest along the direction, then to the lowest index. If no vertex is usable at all
the point has no edge (the planner then reports ``"unreachable"``). The exit segment is exempt from
the interior test.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.geometry import Polygons

EXIT_TIE = 1e-9  # m: exit/entry candidates this close in distance count as equally close


@dataclass(frozen=True)
class VisibilityGraph:
    """Directed visibility graph: ``points`` (N, 2); edge e goes ``tail[e] → head[e]``.

    Edges are sorted by tail (then head).

    ``lengths`` [m] and ``headings`` [rad, (-π, π]] of the edges are computed once while building.
    """

    points: np.ndarray
    tail: np.ndarray
    head: np.ndarray
    lengths: np.ndarray
    headings: np.ndarray
    start_inside: bool
    goal_inside: bool


def choose_exit(
    point: np.ndarray,
    direction: np.ndarray,
    vertices: np.ndarray,
    owner_inside: np.ndarray,
    covered: np.ndarray,
) -> int | None:
    """Flat vertex index of the exit (or entry) vertex for a point inside polygons, or None.

    :param point: (2,) the covered start or goal.
    :param direction: (2,) heading direction (start) or coming direction (goal).
    :param vertices: (V, 2) all vertices, flat.
    :param owner_inside: (V,) True where the vertex's polygon contains ``point``.
    :param covered: (V,) True where the vertex is inside some polygon.
    """
    rel = vertices - point
    dist = np.hypot(rel[:, 0], rel[:, 1])
    along = rel @ direction
    usable = owner_inside & ~covered
    ahead = usable & (along > 1e-12)  # margin: exactly-perpendicular vertices are not ahead
    for mask in (ahead, usable):
        if mask.any():
            idx = np.flatnonzero(mask)
            # Ties (e.g. a start at the centre: all vertices equidistant) go to the vertex most
            # along the direction, then the lowest index; the 1e-9 m / 1e-12 margins make this
            # independent of round-off.
            near = idx[dist[idx] <= dist[idx].min() + EXIT_TIE]
            best = near[along[near] >= along[near].max() - 1e-12]
            return int(best[0])
    return None


@dataclass(frozen=True)
class _Candidates:
    """Nodes and candidate pairs before the visibility test (shared by both graph builders)."""

    points: np.ndarray  # (N, 2)
    proj: np.ndarray  # (n, N) normals · points
    normals: np.ndarray  # (n, 2)
    support: np.ndarray  # (n, K) half-plane offsets
    ok: np.ndarray  # (N, N) upper-triangular mask of the pairs left to test
    extra: list[tuple[int, int]]  # exit/entry edges (tail, head), exempt from the test
    start_in: bool
    goal_in: bool


def _candidates(
    start: np.ndarray,
    goal: np.ndarray,
    start_dir: np.ndarray,
    goal_dir: np.ndarray,
    polys: Polygons,
    tol: float,
    prune: bool,
) -> _Candidates:
    """The graph's nodes and its candidate node pairs (covered vertices dropped, pairs pruned).

    Everything is a few whole-array operations on the (K × n × N) table of half-plane values
    ``H[k, j, p] = normals[j] · p − b[k, j]``: its max over j is the penetration depth (covered
    nodes), and, since vertex j of polygon k lies on the lines of edges j−1 and j, ``H[k, j−1, p]``
    and ``H[k, j, p]`` are the signed distances of p from the two polygon sides at that vertex, so
    the tangency test of every node pair is read from the same table (see :func:`_tangent`).
    Covered vertices are dropped from the returned ``points`` (S and G stay at 0 and 1).
    """
    k_count, n = polys.count, polys.n_sides
    verts = polys.vertices.reshape(-1, 2)
    points = np.concatenate([start[None], goal[None], verts])
    n_nodes = points.shape[0]
    normals = polys.normals
    # Layouts keep the long node/segment axis last: numpy reduces over a short *last* axis row
    # by row and broadcasts badly along it, ~10x slower than elementwise passes over long rows.
    proj = normals @ points.T  # (n, N)
    support = normals @ polys.centers.T + polys.apothems[None, :]  # (n, K)
    half = proj[None, :, :] - support.T[:, :, None]  # (K, n, N): H above
    depth = half.max(axis=1)  # (K, N) penetration depth
    if k_count:
        depth[_own(k_count, n)] = np.inf  # ignore a vertex's own polygon
        covered_all = (depth < -tol).any(axis=0)
        touching = (depth <= tol).any(axis=0)
    else:
        covered_all = np.zeros(n_nodes, dtype=bool)
        touching = covered_all
    start_in, goal_in = bool(covered_all[0]), bool(covered_all[1])
    prunable = ~touching
    prunable[:2] = False
    extra: list[tuple[int, int]] = []
    if start_in or goal_in:
        owner = np.repeat(np.arange(k_count), n)
        for node, direction, inside in ((0, start_dir, start_in), (1, goal_dir, goal_in)):
            if not inside:
                continue
            owner_inside = (depth[:, node] < -tol)[owner]
            choice = choose_exit(points[node], direction, verts, owner_inside, covered_all[2:])
            if choice is not None:
                prunable[2 + choice] = False
                extra.append((0, 2 + choice) if node == 0 else (2 + choice, 1))
    if covered_all[2:].any():
        # Covered vertices are on no edge: drop them (S and G stay nodes 0 and 1).
        keep = ~covered_all
        keep[:2] = True
        nodes = np.flatnonzero(keep)
        renumber = np.cumsum(keep) - 1
        extra = [(int(renumber[t]), int(renumber[h])) for t, h in extra]
        points, proj, prunable = points[nodes], proj[:, nodes], prunable[nodes]
        half = half[:, :, nodes]
        kept_vertices: np.ndarray | None = nodes[2:] - 2
    else:
        kept_vertices = None
    n_nodes = points.shape[0]
    ok = _upper(n_nodes).copy()
    if start_in:
        ok[0] = False
    if goal_in:
        ok[1] = False
        ok[:, 1] = False
    if prune and k_count:
        # One margin for all pairs: 1e-10 of the scene's diameter bounds the per-pair relative
        # margin 1e-10·|p − v| from above, so this prunes no more than the per-pair rule.
        span = points.max(axis=0) - points.min(axis=0)
        margin = 1e-10 * math.hypot(span[0], span[1]) + 1e-12
        tangent = _tangent(half, margin)  # (V, N)
        if kept_vertices is not None:
            tangent = tangent[kept_vertices]
        tangent |= ~prunable[2:, None]
        ok[2:, :] &= tangent
        ok[:, 2:] &= tangent.T
    return _Candidates(points, proj, normals, support, ok, extra, start_in, goal_in)


def build_graph(
    start: np.ndarray,
    goal: np.ndarray,
    start_dir: np.ndarray,
    goal_dir: np.ndarray,
    polys: Polygons,
    tol: float,
    prune: bool,
) -> VisibilityGraph:
    """Build the directed visibility graph (no edges into S or out of G), every edge at once.

    :param start_dir: unit heading direction at S (for the exit rule).
    :param goal_dir: unit coming direction at G (for the entry rule).

    The planner uses :func:`build_lazy_graph`: the same graph, each node's out-edges tested for
    visibility only when the search first expands that node.
    """
    c = _candidates(start, goal, start_dir, goal_dir, polys, tol, prune)
    points, proj, ok, extra = c.points, c.proj, c.ok, c.extra
    normals, support, n_nodes = c.normals, c.support, c.points.shape[0]
    k_count = support.shape[1]
    start_in, goal_in = c.start_in, c.goal_in
    a, b = np.nonzero(ok)  # row-major: a < b, the same order as triu_indices
    d = points[b] - points[a]
    length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])  # np.hypot is ~5x slower
    far = length > tol
    if not far.all():
        a, b, d = a[far], b[far], d[far]
    if k_count and a.size:
        den = normals[:, :1] * d[:, 0] + normals[:, 1:] * d[:, 1]  # (n, E)
        visible = ~_segments_cross(proj[:, a], proj[:, b], den, support, tol)
        a, b = a[visible], b[visible]
    # Undirected pairs become two directed edges, except none into S and none out of G; reading
    # them back from a matrix sorts them by tail, which the search's out-edge lists rely on.
    directed = np.zeros((n_nodes, n_nodes), dtype=bool)
    directed[a, b] = True
    directed[b, a] = True
    for t, h in extra:
        directed[t, h] = True
    directed[:, 0] = False
    directed[1, :] = False
    tail, head = np.nonzero(directed)
    d = points[head] - points[tail]
    return VisibilityGraph(
        points,
        tail,
        head,
        np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]),
        np.arctan2(d[:, 1], d[:, 0]),
        start_in,
        goal_in,
    )


_OWN: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _own(k_count: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Cached index of (own polygon, vertex node) in the (K, N) depth table."""
    index = _OWN.get((k_count, n))
    if index is None:
        rows = np.arange(2, 2 + k_count * n)
        index = ((rows - 2) // n, rows)
        if len(_OWN) < 1024:
            _OWN[(k_count, n)] = index
    return index


_UPPER: dict[int, np.ndarray] = {}


def _upper(size: int) -> np.ndarray:
    """Cached strict upper-triangle mask (size × size); read-only."""
    mask = _UPPER.get(size)
    if mask is None:
        mask = np.triu(np.ones((size, size), dtype=bool), 1)
        mask.flags.writeable = False
        if size <= 256 and len(_UPPER) < 256:  # at most 256 masks of <= 64 KiB
            _UPPER[size] = mask
    return mask


def _segments_cross(
    proj_a: np.ndarray,
    proj_b: np.ndarray,
    den: np.ndarray,
    support: np.ndarray,
    tol: float,
    pairs: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(E,) bool: segment e crosses the interior of some polygon (Cyrus–Beck, as in geometry).

    :param proj_a: (n, E) ``normals · a[e]``; ``proj_b`` likewise for the other end.
    :param den: (n, E) ``normals · (b[e] − a[e])``.
    :param support: (n, K) half-plane offsets b.
    :param pairs: ``(k_idx, e_idx)``, the only (polygon, segment) pairs that can cross (a
        superset of the crossing pairs, e.g. :func:`planners.davg.lazy.fan_pairs`); None: all.

    First a cheap exact filter: a segment with both ends outside one (tol-shrunk) half-plane of
    polygon k cannot cross it — Cyrus–Beck then gives an empty interval (num ≤ 0 at t = 0 and 1) —
    so only the (polygon, segment) pairs overlapping on every normal are clipped. The clipping is
    that of :func:`planners.geometry.segments_cross` (same ratios, masks and comparisons) on those
    pairs, laid out (n, M) so every reduction runs over the first axis. Each pair's result is
    element-wise, so it does not depend on which other pairs are tested with it.
    """
    limit = support - tol  # (n, K)
    low = np.minimum(proj_a, proj_b)  # (n, E)
    if pairs is None:
        maybe = (low[:, None, :] < limit[:, :, None]).all(axis=0)  # (K, E)
        k_idx, e_idx = np.nonzero(maybe)
    else:
        k_idx, e_idx = pairs
        maybe = (low[:, e_idx] < limit[:, k_idx]).all(axis=0)
        k_idx, e_idx = k_idx[maybe], e_idx[maybe]
    crosses = np.zeros(proj_a.shape[1], dtype=bool)
    if k_idx.size == 0:
        return crosses
    num = limit[:, k_idx] - proj_a[:, e_idx]  # (n, M)
    den = den[:, e_idx]
    zero = den == 0.0
    ratio = num / np.where(zero, 1.0, den)
    # +inf removes a half-plane from the min (t_exit) / max (t_enter) it does not bound.
    t_exit = np.minimum.reduce(ratio + np.where(den > 0.0, 0.0, np.inf), initial=1.0)
    t_enter = np.maximum.reduce(ratio - np.where(den < 0.0, 0.0, np.inf), initial=0.0)
    cross = t_enter < t_exit  # (M,)
    if zero.any():
        cross &= ~np.any(zero & (num <= 0.0), axis=0)
    crosses[e_idx[cross]] = True
    return crosses


def _tangent(half: np.ndarray, margin: float) -> np.ndarray:
    """(V, N) bool: the edge between vertex v and node p is tangent at v (not strictly split).

    :param half: (K, n, N) half-plane values ``H[k, j, p] = normals[j] · p − b[k, j]``; vertex j of
        polygon k sits on the lines of edges j−1 and j, so ``H[k, j−1, p]`` and ``H[k, j, p]`` are
        the signed distances of p from the two sides at v, i.e. ``−cross(p − v, prev − v) /
        |prev − v|`` and ``cross(p − v, next − v) / |next − v|``: the neighbours are strictly split
        by line pv exactly when both are clearly of one sign (p behind v, or inside the corner).
        Vertex index ``v = n·k + j``.
    :param margin: distances within ``margin`` [m] of a side count as on it (not split). The old
        rule compared the two cross products with 1e-10 · |d| · |e|, i.e. distances with
        1e-10 · |p − v|; ``H`` also carries the round-off of ``normals · v − b`` (~1e-15 m), so
        callers pass at least 1e-10 · (largest |p − v|) + 1e-12 m: only clearly split pairs are
        pruned, near-tangent ones kept.
    """
    prv = np.concatenate([half[:, -1:], half[:, :-1]], axis=1)  # H[k, j - 1]
    split = np.minimum(prv, half) > margin
    split |= np.maximum(prv, half) < -margin
    return ~split.reshape(-1, half.shape[2])


def unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])
