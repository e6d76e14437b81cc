"""Path-validity checks for the ``on_invalidation`` replanning policy (vectorised, no planner)
and the trimming of a fresh plan's first vertex."""

from __future__ import annotations

import numpy as np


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
