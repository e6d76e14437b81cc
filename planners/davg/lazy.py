"""The visibility graph with out-edges tested only for the nodes the search expands.

:func:`planners.davg.visibility.build_graph` clips every candidate pair against every polygon,
``O(pairs · K)``: cubic in the obstacle count once most obstacles are active. A* expands only a
small share of the nodes, so :func:`build_lazy_graph` builds the same nodes and candidate pairs
(covered vertices dropped, tangent pruning) and runs the same visibility test on node j's pairs
when the search first asks for j's out-edges. Each pair is tested with its ends in the eager
builder's order (lower index first) by the same element-wise code, so an edge exists here exactly
when it exists there, with the same length and heading, and edge keys ``tail · N + head`` sort as
the eager graph's edge indices: the search pops the same states and returns the same path.
"""

from __future__ import annotations

import math

import numpy as np

from planners.davg.visibility import _segments_cross, choose_exit
from planners.geometry import Polygons

#: What :meth:`LazyVisibilityGraph.out_edges` returns: edge keys, heads, lengths, headings.
OutEdges = tuple[list[int], list[int], list[float], list[float]]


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
            dx = points[:, :1] - polys.centers[:, 0]  # (N, K)
            dy = points[:, 1:] - polys.centers[:, 1]
            near = dx * dx + dy * dy <= reach * reach
            p_idx, k_idx = np.nonzero(near)  # sorted by node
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
        self._prune = bool(prune and k_count)
        vertex = nodes[2:] - 2  # original flat vertex index of each kept vertex node
        self._poly = np.concatenate([[0, 0], vertex // n])  # owner polygon (S, G: unused)
        self._side = np.concatenate([[0, 0], vertex % n])  # side j (vertex j: sides j−1, j)
        self._prev = (self._side - 1) % n
        # b of the two sides at each vertex node, for the tangency test (S, G: unused).
        self._sup_side = support[self._side, self._poly]
        self._sup_prev = support[self._prev, self._poly]
        self._prunable = prunable
        if self._prune:
            span = points.max(axis=0) - points.min(axis=0)
            self._margin = 1e-10 * math.hypot(span[0], span[1]) + 1e-12  # as the eager builder
        self._extra: dict[int, list[int]] = {}
        for t, h in extra:  # exit/entry edges: exempt from the visibility test
            self._extra.setdefault(t, []).append(h)
        self._cache: dict[int, OutEdges] = {}

    def _tangent_from(self, j: int) -> np.ndarray:
        """(N,) bool: the pair {j, p} passes the tangency test at both ends."""
        proj, support, margin = self._proj, self._support, self._margin
        n_nodes = proj.shape[1]
        ok = np.ones(n_nodes, dtype=bool)
        poly, side, prev = self._poly, self._side, self._prev
        # At every vertex p, the line p–j: j's distances from the two sides at p.
        at_j = proj[:, j]
        cur_p = at_j[side] - self._sup_side
        prv_p = at_j[prev] - self._sup_prev
        split = np.minimum(prv_p, cur_p) > margin
        split |= np.maximum(prv_p, cur_p) < -margin
        split &= self._prunable
        split[:2] = False
        ok &= ~split
        if j >= 2 and self._prunable[j]:  # at j, the line j–p: p's distances from j's sides
            k, s, r = poly[j], side[j], prev[j]
            cur = proj[s] - support[s, k]
            prv = proj[r] - support[r, k]
            split = np.minimum(prv, cur) > margin
            split |= np.maximum(prv, cur) < -margin
            ok &= ~split
        return ok

    def out_edges(self, j: int) -> OutEdges:
        """Node j's out-edges sorted by head: keys ``j · N + head``, heads, lengths, headings."""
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
        if heads.size:
            lo, hi = np.minimum(heads, j), np.maximum(heads, j)  # the eager builder's (a, b)
            d = points[hi] - points[lo]
            far = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]) > tol
            if not far.all():
                heads, lo, hi, d = heads[far], lo[far], hi[far], d[far]
            if self._support.shape[1] and heads.size:
                normals = self._normals
                den = normals[:, :1] * d[:, 0] + normals[:, 1:] * d[:, 1]  # (n, E)
                proj = self._proj
                heads = heads[~_segments_cross(proj[:, lo], proj[:, hi], den, self._support, tol)]
        extra = self._extra.get(j)
        if extra:
            heads = np.union1d(heads, np.array(extra, dtype=heads.dtype))
        d = points[heads] - points[j]
        found = self._cache[j] = (
            (heads + j * n_nodes).tolist(),
            heads.tolist(),
            np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]).tolist(),
            np.arctan2(d[:, 1], d[:, 0]).tolist(),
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
