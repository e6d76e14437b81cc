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
"""

from __future__ import annotations

import numpy as np

from planners.geometry import Polygons, polygons_touch_box


def active_obstacles(
    start: np.ndarray, goal: np.ndarray, polys: Polygons, tol: float
) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """Indices of the active obstacles and the final box ``(s0, s1, t0, t1)`` in the S–G frame.

    :param start: (2,) start point S [m].
    :param goal: (2,) goal point G [m], distinct from S.
    :param polys: all obstacle polygons.
    :param tol: closed-set margin [m].
    """
    delta = goal - start
    length = float(np.hypot(delta[0], delta[1]))
    axis = delta / length
    perp = np.array([-axis[1], axis[0]])
    box = (0.0, length, 0.0, 0.0)
    active = polygons_touch_box(polys, start, axis, box, tol)
    while active.any():
        rel = polys.vertices[active].reshape(-1, 2) - start
        s, t = rel @ axis, rel @ perp
        box = (
            min(0.0, float(s.min())),
            max(length, float(s.max())),
            min(0.0, float(t.min())),
            max(0.0, float(t.max())),
        )
        grown = polygons_touch_box(polys, start, axis, box, tol) | active
        if np.array_equal(grown, active):
            break
        active = grown
    return np.flatnonzero(active), box
