"""Vectorised geometry of regular polygons: construction, containment, segment crossing, boxes.

Obstacles are circles ``(x, y, r)`` represented by the regular polygon that circumscribes the circle
of radius ``r + inflation`` (paper Fig. 2). Vertex ``k`` sits at angle ``phase + 2πk/n`` at the
circumradius ``(r + inflation) / cos(π/n)``; edge ``k`` joins vertices ``k`` and ``k+1`` and has the
outward normal at angle ``phase + π(2k+1)/n``, at distance ``r + inflation`` (the apothem) from the
centre. Every polygon therefore shares the same ``n`` normals, which is what lets the tests below be
one broadcast over (segments × polygons × edges) with no Python loop.

Tolerance ``tol`` (metres): a polygon's *interior* is taken as the polygon shrunk by ``tol``, so
points on the boundary, segments touching a vertex and segments sliding along an edge are free,
while anything reaching more than ``tol`` inside is a crossing. Float round-off on a 14 m field is
~1e-14 m, far below the default 1e-9 m.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

DEFAULT_TOL = 1e-9  # m; see module docstring


@dataclass(frozen=True)
class Polygons:
    """``K`` regular ``n``-gons sharing one orientation.

    :ivar centers: (K, 2) centres [m].
    :ivar apothems: (K,) distance centre → edge, i.e. ``r + inflation`` [m].
    :ivar vertices: (K, n, 2) vertices, counter-clockwise [m].
    :ivar normals: (n, 2) unit outward normal of edge k (vertex k → k+1), shared by all polygons.
    """

    centers: np.ndarray
    apothems: np.ndarray
    vertices: np.ndarray
    normals: np.ndarray

    @property
    def count(self) -> int:
        return int(self.centers.shape[0])

    @property
    def n_sides(self) -> int:
        return int(self.normals.shape[0])

    def subset(self, index: np.ndarray) -> Polygons:
        return Polygons(
            self.centers[index], self.apothems[index], self.vertices[index], self.normals
        )

    def support(self) -> np.ndarray:
        """(K, n) offsets b of the half-planes ``normals[j] · x <= b[k, j]`` forming polygon k."""
        return self.centers @ self.normals.T + self.apothems[:, None]


@functools.lru_cache(maxsize=64)
def unit_polygon(n_sides: int, phase: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Read-only ``(unit, normals)``, each (n, 2): vertex directions ``(cos, sin)(phase + 2πk/n)``
    and the shared outward edge normals. Cached: every planner call with one config reuses them.
    """
    k = np.arange(n_sides)
    vert_ang = phase + 2.0 * math.pi * k / n_sides
    norm_ang = phase + math.pi * (2 * k + 1) / n_sides
    unit = np.stack([np.cos(vert_ang), np.sin(vert_ang)], axis=1)
    normals = np.stack([np.cos(norm_ang), np.sin(norm_ang)], axis=1)
    unit.flags.writeable = False
    normals.flags.writeable = False
    return unit, normals


def regular_polygons(
    circles: np.ndarray, n_sides: int, inflation: float = 0.0, phase: float = 0.0
) -> Polygons:
    """Circumscribing regular polygons of circles ``(x, y, r)`` grown by ``inflation``.

    :param circles: (K, 3) array of ``x, y, r`` [m]; assumed validated.
    :param n_sides: number of sides n ≥ 3.
    :param inflation: added to every radius [m].
    :param phase: rotation of vertex 0 [rad].
    """
    circles = np.asarray(circles, dtype=float).reshape(-1, 3)
    unit, normals = unit_polygon(int(n_sides), float(phase))
    apothems = circles[:, 2] + inflation
    circum = apothems / math.cos(math.pi / n_sides)
    vertices = circles[:, None, :2] + circum[:, None, None] * unit[None]
    return Polygons(circles[:, :2].copy(), apothems, vertices, normals)


def penetration(points: np.ndarray, polys: Polygons) -> np.ndarray:
    """(P, K) signed depth ``max_j normals[j]·p − b[k, j]``: < 0 inside polygon k, 0 on it."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    proj = points @ polys.normals.T  # (P, n)
    return np.max(proj[:, None, :] - polys.support()[None], axis=2)


def points_inside(points: np.ndarray, polys: Polygons, tol: float = DEFAULT_TOL) -> np.ndarray:
    """(P, K) bool: p lies more than ``tol`` inside polygon k (boundary points are outside)."""
    return penetration(points, polys) < -tol


def segments_cross(
    a: np.ndarray, b: np.ndarray, polys: Polygons, tol: float = DEFAULT_TOL
) -> np.ndarray:
    """(E, K) bool: segment ``a[e]→b[e]`` passes through the interior of polygon k.

    Cyrus–Beck clipping against the polygon shrunk by ``tol``: the segment crosses iff the clipped
    parameter interval ``[t_enter, t_exit] ⊂ [0, 1]`` is non-empty with ``t_enter < t_exit``.
    Touching a vertex or running along an edge never counts.
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    e_count, k_count = a.shape[0], polys.count
    if e_count == 0 or k_count == 0:
        return np.zeros((e_count, k_count), dtype=bool)
    den = (b - a) @ polys.normals.T  # (E, n)
    # num[e, k, j] = (b[k, j] - tol) - n_j · a[e]: the half-plane is  t · den <= num.
    num = (polys.support() - tol)[None] - (a @ polys.normals.T)[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / den[:, None, :]
    pos = (den > 0.0)[:, None, :]
    neg = (den < 0.0)[:, None, :]
    t_exit = np.min(np.where(pos, ratio, np.inf), axis=2, initial=1.0)
    t_enter = np.max(np.where(neg, ratio, -np.inf), axis=2, initial=0.0)
    parallel_out = np.any((den == 0.0)[:, None, :] & (num <= 0.0), axis=2)
    return (t_enter < t_exit) & ~parallel_out


def polygons_touch_box(
    polys: Polygons,
    origin: np.ndarray,
    axis: np.ndarray,
    box: tuple[float, float, float, float],
    tol: float = DEFAULT_TOL,
) -> np.ndarray:
    """(K,) bool: polygon k meets (closed, within ``tol``) the rectangle of a rotated frame.

    The frame has its origin at ``origin`` and unit first axis ``axis``; the rectangle is
    ``s ∈ [s0, s1], t ∈ [t0, t1]`` in that frame, ``box = (s0, s1, t0, t1)`` (a degenerate box is a
    segment). Separating-axis test on the box's two axes and the polygons' shared edge normals.
    """
    if polys.count == 0:
        return np.zeros(0, dtype=bool)
    s0, s1, t0, t1 = box
    u = np.asarray(axis, dtype=float)
    v = np.array([-u[1], u[0]])
    rel = polys.vertices - np.asarray(origin, dtype=float)
    s = rel @ u
    t = rel @ v
    sep = (s.max(axis=1) < s0 - tol) | (s.min(axis=1) > s1 + tol)
    sep |= (t.max(axis=1) < t0 - tol) | (t.min(axis=1) > t1 + tol)
    corners = np.array([[s0, t0], [s0, t1], [s1, t0], [s1, t1]])
    world = origin + corners[:, :1] * u + corners[:, 1:] * v  # (4, 2)
    box_min = np.min(world @ polys.normals.T, axis=0)  # (n,)
    sep |= np.any(box_min[None] > polys.support() + tol, axis=1)
    return ~sep


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap to (-π, π]."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
