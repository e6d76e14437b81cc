"""DAVG planner: active region → visibility graph → augmented-graph search (paper section II)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planners.davg.active_region import active_obstacles
from planners.davg.config import DAVGConfig
from planners.davg.lazy import build_lazy_graph
from planners.davg.search import augmented_search
from planners.davg.visibility import build_graph, unit
from planners.geometry import Polygons, regular_polygons, unit_polygon, wrap_angle

_TWO_PI = 2.0 * math.pi
EAGER_MAX_NODES = 200  # graphs with at most this many nodes (S, G, vertices) are built whole

#: Values of :attr:`Path.status`.
STATUSES = ("ok", "start_inside", "goal_inside", "start_and_goal_inside", "unreachable", "trivial")


@dataclass(frozen=True)
class Path:
    """Result of :meth:`DAVGPlanner.plan`.

    :ivar waypoints: (m, 2) path vertices [m], start first, goal last (m ≥ 2).
    :ivar cost: ``length + turn_weight · turning``.
    :ivar length: Σ segment lengths [m].
    :ivar turning: Σ |Δheading| [rad]: start heading → first segment, between segments, and last
        segment → goal heading when the goal has one; each Δ wrapped to (-π, π].
    :ivar status: one of :data:`STATUSES`:

        - ``"ok"``: optimal path, start and goal both free;
        - ``"start_inside"`` / ``"goal_inside"`` / ``"start_and_goal_inside"``: optimal path where
          the first (last) segment is the exit (entry) segment of Fig. 5, which crosses the
          containing obstacle;
        - ``"trivial"``: start and goal coincide (within ``tolerance``); waypoints are
          ``[start, goal]``, turning is the turn from the start heading straight to the goal
          heading (0 without one) and length the (≤ tolerance) distance;
        - ``"unreachable"``: no collision-free path exists (e.g. goal enclosed by overlapping
          obstacles). Fallback: the straight segment ``[start, goal]`` with its length/turning/cost,
          so a tracking controller with collision constraints (cf-MPC) still has a reference.

    :ivar active_obstacles: indices (into the ``obstacles`` argument) of the obstacles the graph was
        built on: the active region's obstacles, or all of them when it is disabled.
    """

    waypoints: np.ndarray
    cost: float
    length: float
    turning: float
    status: str
    active_obstacles: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))

    @property
    def reached(self) -> bool:
        return self.status != "unreachable"


def path_measures(
    waypoints: np.ndarray, start_heading: float, goal_heading: float | None
) -> tuple[float, float]:
    """Length [m] and total turning [rad] of a polygonal path, zero-length segments skipped.

    Plain Python floats: a path has a handful of corners, where numpy calls cost more than maths.
    """
    pts = np.asarray(waypoints, dtype=float).tolist()
    length = 0.0
    turning = 0.0
    prev = start_heading
    x0, y0 = pts[0]
    for x1, y1 in pts[1:]:
        seg = math.hypot(x1 - x0, y1 - y0)
        if seg > 0.0:
            length += seg
            heading = math.atan2(y1 - y0, x1 - x0)
            turning += abs(math.remainder(heading - prev, _TWO_PI))
            prev = heading
        x0, y0 = x1, y1
    if goal_heading is not None:
        turning += abs(math.remainder(goal_heading - prev, _TWO_PI))
    return length, turning


class DAVGPlanner:
    """Dynamic augmented visibility graph planner.

    Exact: returns a minimum of ``length + turn_weight · turning`` over paths whose corners are
    polygon vertices (the optimum over all polygonal paths), identical in cost to the literal
    Algorithms 1–2 (``tests/planners/davg_oracle.py``); the active region and tangent pruning only
    remove what cannot be optimal. Pure numpy plus a :mod:`heapq` A*; no compiled code.
    """

    def __init__(self, config: DAVGConfig | None = None) -> None:
        self.config = DAVGConfig() if config is None else config
        if not isinstance(self.config, DAVGConfig):
            raise ValueError(f"config must be a DAVGConfig, got {type(self.config).__name__}")
        # The shared edge normals depend only on the config.
        self._normals = unit_polygon(self.config.n_sides, float(self.config.phase))[1]

    def plan(
        self,
        start: tuple[float, float, float] | np.ndarray,
        goal: tuple[float, float] | tuple[float, float, float] | np.ndarray,
        obstacles: np.ndarray | list | tuple = (),
    ) -> Path:
        """Plan from pose ``start = (x, y, θ)`` to ``goal = (x, y)`` or ``(x, y, θ)``.

        A start (goal) strictly inside an obstacle leaves (enters) through the closest vertex of the
        containing polygon in the heading direction (the coming direction: opposite the goal
        heading if given, else towards the start); see :mod:`planners.davg.visibility`.

        :param obstacles: (k, 3) circles ``(x, y, r)`` [m], r ≥ 0; empty allowed; overlapping and
            touching circles are fine.
        :raises ValueError: on a wrong shape, NaN/inf, or a negative radius (message names the
            argument).
        """
        cfg = self.config
        sx, sy, theta = _vector(start, "start", (3,))
        g = _vector(goal, "goal", (2, 3))
        obs = _obstacles(obstacles)
        gx, gy = g[0], g[1]
        goal_heading = g[2] if len(g) == 3 else None
        w = cfg.turn_weight
        dist = math.hypot(gx - sx, gy - sy)
        if dist <= cfg.tolerance:
            # The S→G direction is round-off here, so only the turn to the goal heading counts.
            waypoints = np.array([[sx, sy], [gx, gy]])
            turn = 0.0 if goal_heading is None else abs(float(wrap_angle(goal_heading - theta)))
            return Path(waypoints, dist + w * turn, dist, turn, "trivial", _no_obstacles())
        sxy, gxy = np.array([sx, sy]), np.array([gx, gy])
        if cfg.active_region and obs.shape[0]:
            apothems = obs[:, 2] + cfg.inflation
            active, _ = active_obstacles(
                sxy, gxy, obs[:, :2], apothems, self._normals, cfg.tolerance
            )
        else:
            active = np.arange(obs.shape[0])
        if active.size == 0:
            # No obstacle meets the S–G segment (or there are none): the graph would be S, G and
            # the one edge S→G, so skip building and searching it.
            waypoints = np.array([[sx, sy], [gx, gy]])
            length, turning = path_measures(waypoints, theta, goal_heading)
            return Path(waypoints, length + w * turning, length, turning, "ok", _no_obstacles())
        coming = unit(goal_heading + math.pi) if goal_heading is not None else _dir(gxy, sxy)
        polys = self._polygons(obs[active] if active.size < obs.shape[0] else obs)
        # The same graph either way (tests/planners/test_davg_scaling.py): built whole when
        # small, where a few whole-array passes beat per-node calls; else tested node by node
        # as the search expands them, which keeps many bodies from costing O(pairs · bodies).
        small = 2 + polys.count * polys.n_sides <= EAGER_MAX_NODES
        builder = build_graph if small else build_lazy_graph
        graph = builder(sxy, gxy, unit(theta), coming, polys, cfg.tolerance, cfg.prune_tangents)
        found = augmented_search(graph, theta, goal_heading, w)
        if found is None:
            waypoints = np.array([[sx, sy], [gx, gy]])
            status = "unreachable"
        else:
            waypoints = graph.points[found[0]]
            status = {
                (False, False): "ok",
                (True, False): "start_inside",
                (False, True): "goal_inside",
                (True, True): "start_and_goal_inside",
            }[(graph.start_inside, graph.goal_inside)]
        length, turning = path_measures(waypoints, theta, goal_heading)
        cost = length + w * turning
        return Path(waypoints, cost, length, turning, status, active.astype(np.intp))

    def _polygons(self, obs: np.ndarray) -> Polygons:
        """The config's polygons of ``obs`` (the unit polygon is cached by the geometry)."""
        cfg = self.config
        return regular_polygons(obs, cfg.n_sides, cfg.inflation, float(cfg.phase))


def _no_obstacles() -> np.ndarray:
    return np.zeros(0, dtype=np.intp)


def _dir(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    d = dst - src
    return d / math.hypot(d[0], d[1])


def _vector(value: object, name: str, sizes: tuple[int, ...]) -> list[float]:
    """Validated point/pose as Python floats (fast path for sequences of plain numbers)."""
    if isinstance(value, np.ndarray):
        if value.ndim == 1 and value.dtype.kind in "fiu":
            out = [float(v) for v in value.tolist()]
            if len(out) in sizes and all(math.isfinite(v) for v in out):
                return out
    elif isinstance(value, (tuple, list)) and all(isinstance(v, (int, float)) for v in value):
        out = [float(v) for v in value]
        if len(out) in sizes and all(math.isfinite(v) for v in out):
            return out
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of {sizes} numbers: {exc}") from None
    if arr.ndim != 1 or arr.size not in sizes:
        raise ValueError(
            f"{name} must have shape {' or '.join(f'({n},)' for n in sizes)}, got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN/inf), got {arr.tolist()}")
    return arr.tolist()


def _obstacles(value: object) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"obstacles must be a (k, 3) array of (x, y, r): {exc}") from None
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"obstacles must have shape (k, 3) of (x, y, r), got {arr.shape}")
    # One reduction for the common case: the sum is finite iff every entry is, barring overflow
    # of huge finite values, which the exact check below then clears.
    if not math.isfinite(float(arr.sum())) and not np.isfinite(arr).all():
        raise ValueError("obstacles must be finite (no NaN/inf)")
    radius_min = float(arr[:, 2].min())
    if radius_min < 0:
        raise ValueError(f"obstacles radius (column 2) must be >= 0, got min {radius_min}")
    return arr
