"""Path-validity checks for the ``on_invalidation`` replanning policy (vectorised, no planner),
the trimming of a fresh plan's first vertex, and the hysteresis between routes."""

from __future__ import annotations

import numpy as np

from planners.davg.planner import path_measures


def project_on_polyline(point: np.ndarray, waypoints: np.ndarray) -> tuple[float, int]:
    """Distance [m] from ``point`` (2,) to the polyline ``waypoints`` (m, 2), and the index of
    the nearest segment (0 for a single point)."""
    p = np.asarray(point, dtype=float)[:2]
    w = np.asarray(waypoints, dtype=float)
    if w.shape[0] < 2:
        return float(np.hypot(*(p - w[0]))), 0
    a, b = w[:-1], w[1:]
    ab = b - a
    den = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0), 0.0, 1.0)
    q = a + t[:, None] * ab
    d = np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])
    i = int(np.argmin(d))
    return float(d[i]), i


def segments_clear(waypoints: np.ndarray, circles: np.ndarray, slack: float = 1e-6) -> bool:
    """True when no segment of ``waypoints`` (m, 2) comes closer than ``R - slack`` to the centre
    of any circle ``(x, y, R)`` of ``circles`` (k, 3)."""
    w = np.asarray(waypoints, dtype=float)
    c = np.asarray(circles, dtype=float).reshape(-1, 3)
    if c.shape[0] == 0 or w.shape[0] < 2:
        return True
    a, ab = w[:-1], np.diff(w, axis=0)  # (s, 2)
    den = np.einsum("ij,ij->i", ab, ab)
    rel = c[None, :, :2] - a[:, None, :]  # (s, k, 2)
    t = np.einsum("skj,sj->sk", rel, ab) / np.where(den > 0, den, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    closest = a[:, None, :] + t[..., None] * ab[:, None, :]
    d2 = np.sum((closest - c[None, :, :2]) ** 2, axis=-1)
    return bool(np.all(d2 >= (c[None, :, 2] - slack) ** 2))


# A first segment shorter than this (the robot standing on a polygon vertex) has an arbitrary
# direction; the timed reference would turn in place toward it on every replan and the robot
# could chase that turn forever. Dropping the vertex cuts the corner by at most this much [m].
MIN_FIRST_SEGMENT = 0.15


def trim_start(waypoints: np.ndarray, min_length: float = MIN_FIRST_SEGMENT) -> np.ndarray:
    """Drop the vertices (never the goal) closer than ``min_length`` to the start."""
    w = waypoints
    while len(w) > 2 and (w[1, 0] - w[0, 0]) ** 2 + (w[1, 1] - w[0, 1]) ** 2 < min_length**2:
        w = np.vstack((w[:1], w[2:]))
    return w


def kept_path(
    path: np.ndarray,
    status: str,
    pose: np.ndarray,
    keep_out: np.ndarray,
    deviation_tolerance: float,
) -> np.ndarray | None:
    """``on_invalidation``: the kept ``path`` re-anchored at the robot, or None when the robot
    is more than ``deviation_tolerance`` [m] off it or a remaining segment cuts a keep-out
    circle (the goal's and age checks are the caller's)."""
    dist, seg = project_on_polyline(pose[:2], path)
    if dist > deviation_tolerance:
        return None
    rest = trim_start(np.vstack((pose[:2], path[seg + 1 :])))
    # A goal inside a keep-out circle is entered by the last segment on purpose (Fig. 5).
    checked = rest[:-1] if status.endswith("goal_inside") else rest
    if not segments_clear(checked, keep_out):
        return None
    return rest


def held_path(
    previous: np.ndarray,
    previous_status: str,
    fresh: np.ndarray,
    pose: np.ndarray,
    goal: np.ndarray,
    keep_out: np.ndarray,
    turn_weight: float,
    switch_cost: float,
    deviation_tolerance: float,
    slack: float = 0.0,
    same_route: float = 0.3,
) -> np.ndarray | None:
    """Hysteresis between routes (homotopy classes): the ``previous`` path re-anchored at the
    robot and ending at ``goal``, when the ``fresh`` plan takes another route (one of its
    vertices lies more than ``same_route`` [m] off the previous path), the previous one is still
    clear of ``keep_out`` shrunk by ``slack`` [m] (its corners, where the last estimate put the
    bodies, are first pushed out of the newest circles) and the robot within
    ``deviation_tolerance`` [m] of it, and it costs
    (length + ``turn_weight`` x turning, from ``pose``) at most ``switch_cost`` [m] more than
    the fresh one; else None (take the fresh plan). Without it a body on the straight line
    flips the optimum from side to side with every noisy estimate."""
    if switch_cost <= 0 or previous_status in ("unreachable", "trivial") or len(previous) < 2:
        return None
    if max(project_on_polyline(p, previous)[0] for p in fresh[1:]) <= same_route:
        return None
    rest = kept_path(previous, previous_status, pose, keep_out[:0], deviation_tolerance)
    if rest is None:
        return None
    rest = rest.copy()
    rest[-1] = goal[:2]
    _push_out(rest[1:-1], keep_out)
    shrunk = keep_out.copy()
    shrunk[:, 2] -= slack
    checked = rest[:-1] if previous_status.endswith("goal_inside") else rest
    if not segments_clear(checked, shrunk):
        return None
    held = path_cost(rest, float(pose[2]), turn_weight)
    if held > path_cost(fresh, float(pose[2]), turn_weight) + switch_cost:
        return None
    return rest


def _push_out(vertices: np.ndarray, circles: np.ndarray) -> None:
    """Move each of ``vertices`` (in place) radially out of the circles it lies in: the held
    route's corners follow the bodies' newest estimates."""
    for _ in range(2):  # a vertex pushed out of one circle may land in an overlapping one
        for c in circles:
            rel = vertices - c[:2]
            d = np.hypot(rel[:, 0], rel[:, 1])
            inside = (d < c[2]) & (d > 0)
            vertices[inside] = c[:2] + rel[inside] * (c[2] / d[inside])[:, None]


def path_cost(waypoints: np.ndarray, heading: float, turn_weight: float) -> float:
    """DAVG's cost of a path from ``heading``: length + ``turn_weight`` x turning [m]."""
    length, turning = path_measures(waypoints, heading, None)
    return length + turn_weight * turning
