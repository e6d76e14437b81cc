"""Search on the augmented visibility graph (paper Algorithm 2).

A state is a directed edge (V_i → V_j): previous and current vertex. The transition (V_i → V_j) →
(V_j → V_k) costs ``|V_j V_k| + turn_weight · |wrap(heading(jk) − heading(ij))|``; leaving S costs
the edge length plus the turn from the start heading; arriving at G adds the turn to the goal
heading when one is given. All transitions are generated with numpy (grouping edges by their tail),
then A* runs with :mod:`heapq`, using the straight-line distance to G as heuristic: every transition
costs at least its edge length, so the heuristic is consistent and the first time the goal is popped
its cost is optimal.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from planners.davg.visibility import VisibilityGraph
from planners.geometry import wrap_angle


def augmented_search(
    graph: VisibilityGraph, start_heading: float, goal_heading: float | None, turn_weight: float
) -> tuple[list[int], float] | None:
    """Optimal node sequence from S (0) to G (1) and its cost, or None if G is unreachable."""
    tail, head = graph.tail, graph.head
    n_edges = tail.size
    if n_edges == 0:
        return None
    lengths = graph.lengths
    headings = graph.headings
    n_nodes = graph.points.shape[0]
    order = np.argsort(tail, kind="stable")
    counts = np.bincount(tail, minlength=n_nodes)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    n_succ = counts[head]
    src = np.repeat(np.arange(n_edges), n_succ)
    offset = np.arange(src.size) - np.repeat(np.cumsum(n_succ) - n_succ, n_succ)
    dst = order[first[head[src]] + offset]
    weight = lengths[dst] + turn_weight * np.abs(wrap_angle(headings[dst] - headings[src]))
    ptr = np.concatenate([[0], np.cumsum(n_succ)]).tolist()
    dst_l, w_l = dst.tolist(), weight.tolist()
    goal_pt = graph.points[1]
    rest = graph.points[head] - goal_pt
    h = np.hypot(rest[:, 0], rest[:, 1]).tolist()
    into_goal = (head == 1).tolist()
    if goal_heading is None:
        final = [0.0] * n_edges
    else:
        final = (turn_weight * np.abs(wrap_angle(goal_heading - headings))).tolist()
    first_cost = lengths + turn_weight * np.abs(wrap_angle(headings - start_heading))

    best = [math.inf] * n_edges
    parent = [-1] * n_edges
    done = [False] * n_edges
    heap: list[tuple[float, float, int]] = []
    goal_best, goal_edge = math.inf, -1
    for e in np.flatnonzero(tail == 0).tolist():
        g = float(first_cost[e])
        if g < best[e]:
            best[e] = g
            heapq.heappush(heap, (g + h[e], g, e))
    while heap:
        f, g, e = heapq.heappop(heap)
        if f >= goal_best:
            break
        if done[e]:
            continue
        done[e] = True
        if into_goal[e]:
            total = g + final[e]
            if total < goal_best:
                goal_best, goal_edge = total, e
            continue
        for t in range(ptr[e], ptr[e + 1]):
            nxt = dst_l[t]
            g2 = g + w_l[t]
            if g2 < best[nxt]:
                best[nxt] = g2
                parent[nxt] = e
                heapq.heappush(heap, (g2 + h[nxt], g2, nxt))
    if goal_edge < 0:
        return None
    edges = [goal_edge]
    while parent[edges[-1]] >= 0:
        edges.append(parent[edges[-1]])
    edges.reverse()
    nodes = [int(tail[edges[0]])] + [int(head[e]) for e in edges]
    return nodes, goal_best
