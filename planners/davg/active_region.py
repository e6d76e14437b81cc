"""Active region of DAVG (paper section II-A, Figs. 3–4).

The first active obstacles are those meeting the S–G segment. The active region is the rectangle
aligned with S–G (along and perpendicular) covering S, G and every vertex of the active obstacles;
any obstacle meeting that rectangle becomes active and the rectangle is recomputed, until no new
obstacle meets it.

Why it does not change the optimum: let R be the final rectangle. Every node of the graph built on
the active obstacles (S, G, their vertices) lies in R, and R is convex, so every edge and every path
of that graph lies in R, which no inactive obstacle meets. Dropping obstacles only relaxes the
problem, so the active graph's optimum is a lower bound on the full problem that is itself feasible
in the full scene (for the turn-weighted cost too: the cost depends only on the path). The property
tests check this against the all-obstacle oracle. "Meets" is tested on closed polygons with a
``tol`` margin, so the region is never too small because of round-off.

Both implementations below are the separating-axis test of
:func:`planners.geometry.polygons_touch_box` (box axes, then the polygons' shared normals) with the
box-independent parts computed once. A control loop sees a handful of obstacles, where plain Python
floats beat numpy's per-call overhead several times over; many obstacles go to the numpy version.
"""

from __future__ import annotations

import math
import operator

import numpy as np

PYTHON_MAX_OBSTACLES = 24  # above this many obstacles the numpy version is faster


def active_obstacles(
    start: np.ndarray,
    goal: np.ndarray,
    centers: np.ndarray,
    apothems: np.ndarray,
    normals: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Indices of the active obstacles and the final box ``(s0, s1, t0, t1)`` in the S–G frame.

    :param start: (2,) start point S [m].
    :param goal: (2,) goal point G [m], distinct from S.
    :param centers: (K, 2) centres of all obstacle polygons [m].
    :param apothems: (K,) their apothems ``r + inflation`` [m].
    :param normals: (n, 2) the shared edge normals (:class:`planners.geometry.Polygons`).
    :param tol: closed-set margin [m].

    Vertex extents along the S–G axes u, v need no vertex array: vertex j of polygon k is
    ``c_k + R_k·e_j`` with the shared unit directions e_j (normals turned by −π/n), so its extreme
    s is ``s(c_k) + R_k·min/max_j e_j·u`` (t likewise). Round-off ~1e-16 m, far inside ``tol``.
    """
    if centers.shape[0] > PYTHON_MAX_OBSTACLES:
        return _active_numpy(start, goal, centers, apothems, normals, tol)
    sx, sy = float(start[0]), float(start[1])
    dx, dy = float(goal[0]) - sx, float(goal[1]) - sy
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    vx, vy = -uy, ux
    n_sides = normals.shape[0]
    cos_h, sin_h = math.cos(math.pi / n_sides), math.sin(math.pi / n_sides)
    normal_l = normals.tolist()
    nu = [nx * ux + ny * uy for nx, ny in normal_l]  # n·u
    nv = [nx * vx + ny * vy for nx, ny in normal_l]  # n·v
    ns = [nx * sx + ny * sy for nx, ny in normal_l]  # n·S
    # e_j·u and e_j·v, e_j = normal j turned by −π/n.
    eu = [u * cos_h + v * sin_h for u, v in zip(nu, nv, strict=True)]
    ev = [v * cos_h - u * sin_h for u, v in zip(nu, nv, strict=True)]
    eu_lo, eu_hi, ev_lo, ev_hi = min(eu), max(eu), min(ev), max(ev)
    polys = []  # per polygon: s_min, s_max, t_min, t_max, centre, apothem
    for (cx, cy), apo in zip(centers.tolist(), apothems.tolist(), strict=True):
        radius = apo / cos_h
        rx, ry = cx - sx, cy - sy
        cs, ct = rx * ux + ry * uy, rx * vx + ry * vy
        polys.append(
            (cs + radius * eu_lo, cs + radius * eu_hi, ct + radius * ev_lo, ct + radius * ev_hi)
        )
    center_l = centers.tolist()
    apothem_l = apothems.tolist()
    # Per normal: which end of [s0, s1] (s0 ≤ s1) and of [t0, t1] gives the lower corner.
    rows = [(b, a, a >= 0.0, c, c >= 0.0) for b, a, c in zip(ns, nu, nv, strict=True)]
    limits: dict[int, list[float]] = {}  # polygon k: its half-plane offsets + tol, when needed

    def touching(box: tuple[float, float, float, float], skip: list[bool]) -> list[int]:
        s0, s1, t0, t1 = box
        lo_s, hi_s, lo_t, hi_t = s0 - tol, s1 + tol, t0 - tol, t1 + tol
        box_min: list[float] | None = None
        hits = []
        for k, (smin, smax, tmin, tmax) in enumerate(polys):
            if skip[k] or smax < lo_s or smin > hi_s or tmax < lo_t or tmin > hi_t:
                continue
            if box_min is None:  # the box corner lowest along each normal
                box_min = [
                    b + (s0 if a_pos else s1) * a + (t0 if c_pos else t1) * c
                    for b, a, a_pos, c, c_pos in rows
                ]
            limit = limits.get(k)
            if limit is None:
                (cx, cy), apo = center_l[k], apothem_l[k]
                limit = limits[k] = [nx * cx + ny * cy + apo + tol for nx, ny in normal_l]
            if all(map(operator.le, box_min, limit)):
                hits.append(k)
        return hits

    active = [False] * len(polys)
    s0, s1, t0, t1 = 0.0, length, 0.0, 0.0
    box = (s0, s1, t0, t1)
    new = touching(box, active)
    while new:
        for k in new:  # the box only grows: fold the newcomers' extents in
            active[k] = True
            smin, smax, tmin, tmax = polys[k]
            s0, s1 = min(s0, smin), max(s1, smax)
            t0, t1 = min(t0, tmin), max(t1, tmax)
        box = (s0, s1, t0, t1)
        new = touching(box, active)
    return np.array([k for k, a in enumerate(active) if a], dtype=np.intp), box


def _active_numpy(
    start: np.ndarray,
    goal: np.ndarray,
    centers: np.ndarray,
    apothems: np.ndarray,
    normals: np.ndarray,
    tol: float,
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """:func:`active_obstacles` for many obstacles (same arguments and result), vectorised.

    The separating-axis test of :func:`planners.geometry.polygons_touch_box`, with everything that
    does not depend on the box computed once: the polygons' extents along the S–G axes, and the
    box corners' lowest projection on each shared normal n as
    ``n·S + min(s0·(n·u), s1·(n·u)) + min(t0·(n·v), t1·(n·v))`` (a rectangle's extreme corner).
    """
    sx, sy = float(start[0]), float(start[1])
    dx, dy = float(goal[0]) - sx, float(goal[1]) - sy
    length = math.hypot(dx, dy)
    ux, uy = dx / length, dy / length
    frame = np.array([[ux, -uy], [uy, ux]])  # columns: axis u, perpendicular v
    # Vertex extents along u and v without touching the (K, n) vertices: vertex j of polygon k is
    # c_k + R_k·e_j with the shared unit directions e_j (normals turned by −π/n), so its extreme
    # s (t) is s(c_k) + R_k·min/max_j e_j·u (·v). Round-off ~1e-16 m, far inside the tol margin.
    n_sides = normals.shape[0]
    half_turn = math.pi / n_sides
    c, sn = math.cos(half_turn), math.sin(half_turn)
    dirs = normals @ (np.array([[c, -sn], [sn, c]]) @ frame)  # (n, 2): e_j·u, e_j·v
    radius = (apothems / c)[:, None]
    centre = (centers - start) @ frame  # (K, 2)
    lo = centre + radius * dirs.min(axis=0)  # (K, 2): s_min, t_min
    hi = centre + radius * dirs.max(axis=0)  # (K, 2): s_max, t_max
    along = frame.T @ normals.T  # (2, n): n·u, n·v
    base = normals @ start  # (n,)
    # One table for every separating axis: polygon k is separated from the box iff some column
    # of ``extent[k]`` is below the box's column (s, t extremes, then the shared normals).
    extent = np.concatenate(
        [hi, -lo, centers @ normals.T + apothems[:, None] + tol], axis=1
    )  # (K, 4 + n)
    level = np.empty(4 + normals.shape[0])

    def touch(s0: float, s1: float, t0: float, t1: float) -> np.ndarray:
        corners = np.array([[s0, t0], [s0, t1], [s1, t0], [s1, t1]])
        level[:4] = (s0 - tol, t0 - tol, -s1 - tol, -t1 - tol)
        np.add((corners @ along).min(axis=0), base, out=level[4:])
        return np.logical_not((extent < level).any(axis=1))

    box = (0.0, length, 0.0, 0.0)
    active = touch(*box)
    count = int(np.count_nonzero(active))
    while count:
        (s_lo, t_lo), (s_hi, t_hi) = (
            lo[active].min(axis=0).tolist(),
            hi[active].max(axis=0).tolist(),
        )
        box = (min(0.0, s_lo), max(length, s_hi), min(0.0, t_lo), max(0.0, t_hi))
        active |= touch(*box)
        grown = int(np.count_nonzero(active))
        if grown == count:
            break
        count = grown
    return np.flatnonzero(active), box
