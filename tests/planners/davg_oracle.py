"""Literal reference implementation of the paper's Algorithms 1–2, used as the test oracle.

:func:`oracle_plan` is the oracle; :func:`assert_valid_path` independently checks a returned path
(cost definition, endpoints, no segment entering an obstacle by dense sampling).

All node pairs, every obstacle, plain Python loops, no pruning, no active region, Dijkstra over the
(previous, current) states. The oracle shares no code with ``planners.davg``; it follows the same
documented conventions (polygon construction, ``tol`` boundary rule, exit/entry rule, fallbacks).
"""

from __future__ import annotations

import heapq
import math
from itertools import pairwise

import numpy as np

from planners.davg import DAVGConfig, Path


def _wrap(a: float) -> float:
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def _polygon(x: float, y: float, r: float, n: int, inflation: float, phase: float):
    apothem = r + inflation
    circum = apothem / math.cos(math.pi / n)
    verts = [
        (
            x + circum * math.cos(phase + 2 * math.pi * k / n),
            y + circum * math.sin(phase + 2 * math.pi * k / n),
        )
        for k in range(n)
    ]
    planes = []
    for k in range(n):
        ang = phase + math.pi * (2 * k + 1) / n
        nx, ny = math.cos(ang), math.sin(ang)
        planes.append((nx, ny, nx * x + ny * y + apothem))
    return verts, planes


def _depth(p, planes) -> float:
    return max(nx * p[0] + ny * p[1] - b for nx, ny, b in planes)


def _crosses(a, b, planes, tol: float) -> bool:
    t0, t1 = 0.0, 1.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    for nx, ny, off in planes:
        den = nx * dx + ny * dy
        num = (off - tol) - (nx * a[0] + ny * a[1])
        if den == 0.0:
            if num <= 0.0:
                return False
        elif den > 0.0:
            t1 = min(t1, num / den)
        else:
            t0 = max(t0, num / den)
    return t0 < t1


def oracle_plan(
    start, goal, obstacles, n_sides=10, turn_weight=0.5, inflation=0.0, phase=0.0, tol=1e-9
) -> dict:
    """Plan literally; returns dict(cost, nodes (list of points), status)."""
    sx, sy, th = (float(v) for v in start)
    goal = [float(v) for v in goal]
    gx, gy = goal[0], goal[1]
    gh = goal[2] if len(goal) == 3 else None
    w = turn_weight

    def measures(points):
        heads = [th]
        length = 0.0
        for (x0, y0), (x1, y1) in pairwise(points):
            seg = math.hypot(x1 - x0, y1 - y0)
            if seg > 0.0:
                length += seg
                heads.append(math.atan2(y1 - y0, x1 - x0))
        if gh is not None:
            heads.append(gh)
        turning = sum(abs(_wrap(b - a)) for a, b in pairwise(heads))
        return length + w * turning

    if math.hypot(gx - sx, gy - sy) <= tol:
        turn = abs(_wrap(gh - th)) if gh is not None else 0.0
        return {
            "cost": math.hypot(gx - sx, gy - sy) + w * turn,
            "nodes": [(sx, sy), (gx, gy)],
            "status": "trivial",
        }
    polys = [_polygon(x, y, r, n_sides, inflation, phase) for x, y, r in obstacles]
    # Algorithm 1, lines 1–8: nodes, minus the covered ones.
    nodes = [((sx, sy), -1), ((gx, gy), -1)]
    for k, (verts, _) in enumerate(polys):
        nodes.extend((v, k) for v in verts)

    def covered(p, own):
        return any(_depth(p, pl) < -tol for k, (_, pl) in enumerate(polys) if k != own)

    alive = [not covered(p, own) for p, own in nodes]
    # Lines 9–16: every pair, every obstacle.
    edges: dict[int, list[int]] = {i: [] for i in range(len(nodes))}
    for i in range(len(nodes)):
        for j in range(i + 1, len(nodes)):
            if not (alive[i] and alive[j]):
                continue
            a, b = nodes[i][0], nodes[j][0]
            if math.hypot(b[0] - a[0], b[1] - a[1]) <= tol:
                continue
            if any(_crosses(a, b, pl, tol) for _, pl in polys):
                continue
            if j != 0 and i != 1:
                edges[i].append(j)
            if i != 0 and j != 1:
                edges[j].append(i)
    # Lines 17–27: the exit edge of a covered start, the entry edge of a covered goal.
    if gh is not None:
        coming = (math.cos(gh + math.pi), math.sin(gh + math.pi))
    else:
        dist = math.hypot(sx - gx, sy - gy)
        coming = ((sx - gx) / dist, (sy - gy) / dist)
    for node, (dx, dy) in ((0, (math.cos(th), math.sin(th))), (1, coming)):
        if alive[node]:
            continue
        p = nodes[node][0]
        owners = {k for k, (_, pl) in enumerate(polys) if _depth(p, pl) < -tol}
        cands = [i for i in range(2, len(nodes)) if nodes[i][1] in owners and alive[i]]
        ahead = [
            i for i in cands if (nodes[i][0][0] - p[0]) * dx + (nodes[i][0][1] - p[1]) * dy > 1e-12
        ]
        pool = ahead or cands
        if pool:
            dmin = min(math.dist(nodes[i][0], p) for i in pool)
            near = [i for i in pool if math.dist(nodes[i][0], p) <= dmin + 1e-9]

            def along(i, p=p, dx=dx, dy=dy):
                return (nodes[i][0][0] - p[0]) * dx + (nodes[i][0][1] - p[1]) * dy

            amax = max(along(i) for i in near)
            best = min(i for i in near if along(i) >= amax - 1e-12)
            if node == 0:
                edges[0].append(best)
            else:
                edges[best].append(1)
    # Algorithm 2: states are directed edges (i, j); Dijkstra from the start state.
    pts = [p for p, _ in nodes]

    def heading(i, j):
        return math.atan2(pts[j][1] - pts[i][1], pts[j][0] - pts[i][0])

    dist: dict[tuple[int, int], float] = {}
    parent: dict[tuple[int, int], tuple[int, int] | None] = {}
    heap = []
    for j in edges[0]:
        c = math.dist(pts[0], pts[j]) + w * abs(_wrap(heading(0, j) - th))
        if c < dist.get((0, j), math.inf):
            dist[(0, j)] = c
            parent[(0, j)] = None
            heapq.heappush(heap, (c, (0, j)))
    best_cost, best_state = math.inf, None
    settled = set()
    while heap:
        c, state = heapq.heappop(heap)
        if state in settled:
            continue
        settled.add(state)
        i, j = state
        if j == 1:
            total = c + (w * abs(_wrap(gh - heading(i, j))) if gh is not None else 0.0)
            if total < best_cost:
                best_cost, best_state = total, state
            continue
        for k in edges[j]:
            c2 = c + math.dist(pts[j], pts[k]) + w * abs(_wrap(heading(j, k) - heading(i, j)))
            if c2 < dist.get((j, k), math.inf):
                dist[(j, k)] = c2
                parent[(j, k)] = state
                heapq.heappush(heap, (c2, (j, k)))
    if best_state is None:
        line = [(sx, sy), (gx, gy)]
        return {"cost": measures(line), "nodes": line, "status": "unreachable"}
    chain = [best_state]
    while parent[chain[-1]] is not None:
        chain.append(parent[chain[-1]])
    chain.reverse()
    path = [pts[chain[0][0]]] + [pts[s[1]] for s in chain]
    status = {
        (True, True): "ok",
        (False, True): "start_inside",
        (True, False): "goal_inside",
        (False, False): "start_and_goal_inside",
    }[(alive[0], alive[1])]
    return {"cost": best_cost, "nodes": path, "status": status}


def max_interior_depth(a, b, obstacles, cfg: DAVGConfig, samples: int = 400) -> float:
    """Deepest penetration of segment a→b into any obstacle polygon, by dense sampling [m].

    Uses the polygon half-plane form directly, sharing no code with the planner.
    """
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    if obstacles.shape[0] == 0:
        return -math.inf
    n = cfg.n_sides
    ang = cfg.phase + math.pi * (2 * np.arange(n) + 1) / n
    normals = np.column_stack([np.cos(ang), np.sin(ang)])
    s = np.linspace(0.0, 1.0, samples)[:, None]
    pts = np.asarray(a, float) + s * (np.asarray(b, float) - np.asarray(a, float))
    rel = pts[:, None, :] - obstacles[None, :, :2]  # (S, K, 2)
    dist = rel @ normals.T - (obstacles[:, 2] + cfg.inflation)[None, :, None]
    return float(-np.max(dist, axis=2).min())  # > 0 means strictly inside somewhere


def assert_valid_path(path: Path, start, goal, obstacles, cfg: DAVGConfig) -> None:
    wp = path.waypoints
    assert wp.ndim == 2 and wp.shape[1] == 2 and wp.shape[0] >= 2
    np.testing.assert_allclose(wp[0], start[:2], atol=0)
    np.testing.assert_allclose(wp[-1], goal[:2], atol=0)
    if path.status == "trivial":
        turn = abs(math.remainder(goal[2] - start[2], 2 * math.pi)) if len(goal) == 3 else 0.0
        assert path.length <= cfg.tolerance and math.isclose(path.turning, turn, abs_tol=1e-12)
        assert math.isclose(path.cost, path.length + cfg.turn_weight * turn, abs_tol=1e-12)
        return
    # Cost definition, recomputed independently.
    heads = [start[2]]
    length = 0.0
    for p, q in pairwise(wp):
        seg = math.dist(p, q)
        if seg > 0:
            length += seg
            heads.append(math.atan2(q[1] - p[1], q[0] - p[0]))
    if len(goal) == 3:
        heads.append(goal[2])
    turning = sum(abs(math.remainder(b - a, 2 * math.pi)) for a, b in pairwise(heads))
    assert math.isclose(path.length, length, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(path.turning, turning, rel_tol=1e-9, abs_tol=1e-9)
    assert math.isclose(path.cost, length + cfg.turn_weight * turning, rel_tol=1e-12, abs_tol=1e-12)
    if path.status == "unreachable":
        return
    first = 1 if path.status in ("start_inside", "start_and_goal_inside") else 0
    last = len(wp) - 1 - (1 if path.status in ("goal_inside", "start_and_goal_inside") else 0)
    for i in range(first, last):
        depth = max_interior_depth(wp[i], wp[i + 1], obstacles, cfg)
        assert depth < 1e-7, f"segment {i} enters an obstacle by {depth:.3g} m"
