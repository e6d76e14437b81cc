"""The visibility graph with out-edges tested only for the nodes the search expands.

:func:`planners.davg.visibility.build_graph` clips every candidate pair against every polygon,
``O(pairs · K)``: cubic in the obstacle count once most obstacles are active. A* expands only a
small share of the nodes, so :func:`build_lazy_graph` builds the same nodes and candidate pairs
(covered vertices dropped, tangent pruning) and runs the same visibility test on node j's pairs
when the search first asks for j's out-edges. Each pair is tested with its ends in the eager
builder's order (lower index first) by the same element-wise code, so an edge exists here exactly
when it exists there, with the same length and heading, and edge keys ``tail · N + head`` sort as
the eager graph's edge indices: the search pops the same states and returns the same path.

Two broad phases keep the work near-linear in the bodies (``tests/planners/test_davg_scaling.py``
forces each on and checks the eager graph bit for bit): covered vertices are tested only on the
(node, polygon) pairs in each node's x-strip (:func:`near_pairs`), and a large fan of candidate
edges from the expanded node is clipped only against the polygons whose bounding disk lies in the
edge's direction window and within its length (:func:`fan_pairs`). Both pass the same pairs'
values to the same element-wise tests, so only the count of pairs tested changes.
"""

from __future__ import annotations

import math

import numpy as np

from planners.davg.visibility import choose_exit
from planners.geometry import Polygons

#: What :meth:`LazyVisibilityGraph.out_edges` returns: edge keys, heads, lengths, headings.
OutEdges = tuple[list[int], list[int], list[float], list[float]]

#: A node's fan of (polygons × candidate heads) at least this large gets the angular broad phase
#: of :func:`fan_pairs`; smaller ones are cheaper tested whole.
FAN_MIN_PAIRS = 5000
#: Up to this many (node, polygon) pairs the covered-vertex test compares the whole table.
NEAR_TABLE_MAX = 4096


class LazyVisibilityGraph:
    """``points`` (N, 2), ``start_inside``/``goal_inside``, and :meth:`out_edges` on demand.

    Built without any (N × N) or (K × n × N) table: covered vertices are found on the
    (polygon, node) pairs within the polygon's circumradius (plus margins), the only pairs where
    the penetration depth can be <= tol; the tangency test of node j's pairs reads the two side
    distances at each end from ``normals · p − b``, the same values the eager table holds.
    """

    def __init__(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        start_dir: np.ndarray,
        goal_dir: np.ndarray,
        polys: Polygons,
        tol: float,
        prune: bool,
    ) -> None:
        k_count, n = polys.count, polys.n_sides
        verts = polys.vertices.reshape(-1, 2)
        points = np.concatenate([start[None], goal[None], verts])
        n_all = points.shape[0]
        normals = polys.normals
        proj = normals @ points.T  # (n, N)
        support = normals @ polys.centers.T + polys.apothems[None, :]  # (n, K)
        depth_lo = np.full(n_all, np.inf)  # min over other polygons of the penetration depth
        inside_s = np.zeros(k_count, dtype=bool)  # polygons containing S (depth < -tol)
        inside_g = np.zeros(k_count, dtype=bool)
        if k_count:
            # depth <= tol needs |p − c| <= R + tol / cos(π/n); the cut-off adds margins on top.
            reach = polys.apothems / math.cos(math.pi / n) + 4.0 * tol + 1e-9
            p_idx, k_idx = near_pairs(points, polys.centers, reach)  # grouped by node
            other = p_idx < 2
            other |= (p_idx - 2) // n != k_idx  # ignore a vertex's own polygon
            k_idx, p_idx = k_idx[other], p_idx[other]
            if p_idx.size:
                depth = (proj[:, p_idx] - support[:, k_idx]).max(axis=0)  # the eager H's max
                first = np.flatnonzero(np.diff(p_idx, prepend=-1))  # each node's first pair
                depth_lo[p_idx[first]] = np.minimum.reduceat(depth, first)
            else:
                depth = np.zeros(0)
            for node, inside in ((0, inside_s), (1, inside_g)):
                at = p_idx == node
                inside[k_idx[at][depth[at] < -tol]] = True
        covered_all = depth_lo < -tol
        touching = depth_lo <= tol
        start_in, goal_in = bool(covered_all[0]), bool(covered_all[1])
        prunable = ~touching
        prunable[:2] = False
        extra: list[tuple[int, int]] = []
        if start_in or goal_in:
            owner = np.repeat(np.arange(k_count), n)
            for node, direction, inside, flag in (
                (0, start_dir, inside_s, start_in),
                (1, goal_dir, inside_g, goal_in),
            ):
                if not flag:
                    continue
                choice = choose_exit(points[node], direction, verts, inside[owner], covered_all[2:])
                if choice is not None:
                    prunable[2 + choice] = False
                    extra.append((0, 2 + choice) if node == 0 else (2 + choice, 1))
        keep = ~covered_all
        keep[:2] = True
        nodes = np.flatnonzero(keep)
        if nodes.size < n_all:  # covered vertices are on no edge: drop them
            renumber = np.cumsum(keep) - 1
            extra = [(int(renumber[t]), int(renumber[h])) for t, h in extra]
            points, proj, prunable = points[nodes], proj[:, nodes], prunable[nodes]
        self.points = points
        self.start_inside, self.goal_inside = start_in, goal_in
        self._proj, self._normals, self._support, self._tol = proj, normals, support, tol
        self._proj_t = np.ascontiguousarray(proj.T)  # (N, n): node j's projections in a row
        n_nodes = points.shape[0]
        # The tangency test's signed distances (rows: j from p's two sides, p from j's two
        # sides), filled per call; even rows pair with odd ones.
        self._dist = np.empty((4, n_nodes))
        self._dist_at_p = self._dist[:2].reshape(-1)
        self._dist_cur, self._dist_prv = self._dist[0::2], self._dist[1::2]
        self._n0, self._n1 = normals[:, :1].copy(), normals[:, 1:].copy()
        self._limit = support - tol  # (n, K): the tol-shrunk half-planes of the clipping
        self._limit3 = self._limit[:, :, None]
        self._prune = bool(prune and k_count)
        vertex = nodes[2:] - 2  # original flat vertex index of each kept vertex node
        self._poly = np.concatenate([[0, 0], vertex // n])  # owner polygon (S, G: unused)
        self._side = np.concatenate([[0, 0], vertex % n])  # side j (vertex j: sides j−1, j)
        self._prev = (self._side - 1) % n
        # b of the two sides at each vertex node, for the tangency test (S, G: unused).
        self._sup_side = support[self._side, self._poly]
        self._sup_prev = support[self._prev, self._poly]
        self._prunable = prunable
        self._prunable_vertex = prunable.copy()  # S and G are never split
        self._prunable_vertex[:2] = False
        self._sides = np.concatenate([self._side, self._prev])
        self._sup_sides = np.concatenate([self._sup_side, self._sup_prev])
        if self._prune:
            span = points.max(axis=0) - points.min(axis=0)
            self._margin = 1e-10 * math.hypot(span[0], span[1]) + 1e-12  # as the eager builder
        # Bounding disks of the polygons for the fan broad phase (fan_pairs): the circumradius
        # plus a margin far above the clipping's round-off (~1e-14 m on a field).
        self._centers = polys.centers
        self._reach = polys.apothems / math.cos(math.pi / n) * (1.0 + 1e-9) + 1e-7
        self._extra: dict[int, list[int]] = {}
        for t, h in extra:  # exit/entry edges: exempt from the visibility test
            self._extra.setdefault(t, []).append(h)
        self._cache: dict[int, OutEdges] = {}

    def _tangent_from(self, j: int) -> np.ndarray:
        """(N,) bool: the pair {j, p} passes the tangency test at both ends."""
        proj, margin, d = self._proj, self._margin, self._dist
        # At every vertex p, the line p–j: j's distances from the two sides at p (one gather:
        # rows side[p], then rows prev[p]).
        np.subtract(self._proj_t[j][self._sides], self._sup_sides, out=self._dist_at_p)
        if j >= 2 and self._prunable[j]:  # at j, the line j–p: p's distances from j's sides
            k, s, r = self._poly[j], self._side[j], self._prev[j]
            np.subtract(proj[s], self._support[s, k], out=d[2])
            np.subtract(proj[r], self._support[r, k], out=d[3])
            cur, prv = self._dist_cur, self._dist_prv  # both ends at once: (2, N)
        else:
            cur, prv = d[0], d[1]
        split = np.minimum(prv, cur) > margin
        split |= np.maximum(prv, cur) < -margin
        if split.ndim == 1:
            split &= self._prunable_vertex
            return ~split
        at_p = split[0]
        at_p &= self._prunable_vertex
        at_p |= split[1]
        return ~at_p

    def _fan_cross(
        self,
        j: int,
        heads: np.ndarray,
        den: np.ndarray,
        pairs: tuple[np.ndarray, np.ndarray] | None,
    ) -> np.ndarray | None:
        """(E,) bool: the segment j–heads[e] crosses no polygon's interior (None: none
        crosses); ``den`` (n, E) is ``normals · (points[hi] − points[lo])`` for the ends in
        index order.

        :func:`planners.davg.visibility._segments_cross` on ``proj[:, lo]``, ``proj[:, hi]``
        with the same values and comparisons, so the same result bit for bit, in fewer array
        passes: ``min(proj_a, proj_b)`` is symmetric in the ends, so one gather serves it; the
        lower end is gathered only for the pairs that are clipped; exact-zero denominators
        (rare) are masked only when present; the half-planes that do not bound ``t_exit``
        (``t_enter``) are dropped by one ``where`` (a -0.0 there compares as 0.0).
        """
        proj, limit = self._proj, self._limit
        low = np.minimum(proj[:, heads], self._proj_t[j, :, None])  # (n, E)
        if pairs is None:
            maybe = (low[:, None, :] < self._limit3).all(axis=0)  # (K, E)
            k_idx, e_idx = np.nonzero(maybe)
        else:
            k_idx, e_idx = pairs
            maybe = (low[:, e_idx] < limit[:, k_idx]).all(axis=0)
            k_idx, e_idx = k_idx[maybe], e_idx[maybe]
        if k_idx.size == 0:
            return None
        num = limit[:, k_idx] - proj[:, np.minimum(heads[e_idx], j)]  # (n, M)
        den = den[:, e_idx]
        zero = den == 0.0
        has_zero = bool(zero.any())
        ratio = num / (np.where(zero, 1.0, den) if has_zero else den)
        t_exit = np.minimum.reduce(np.where(den > 0.0, ratio, np.inf), initial=1.0)
        t_enter = np.maximum.reduce(np.where(den < 0.0, ratio, -np.inf), initial=0.0)
        cross = t_enter < t_exit  # (M,)
        if has_zero:
            cross &= ~np.any(zero & (num <= 0.0), axis=0)
        if not cross.any():
            return None
        free = np.ones(heads.size, dtype=bool)
        free[e_idx[cross]] = False
        return free

    def out_edges(self, j: int) -> OutEdges:
        """Node j's out-edges sorted by head: keys ``j · N + head``, heads, lengths, headings.

        Each candidate pair is tested as the eager builder tests it: ends ``(lo, hi)`` in index
        order, direction ``points[hi] − points[lo]``, which is ``±(points[head] − points[j])``
        exactly (float negation is exact), so one difference serves the test and the output.
        """
        found = self._cache.get(j)
        if found is not None:
            return found
        points, tol = self.points, self._tol
        n_nodes = points.shape[0]
        if j == 1 or (j == 0 and self.start_inside):  # none out of G; S inside: its exit only
            heads = np.zeros(0, dtype=np.intp)
        else:
            mask = self._tangent_from(j) if self._prune else np.ones(n_nodes, dtype=bool)
            mask[j] = False
            mask[0] = False  # no edges into S
            if self.goal_inside:
                mask[1] = False  # G inside: its entry only
            heads = np.flatnonzero(mask)
        rel = points[heads] - points[j]
        rx, ry = rel[:, 0], rel[:, 1]
        length = np.sqrt(rx * rx + ry * ry)
        if heads.size:
            far = length > tol
            if not far.all():
                heads, rel, length = heads[far], rel[far], length[far]
                rx, ry = rel[:, 0], rel[:, 1]
            k_count = self._support.shape[1]
            if k_count and heads.size:
                # normals · (points[hi] − points[lo]) of the eager builder's (lo, hi) order:
                # heads are sorted, so those below j (a prefix) have the sign of rel flipped,
                # which is exact in floating point.
                den = self._n0 * rx + self._n1 * ry  # (n, E)
                below = int(np.searchsorted(heads, j))
                if below:
                    # In place through one view: np.negative(v, out=v) on a strided column
                    # slice writes wrong entries (numpy 2.4).
                    flipped = den[:, :below]
                    flipped *= -1.0
                pairs = None
                if k_count * heads.size >= FAN_MIN_PAIRS:
                    pairs = fan_pairs(points[j], rel, self._centers, self._reach)
                free = self._fan_cross(j, heads, den, pairs)
                if free is not None:
                    heads, rel, length = heads[free], rel[free], length[free]
        extra = self._extra.get(j)
        if extra:
            heads = np.union1d(heads, np.array(extra, dtype=heads.dtype))
            rel = points[heads] - points[j]
            length = np.sqrt(rel[:, 0] * rel[:, 0] + rel[:, 1] * rel[:, 1])
        found = self._cache[j] = (
            (heads + j * n_nodes).tolist(),
            heads.tolist(),
            length.tolist(),
            np.arctan2(rel[:, 1], rel[:, 0]).tolist(),
        )
        return found


def build_lazy_graph(
    start: np.ndarray,
    goal: np.ndarray,
    start_dir: np.ndarray,
    goal_dir: np.ndarray,
    polys: Polygons,
    tol: float,
    prune: bool,
) -> LazyVisibilityGraph:
    """:func:`~planners.davg.visibility.build_graph`'s graph, out-edges tested on demand."""
    return LazyVisibilityGraph(start, goal, start_dir, goal_dir, polys, tol, prune)


def near_pairs(
    points: np.ndarray, centers: np.ndarray, reach: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(point, disk) index pairs with ``|p − c|² <= reach²``, grouped by point (ascending).

    The comparison is the (N × K) table's, element for element; many pairs are first narrowed
    to the disks whose centre lies in the point's x-strip of half-width ``max(reach)``, found by
    two searchsorted ends on the centres sorted by x, so the work grows with N plus the pairs
    in the strips rather than with N · K. Within a point, disks come in x order then (small
    inputs) index order: callers reduce each point's pairs with order-free operations.
    """
    n_points, n_disks = points.shape[0], centers.shape[0]
    if n_points * n_disks <= NEAR_TABLE_MAX:
        dx = points[:, :1] - centers[:, 0]  # (N, K)
        dy = points[:, 1:] - centers[:, 1]
        p_all, k_all = np.nonzero(dx * dx + dy * dy <= reach * reach)
        return p_all, k_all
    order = np.argsort(centers[:, 0], kind="stable")
    sorted_x = centers[order, 0]
    width = float(reach.max()) * (1.0 + 1e-9) + 1e-9
    first = np.searchsorted(sorted_x, points[:, 0] - width, side="left")
    count = np.searchsorted(sorted_x, points[:, 0] + width, side="right") - first
    p_idx = np.repeat(np.arange(n_points), count)
    k_idx = order[np.arange(p_idx.size) + np.repeat(first - (np.cumsum(count) - count), count)]
    dx = points[p_idx, 0] - centers[k_idx, 0]
    dy = points[p_idx, 1] - centers[k_idx, 1]
    keep = dx * dx + dy * dy <= reach[k_idx] * reach[k_idx]
    return p_idx[keep], k_idx[keep]


def fan_pairs(
    origin: np.ndarray, rel: np.ndarray, centers: np.ndarray, reach: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(polygon, segment) pairs where segment ``origin → origin + rel[e]`` may meet the disk.

    :param origin: (2,) the fan's common end (the expanded node).
    :param rel: (E, 2) the other ends minus ``origin``, none zero.
    :param centers: (K, 2) disk centres; ``reach`` (K,) their radii (the polygons' circumradii
        with a margin).

    A superset of the pairs where the segment meets the disk, found without the (K × E) table:
    seen from ``origin``, disk k at distance d > ρ covers the directions within
    ``asin(ρ / d)`` of its centre's, so with the segments sorted by direction its candidates are
    one run of that order (two searchsorted ends on the order repeated past 2π), kept where the
    segment is at least ``d − ρ`` long; a disk containing ``origin`` takes every segment. The
    runs are padded by 1e-9 rad, so round-off cannot drop a pair.
    """
    n_seg = rel.shape[0]
    angle = np.arctan2(rel[:, 1], rel[:, 0])
    order = np.argsort(angle, kind="stable")
    ring = angle[order]
    ring = np.concatenate([ring, ring + 2.0 * math.pi])
    cx = centers[:, 0] - origin[0]
    cy = centers[:, 1] - origin[1]
    dist = np.sqrt(cx * cx + cy * cy)
    inside = dist <= reach
    half = np.arcsin(np.minimum(reach / np.where(inside, 1.0, dist), 1.0)) + 1e-9
    lo = np.arctan2(cy, cx) - half
    lo = np.where(lo <= -math.pi, lo + 2.0 * math.pi, lo)  # now in (-π, π)
    first = np.searchsorted(ring, lo, side="left")
    count = np.searchsorted(ring, lo + 2.0 * half, side="right") - first
    count = np.minimum(count, n_seg)
    first[inside] = 0
    count[inside] = n_seg
    total = int(count.sum())
    k_idx = np.repeat(np.arange(centers.shape[0]), count)
    base = np.repeat(first - (np.cumsum(count) - count), count)
    e_idx = order[(np.arange(total) + base) % n_seg]
    length2 = rel[:, 0] * rel[:, 0] + rel[:, 1] * rel[:, 1]
    near = np.maximum(dist - reach, 0.0)[k_idx]
    keep = length2[e_idx] >= near * near * (1.0 - 1e-9)
    return k_idx[keep], e_idx[keep]
