"""DAVG planner: active region → visibility graph → augmented-graph search (paper section II)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planners.davg.active_region import active_obstacles
from planners.davg.config import DAVGConfig
from planners.davg.search import augmented_search
from planners.davg.visibility import build_graph, unit
from planners.geometry import regular_polygons, wrap_angle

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
    """Length [m] and total turning [rad] of a polygonal path, zero-length segments skipped."""
    seg = np.diff(np.asarray(waypoints, dtype=float), axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    seg = seg[lens > 0.0]
    headings = np.concatenate([[start_heading], np.arctan2(seg[:, 1], seg[:, 0])])
    if goal_heading is not None:
        headings = np.append(headings, goal_heading)
    turning = float(np.sum(np.abs(wrap_angle(np.diff(headings))))) if headings.size > 1 else 0.0
    return float(lens.sum()), turning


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

    def plan(
        self,
        start: tuple[float, float, float] | np.ndarray,
        goal: tuple[float, float] | tuple[float, float, float] | np.ndarray,
        obstacles: np.ndarray | list = (),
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
        s = _vector(start, "start", (3,))
        g = _vector(goal, "goal", (2, 3))
        obs = _obstacles(obstacles)
        sxy, gxy = s[:2], g[:2]
        theta = float(s[2])
        goal_heading = float(g[2]) if g.size == 3 else None
        if math.hypot(*(gxy - sxy)) <= cfg.tolerance:
            # The S→G direction is round-off here, so only the turn to the goal heading counts.
            waypoints = np.array([sxy, gxy])
            length = math.hypot(*(gxy - sxy))
            turn = 0.0 if goal_heading is None else abs(wrap_angle(goal_heading - theta))
            cost = length + cfg.turn_weight * turn
            return Path(waypoints, cost, length, turn, "trivial", np.zeros(0, dtype=np.intp))
        polys = regular_polygons(obs, cfg.n_sides, cfg.inflation, cfg.phase)
        if cfg.active_region and obs.shape[0]:
            active, _ = active_obstacles(sxy, gxy, polys, cfg.tolerance)
        else:
            active = np.arange(obs.shape[0])
        coming = unit(goal_heading + math.pi) if goal_heading is not None else _dir(gxy, sxy)
        graph = build_graph(
            sxy,
            gxy,
            unit(theta),
            coming,
            polys.subset(active),
            cfg.tolerance,
            cfg.prune_tangents,
        )
        found = augmented_search(graph, theta, goal_heading, cfg.turn_weight)
        if found is None:
            waypoints = np.array([sxy, gxy])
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
        cost = length + cfg.turn_weight * turning
        return Path(waypoints, cost, length, turning, status, active.astype(np.intp))


def _dir(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    d = dst - src
    return d / math.hypot(d[0], d[1])


def _vector(value: object, name: str, sizes: tuple[int, ...]) -> np.ndarray:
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
    return arr


def _obstacles(value: object) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"obstacles must be a (k, 3) array of (x, y, r): {exc}") from None
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"obstacles must have shape (k, 3) of (x, y, r), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("obstacles must be finite (no NaN/inf)")
    if np.any(arr[:, 2] < 0):
        raise ValueError(f"obstacles radius (column 2) must be >= 0, got min {arr[:, 2].min()}")
    return arr
