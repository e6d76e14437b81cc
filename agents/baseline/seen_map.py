"""A coarse map of the pitch area the camera has covered, for searching a ball not in view.

The pitch is cut into square cells; a cell counts as *seen* once its centre has been inside the
camera's view wedge (within ``fov / 2`` of the heading and ``view_range`` of the robot, the
perception's own test) on ``looks`` ticks, so one missed detection (the default perception misses
a visible ball with probability 0.1 per tick) does not clear a cell. Occlusion is approximated by
the perceived bodies: a cell in the angular shadow of a nearer perceived body is not looked at
(bodies the robot does not perceive cast no shadow here).

Everything is numpy over the fixed cell centres, no per-tick allocation beyond numpy's own
temporaries; with 0.5 m cells the 14 x 9 m pitch has 504 cells and one update takes ~15 us.
"""

from __future__ import annotations

import math

import numpy as np


def wedge_mask(centres: np.ndarray, pose: np.ndarray, fov: float, view_range: float) -> np.ndarray:
    """Which ``centres`` (n, 2) lie in the view wedge of ``pose`` (x, y, theta): within
    ``view_range`` [m] and with ``|bearing| <= fov / 2`` [rad] (as the perception tests it,
    without angles: ``cos(bearing) >= cos(fov / 2)``)."""
    dx = centres[:, 0] - pose[0]
    dy = centres[:, 1] - pose[1]
    dist = np.hypot(dx, dy)
    along = dx * math.cos(pose[2]) + dy * math.sin(pose[2])
    return (dist <= view_range) & (along >= dist * math.cos(0.5 * fov))


def shadowed(points: np.ndarray, origin: np.ndarray, bodies: np.ndarray | None) -> np.ndarray:
    """Which ``points`` (n, 2) are hidden from ``origin`` (2,) by one of ``bodies`` (k, 3)
    ``(x, y, r)``: farther than the body's centre and within its angular radius
    ``asin(r / d)`` (the perception's occlusion test)."""
    n = points.shape[0]
    if bodies is None or len(bodies) == 0 or n == 0:
        return np.zeros(n, dtype=bool)
    b = np.asarray(bodies, dtype=float).reshape(-1, 3)
    b = b[np.isfinite(b).all(axis=1)]
    rel_p = points - origin[:2]  # (n, 2)
    rel_b = b[:, :2] - origin[:2]  # (k, 2)
    d_p = np.hypot(rel_p[:, 0], rel_p[:, 1])
    d_b = np.hypot(rel_b[:, 0], rel_b[:, 1])
    # rel_p . rel_b > d_p * sqrt(d_b^2 - r^2)  <=>  angle < asin(r / d_b) (origin inside: 0)
    edge = np.sqrt(np.maximum(d_b * d_b - b[:, 2] ** 2, 0.0))
    dot = rel_p @ rel_b.T  # (n, k)
    hidden = (dot > d_p[:, None] * edge[None, :]) & (d_b[None, :] < d_p[:, None])
    return hidden.any(axis=1)


class SeenMap:
    """Cells of the pitch looked at so far in this search.

    :param length: pitch length along x [m], > 0 (the pitch is centred on the origin).
    :param width: pitch width along y [m], > 0.
    :param cell: cell side [m], > 0 (the pitch is covered by ``ceil(length / cell)`` x
        ``ceil(width / cell)`` cells, centred).
    :param fov: full field of view the cells are marked with [rad], in (0, 2 pi].
    :param view_range: range the cells are marked within [m], > 0.
    :param looks: ticks a cell must be in view to count as seen, >= 1.
    :param hide_looks: ticks in the wedge but behind a perceived body after which an unseen cell
        is :attr:`hopeless`, >= 1.
    """

    def __init__(
        self,
        length: float = 14.0,
        width: float = 9.0,
        cell: float = 0.5,
        fov: float = math.radians(90.0),
        view_range: float = 7.0,
        looks: int = 1,
        hide_looks: int = 10,
    ) -> None:
        for name, value, ok, allowed in (
            ("length", length, length > 0, "> 0 m"),
            ("width", width, width > 0, "> 0 m"),
            ("cell", cell, cell > 0, "> 0 m"),
            ("fov", fov, 0 < fov <= 2 * math.pi, "in (0, 2 pi] rad"),
            ("view_range", view_range, view_range > 0, "> 0 m"),
            ("looks", looks, looks >= 1, ">= 1"),
        ):
            if not (math.isfinite(value) and ok):
                raise ValueError(f"seen map {name} must be finite and {allowed}, got {value!r}")
        nx, ny = math.ceil(length / cell - 1e-9), math.ceil(width / cell - 1e-9)
        xs = (np.arange(nx) - 0.5 * (nx - 1)) * cell
        ys = (np.arange(ny) - 0.5 * (ny - 1)) * cell
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        #: (n, 2) cell centres [m], x-major.
        self.centres = np.column_stack((gx.ravel(), gy.ravel()))
        self.shape = (nx, ny)
        self.cell = float(cell)
        self.fov, self.view_range, self.looks = float(fov), float(view_range), int(looks)
        self.hide_looks = int(hide_looks)
        self._z = self.centres[:, 0] + 1j * self.centres[:, 1]
        self._cos_half = math.cos(0.5 * self.fov)
        self.reset()

    @property
    def cell_area(self) -> float:
        return self.cell * self.cell

    @property
    def seen(self) -> np.ndarray:
        """(n,) bool: cells looked at on at least ``looks`` ticks."""
        return self._count >= self.looks

    def reset(self) -> None:
        """Forget everything (a new search: the ball may be anywhere)."""
        self._count = np.zeros(len(self.centres), dtype=np.int32)
        self._hidden = np.zeros(len(self.centres), dtype=np.int32)

    def visible(self, pose: np.ndarray, occluders: np.ndarray | None = None) -> np.ndarray:
        """(n,) bool: cells in view from ``pose`` and not in a perceived body's shadow.

        The same tests as :func:`wedge_mask` and :func:`shadowed`, on complex numbers over the
        cells within range only (the hot path: a handful of numpy calls)."""
        rel = self._z - complex(pose[0], pose[1])
        cam = rel * complex(math.cos(pose[2]), -math.sin(pose[2]))  # camera frame
        dist = np.abs(cam)
        mask = (dist <= self.view_range) & (cam.real >= dist * self._cos_half)
        self._wedge = mask
        if occluders is None or len(occluders) == 0:
            return mask
        b = np.asarray(occluders, dtype=float).reshape(-1, 3)
        rb = (b[:, 0] - pose[0]) + 1j * (b[:, 1] - pose[1])
        d_b = np.abs(rb)
        near = np.isfinite(d_b) & (d_b < self.view_range)
        if not near.any():
            return mask
        rb, d_b, r = rb[near], d_b[near], b[near, 2]
        mask = mask.copy()
        idx = np.flatnonzero(mask)
        rp, d_p = rel[idx], dist[idx]
        edge = np.sqrt(np.maximum(d_b * d_b - r * r, 0.0))
        dot = (rp[:, None] * rb.conj()[None, :]).real
        hidden = ((dot > d_p[:, None] * edge) & (d_b < d_p[:, None])).any(axis=1)
        mask[idx[hidden]] = False
        return mask

    def mark(self, pose: np.ndarray, occluders: np.ndarray | None = None) -> None:
        """One tick of looking from ``pose`` (x, y, theta) past ``occluders`` (k, 3)."""
        vis = self.visible(pose, occluders)
        self._count += vis
        self._hidden += self._wedge > vis

    @property
    def hopeless(self) -> np.ndarray:
        """(n,) bool: unseen cells that were in the wedge but behind a body on ``hide_looks``
        ticks since :meth:`forget_hidden`: not worth turning to again from here (a search
        scoring them would keep turning to them)."""
        return self._hidden >= self.hide_looks

    def forget_hidden(self) -> None:
        """Clear the hidden counts (the robot moves to another view)."""
        self._hidden[:] = 0
