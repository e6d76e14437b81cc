"""Visibility graph of DAVG (paper Algorithm 1) with tangent pruning and exits from obstacles.

Nodes are S (index 0), G (index 1) and the polygon vertices not covered by another polygon (index
``2 + n·k + j`` for vertex j of polygon k). Candidate pairs are formed all at once with numpy,
pruned by the tangency test, then checked for visibility in one broadcast (``segments_cross``).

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

from planners.geometry import Polygons, penetration, segments_cross

EXIT_TIE = 1e-9  # m: exit/entry candidates this close in distance count as equally close


@dataclass(frozen=True)
class VisibilityGraph:
    """Directed visibility graph: ``points`` (N, 2); edge e goes ``tail[e] → head[e]``."""

    points: np.ndarray
    tail: np.ndarray
    head: np.ndarray
    start_inside: bool
    goal_inside: bool

    @property
    def lengths(self) -> np.ndarray:
        d = self.points[self.head] - self.points[self.tail]
        return np.hypot(d[:, 0], d[:, 1])

    @property
    def headings(self) -> np.ndarray:
        d = self.points[self.head] - self.points[self.tail]
        return np.arctan2(d[:, 1], d[:, 0])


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


def build_graph(
    start: np.ndarray,
    goal: np.ndarray,
    start_dir: np.ndarray,
    goal_dir: np.ndarray,
    polys: Polygons,
    tol: float,
    prune: bool,
) -> VisibilityGraph:
    """Build the directed visibility graph (no edges into S or out of G).

    :param start_dir: unit heading direction at S (for the exit rule).
    :param goal_dir: unit coming direction at G (for the entry rule).
    """
    k_count, n = polys.count, polys.n_sides
    verts = polys.vertices.reshape(-1, 2)
    points = np.vstack([start[None], goal[None], verts])
    n_nodes = points.shape[0]
    depth = penetration(points, polys)  # (N, K)
    owner = np.repeat(np.arange(k_count), n)
    if k_count:
        depth[2 + np.arange(verts.shape[0]), owner] = np.inf  # ignore a vertex's own polygon
        covered_all = np.any(depth < -tol, axis=1)
        touching = np.any(depth <= tol, axis=1)
    else:
        covered_all = np.zeros(n_nodes, dtype=bool)
        touching = covered_all
    start_in, goal_in = bool(covered_all[0]), bool(covered_all[1])
    allowed = ~covered_all
    prunable = ~touching
    prunable[:2] = False
    extra_t: list[int] = []
    extra_h: list[int] = []
    for node, direction, inside in ((0, start_dir, start_in), (1, goal_dir, goal_in)):
        if not inside:
            continue
        owner_inside = (depth[node] < -tol)[owner]
        choice = choose_exit(points[node], direction, verts, owner_inside, covered_all[2:])
        if choice is not None:
            prunable[2 + choice] = False
            extra_t.append(0 if node == 0 else 2 + choice)
            extra_h.append(2 + choice if node == 0 else 1)
    nodes = np.flatnonzero(allowed)
    i_idx, j_idx = np.triu_indices(nodes.size, 1)
    a, b = nodes[i_idx], nodes[j_idx]
    pa, pb = points[a], points[b]
    d = pb - pa
    keep = np.hypot(d[:, 0], d[:, 1]) > tol
    if prune and k_count:
        prev_pt = np.vstack([points[:2], np.roll(polys.vertices, 1, axis=1).reshape(-1, 2)])
        next_pt = np.vstack([points[:2], np.roll(polys.vertices, -1, axis=1).reshape(-1, 2)])
        keep &= _tangent(pa, d, prev_pt[a], next_pt[a]) | ~prunable[a]
        keep &= _tangent(pb, -d, prev_pt[b], next_pt[b]) | ~prunable[b]
    a, b = a[keep], b[keep]
    if k_count and a.size:
        visible = ~np.any(segments_cross(points[a], points[b], polys, tol), axis=1)
        a, b = a[visible], b[visible]
    # Undirected pairs become two directed edges, except none into S and none out of G.
    tail = np.concatenate([a, b, np.asarray(extra_t, dtype=np.intp)])
    head = np.concatenate([b, a, np.asarray(extra_h, dtype=np.intp)])
    ok = (head != 0) & (tail != 1)
    return VisibilityGraph(points, tail[ok], head[ok], start_in, goal_in)


def _tangent(v: np.ndarray, d: np.ndarray, prev: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Edge from vertex v along d is tangent at v: its polygon neighbours are not strictly split."""
    e1, e2 = prev - v, nxt - v
    c1 = d[:, 0] * e1[:, 1] - d[:, 1] * e1[:, 0]
    c2 = d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]
    # Relative margin: only clearly split neighbours prune; near-tangent edges are kept.
    scale = np.hypot(d[:, 0], d[:, 1]) * np.hypot(e1[:, 0], e1[:, 1]) * 1e-10
    return ~(((c1 > scale) & (c2 < -scale)) | ((c1 < -scale) & (c2 > scale)))


def unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])
