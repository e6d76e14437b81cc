"""Search on the augmented visibility graph (paper Algorithm 2).

A state is a directed edge (V_i → V_j): previous and current vertex. The transition (V_i → V_j) →
(V_j → V_k) costs ``|V_j V_k| + turn_weight · |wrap(heading(jk) − heading(ij))|``; leaving S costs
the edge length plus the turn from the start heading; arriving at G adds the turn to the goal
heading when one is given. The augmented graph is never built: A* (:mod:`heapq`) expands the
successors of a state lazily from the out-edge lists of its head vertex, with plain Python floats.

**Heuristic** (consistent, so the first goal state popped is optimal). For state (i → j) with
heading ``h`` and node j ≠ G:

    ``|j G| + turn_weight · max(φ, ψ)``, ``φ = |wrap(heading(j → G) − h)|``,
    ``ψ = |wrap(goal_heading − h)|`` (0 without a goal heading);

for a state entering G it is the exact remaining cost, the final turn ``turn_weight · ψ``.

- Lower bound: the remaining path's headings sweep an arc containing h of measure at most its
  turning T. If T < π the arc is less than a half-turn, so the displacement G − j (a positive
  combination of the segment directions) points inside it: T ≥ φ. If T ≥ π, T ≥ φ trivially.
  The net heading change is ≡ goal_heading − h, so T ≥ ψ.
- Consistency: ``|jG| ≤ |jk| + |kG|``; ψ obeys the triangle inequality on angles; and moving along
  a ray the angle between the ray and the direction to a fixed point only grows, so
  ``φ(jk) ≥ |wrap(heading(j → G) − heading(jk))| ≥ φ(ij) − Δ``. The max of consistent terms is
  consistent, and into G ``φ(ij) = Δ`` exactly.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable

import numpy as np

from planners.davg.lazy import LazyVisibilityGraph, OutEdges
from planners.davg.visibility import VisibilityGraph

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def augmented_search(
    graph: VisibilityGraph | LazyVisibilityGraph,
    start_heading: float,
    goal_heading: float | None,
    turn_weight: float,
) -> tuple[list[int], float] | None:
    """Optimal node sequence from S (0) to G (1) and its cost, or None if G is unreachable.

    ``graph`` is the eager :class:`VisibilityGraph` or the :class:`LazyVisibilityGraph` (its
    out-edges tested when a node is first expanded); states are keyed by the edge index, or by
    ``tail · N + head``, which sorts the same way, so both pop the same states in the same order.
    """
    out: Callable[[int], OutEdges]
    if isinstance(graph, LazyVisibilityGraph):
        out = graph.out_edges
    else:
        if graph.tail.size == 0:
            return None
        out = _eager_out_edges(graph)
    points = graph.points.tolist()
    gx, gy = points[1]
    w = turn_weight
    # Heuristic (module docstring), evaluated lazily: A* pushes a few dozen of the edge states,
    # so plain floats per push beat whole-array numpy passes over every edge.
    node_goal: dict[int, tuple[float, float]] = {}  # node -> (|node G|, heading node -> G)
    has_goal_heading = goal_heading is not None
    gh = 0.0 if goal_heading is None else goal_heading

    def heuristic(j: int, hd: float) -> float:
        if j == 1:
            return w * abs(math.remainder(gh - hd, _TWO_PI)) if has_goal_heading else 0.0
        cached = node_goal.get(j)
        if cached is None:
            x, y = points[j]
            cached = node_goal[j] = (math.hypot(gx - x, gy - y), math.atan2(gy - y, gx - x))
        if not w:
            return cached[0]
        turn = abs(math.remainder(cached[1] - hd, _TWO_PI))
        if has_goal_heading:
            turn = max(turn, abs(math.remainder(gh - hd, _TWO_PI)))
        return cached[0] + w * turn

    best: dict[int, float] = {}
    parent: dict[int, int] = {}
    state: dict[int, tuple[int, float]] = {}  # edge key -> (head node, heading)
    heap: list[tuple[float, float, int]] = []
    for e, j, le, hd in zip(*out(0), strict=True):
        g = le + w * abs(math.remainder(hd - start_heading, _TWO_PI))
        if g < best.get(e, math.inf):
            best[e] = g
            parent[e] = -1
            state[e] = (j, hd)
            heapq.heappush(heap, (g + heuristic(j, hd), g, e))
    goal_edge, goal_cost = -1, math.inf
    while heap:
        f, g, e = heapq.heappop(heap)
        if g > best[e]:
            continue  # stale entry
        j, hd = state[e]
        if j == 1:
            goal_edge, goal_cost = e, f  # f = g + exact final turn
            break
        for t, k, le, hd2 in zip(*out(j), strict=True):
            if w:
                turn = hd2 - hd
                if turn > _PI:
                    turn -= _TWO_PI
                elif turn <= -_PI:
                    turn += _TWO_PI
                g2 = g + le + w * abs(turn)
            else:
                g2 = g + le
            if g2 < best.get(t, math.inf):
                best[t] = g2
                parent[t] = e
                state[t] = (k, hd2)
                heapq.heappush(heap, (g2 + heuristic(k, hd2), g2, t))
    if goal_edge < 0:
        return None
    edges = [goal_edge]
    while parent[edges[-1]] >= 0:
        edges.append(parent[edges[-1]])
    edges.reverse()
    return [0] + [state[e][0] for e in edges], goal_cost


def _eager_out_edges(graph: VisibilityGraph) -> Callable[[int], OutEdges]:
    """Out-edge lists of the eager graph (edges come sorted by tail: node j's are a slice)."""
    n_nodes = graph.points.shape[0]
    ptr = np.searchsorted(graph.tail, np.arange(n_nodes + 1)).tolist()
    head = graph.head.tolist()
    length = graph.lengths.tolist()
    heading = graph.headings.tolist()

    def out(j: int) -> OutEdges:
        a, b = ptr[j], ptr[j + 1]
        return list(range(a, b)), head[a:b], length[a:b], heading[a:b]

    return out
