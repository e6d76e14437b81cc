"""Configuration of the DAVG + trajectory + cf-MPC baseline controller."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from numbers import Real

from agents.baseline.search import SEARCH_POINTS
from planners.davg import DAVGConfig
from planners.mpc import MPCConfig
from planners.trajectory import TrajectoryConfig

REPLAN_POLICIES = ("every_tick", "on_invalidation")
MPC_KINDS = ("linear", "nonlinear")


@dataclass(frozen=True)
class BaselineConfig:
    """Settings of :class:`agents.baseline.DAVGMPCController`.

    The planner/tracker defaults are the paper's where it gives them (MPC N = 10, dt = 0.25 s;
    DAVG N_arc = 10, Table I); the margins and the replanning policy are ours.

    :ivar mpc_kind: ``"linear"`` (LMPC, section III-C) or ``"nonlinear"`` (NMPC, III-B).
    :ivar margin: added to ``body radius + robot radius`` for the MPC keep-out circles [m], >= 0.
    :ivar plan_inflation: extra radius DAVG plans around on top of the keep-out circle [m], >= 0:
        keeps the reference off the MPC constraint boundary so the slack stays unused when
        tracking is good.
    :ivar obstacle_range: perceived bodies farther than this are ignored [m], > 0.
    :ivar replan: ``"every_tick"`` (the paper: DAVG each control tick) or ``"on_invalidation"``
        (keep the path while the goal, the obstacles and the robot stay consistent with it).
    :ivar goal_tolerance: on_invalidation: replan when the goal moved more than this [m], > 0.
    :ivar deviation_tolerance: on_invalidation: replan when the robot is this far off the
        path [m], > 0.
    :ivar max_path_age: on_invalidation: replan at least this often [s], > 0.
    :ivar search_points: where to look while the ball has never been seen, visited in turn with
        a full turn on the spot at each (:mod:`agents.baseline.search`) [m]; walked to with the
        same pipeline, so the search avoids obstacles too.
    :ivar search_omega: turn rate on the spot at a search point [rad/s], > 0.
    :ivar memory: how long bodies that left the camera's view stay obstacles [s], >= 0 (0: off);
        see :class:`agents.baseline.obstacles.ObstacleMemory`.
    :ivar camera_fov: the camera's full field of view, for the memory [rad], in (0, 2 pi];
        ``None``: the env's, from ``info["robot"]["camera"]`` (90 degrees if the info has none).
        The memory forgets a body whose place is in view within ``min(obstacle_range, camera
        max_range)`` but undetected.
    :ivar kick: request a kick when at the ball.
    :ivar mpc: the tracker's settings; ``None``: defaults with ``max_obstacles`` 4 (LMPC) or 8
        (NMPC) nearest keep-out circles as the MPC's collision constraints.
    """

    mpc_kind: str = "linear"
    margin: float = 0.10  # m
    plan_inflation: float = 0.05  # m
    obstacle_range: float = 6.0  # m
    replan: str = "every_tick"
    goal_tolerance: float = 0.15  # m
    deviation_tolerance: float = 0.25  # m
    max_path_age: float = 0.5  # s
    search_points: tuple[tuple[float, float], ...] = SEARCH_POINTS  # m
    search_omega: float = 1.5  # rad/s
    memory: float = 3.0  # s
    camera_fov: float | None = None  # rad; None: info["robot"]["camera"]["fov"]
    kick: bool = False
    davg: DAVGConfig = field(default_factory=lambda: DAVGConfig(n_sides=10, turn_weight=0.5))
    trajectory: TrajectoryConfig = field(
        default_factory=lambda: TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5)
    )
    # None: MPCConfig(max_obstacles=4) for the LMPC, 8 for the NMPC. The LMPC's 4 nearest
    # keep-out circles are its collision constraints (DAVG plans around all of them): on the
    # 840-episode report its records were identical to 8 slots, and with 8 perceived bodies its
    # QP takes 0.28 instead of 0.32 ms. The NMPC with 4 slots collided 2 more times in 20
    # paper_fig10 episodes, so it keeps 8.
    mpc: MPCConfig | None = None

    def __post_init__(self) -> None:
        if self.mpc_kind not in MPC_KINDS:
            raise ValueError(f"mpc_kind must be one of {MPC_KINDS}, got {self.mpc_kind!r}")
        if self.replan not in REPLAN_POLICIES:
            raise ValueError(f"replan must be one of {REPLAN_POLICIES}, got {self.replan!r}")
        for name, lo_open in (
            ("margin", False),
            ("plan_inflation", False),
            ("search_omega", True),
            ("memory", False),
            ("obstacle_range", True),
            ("goal_tolerance", True),
            ("deviation_tolerance", True),
            ("max_path_age", True),
        ):
            v = getattr(self, name)
            ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            if not ok or (v <= 0 if lo_open else v < 0):
                bound = "> 0" if lo_open else ">= 0"
                raise ValueError(f"{name} must be a finite number {bound}, got {v!r}")
        fov = self.camera_fov
        if fov is not None and not (
            isinstance(fov, Real) and not isinstance(fov, bool) and 0 < fov <= 2 * math.pi
        ):
            raise ValueError(f"camera_fov must be None or in (0, 2 pi] rad, got {fov!r}")
        sp = self.search_points
        ok = len(sp) > 0 and all(
            len(p) == 2 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in p)
            for p in sp
        )
        if not ok:
            raise ValueError(f"search_points must be finite (x, y) pairs [m], got {sp!r}")
        object.__setattr__(self, "search_points", tuple((float(x), float(y)) for x, y in sp))
        if not isinstance(self.kick, bool):
            raise ValueError(f"kick must be a bool, got {self.kick!r}")
        if self.mpc is not None and not isinstance(self.mpc, MPCConfig):
            raise ValueError(f"mpc must be an MPCConfig or None, got {self.mpc!r}")
        for name, cls in (
            ("davg", DAVGConfig),
            ("trajectory", TrajectoryConfig),
        ):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"{name} must be a {cls.__name__}, got {getattr(self, name)!r}")

    @property
    def mpc_config(self) -> MPCConfig:
        """``mpc``, or the default for ``mpc_kind`` when it is None (resolved on use, so
        ``dataclasses.replace(cfg, mpc_kind=...)`` picks the right default)."""
        if self.mpc is not None:
            return self.mpc
        return MPCConfig(max_obstacles=4 if self.mpc_kind == "linear" else 8)
