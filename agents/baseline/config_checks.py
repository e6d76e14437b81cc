"""Argument checks of :class:`agents.baseline.config.BaselineConfig` (its ``__post_init__``)."""

from __future__ import annotations

import math
from numbers import Real
from typing import TYPE_CHECKING

from planners.davg import DAVGConfig
from planners.mpc import MPCConfig
from planners.trajectory import TrajectoryConfig

if TYPE_CHECKING:
    from agents.baseline.config import BaselineConfig

REPLAN_POLICIES = ("every_tick", "on_invalidation")
MPC_KINDS = ("linear", "nonlinear")
SEARCH_KINDS = ("active", "pattern")


def check_config(cfg: BaselineConfig) -> None:
    """Raise ValueError naming the first bad field of the BaselineConfig ``cfg``; normalise
    ``search_points`` and ``walls`` to float tuples."""
    if cfg.mpc_kind not in MPC_KINDS:
        raise ValueError(f"mpc_kind must be one of {MPC_KINDS}, got {cfg.mpc_kind!r}")
    if cfg.replan not in REPLAN_POLICIES:
        raise ValueError(f"replan must be one of {REPLAN_POLICIES}, got {cfg.replan!r}")
    if cfg.search not in SEARCH_KINDS:
        raise ValueError(f"search must be one of {SEARCH_KINDS}, got {cfg.search!r}")
    for name in ("search_looks", "search_headings"):
        v = getattr(cfg, name)
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    for name, lo_open in (
        ("margin", False),
        ("margin_per_m", False),
        ("plan_inflation", False),
        ("search_omega", True),
        ("search_cell", True),
        ("search_edge", False),
        ("search_range_margin", False),
        ("search_spacing", True),
        ("search_overhead", True),
        ("search_hysteresis", False),
        ("search_period", True),
        ("memory", False),
        ("memory_moving", False),
        ("obstacle_range", True),
        ("goal_tolerance", True),
        ("deviation_tolerance", True),
        ("max_path_age", True),
        ("near_speed", True),
        ("near_distance", True),
        ("moving_lookahead", False),
        ("contest_distance", False),
        ("contest_speed", True),
        ("ball_window", True),
        ("ball_min_speed", False),
        ("free_side_gap", False),
        ("spin_guard", False),
        ("switch_cost", False),
        ("predict_horizon", False),
        ("speed_margin", False),
        ("wall_margin", False),
        ("wall_range", True),
        ("inside_push", False),
        ("moving_circles", False),
        ("bump_retreat", False),
        ("bump_distance", True),
        ("bump_margin", False),
    ):
        v = getattr(cfg, name)
        if not _number(v) or (v <= 0 if lo_open else v < 0):
            bound = "> 0" if lo_open else ">= 0"
            raise ValueError(f"{name} must be a finite number {bound}, got {v!r}")
    tr = cfg.search_turn_rate
    if tr is not None and not (_number(tr) and tr > 0):
        raise ValueError(f"search_turn_rate must be None or a finite number > 0, got {tr!r}")
    fov = cfg.camera_fov
    if fov is not None and not (
        isinstance(fov, Real) and not isinstance(fov, bool) and 0 < fov <= 2 * math.pi
    ):
        raise ValueError(f"camera_fov must be None or in (0, 2 pi] rad, got {fov!r}")
    sp = cfg.search_points
    ok = len(sp) > 0 and all(
        len(p) == 2 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in p) for p in sp
    )
    if not ok:
        raise ValueError(f"search_points must be finite (x, y) pairs [m], got {sp!r}")
    object.__setattr__(cfg, "search_points", tuple((float(x), float(y)) for x, y in sp))
    if not isinstance(cfg.search_walk, bool):
        raise ValueError(f"search_walk must be a bool, got {cfg.search_walk!r}")
    if not isinstance(cfg.search_occlusion, bool):
        raise ValueError(f"search_occlusion must be a bool, got {cfg.search_occlusion!r}")
    if not isinstance(cfg.free_side_wait, bool):
        raise ValueError(f"free_side_wait must be a bool, got {cfg.free_side_wait!r}")
    if not isinstance(cfg.bump_sideways, bool):
        raise ValueError(f"bump_sideways must be a bool, got {cfg.bump_sideways!r}")
    if not isinstance(cfg.free_side, bool):
        raise ValueError(f"free_side must be a bool, got {cfg.free_side!r}")
    if not isinstance(cfg.ball_predict, bool):
        raise ValueError(f"ball_predict must be a bool, got {cfg.ball_predict!r}")
    if not isinstance(cfg.memory_stale, bool):
        raise ValueError(f"memory_stale must be a bool, got {cfg.memory_stale!r}")
    if not isinstance(cfg.memory_predict, bool):
        raise ValueError(f"memory_predict must be a bool, got {cfg.memory_predict!r}")
    w = cfg.walls
    if w is not None:
        if len(w) != 2 or not all(_number(v) and v > 0 for v in w):
            raise ValueError(f"walls must be None or two numbers > 0 [m], got {w!r}")
        object.__setattr__(cfg, "walls", (float(w[0]), float(w[1])))
    if not isinstance(cfg.kick, bool):
        raise ValueError(f"kick must be a bool, got {cfg.kick!r}")
    if cfg.mpc is not None and not isinstance(cfg.mpc, MPCConfig):
        raise ValueError(f"mpc must be an MPCConfig or None, got {cfg.mpc!r}")
    for name, cls in (
        ("davg", DAVGConfig),
        ("trajectory", TrajectoryConfig),
    ):
        if not isinstance(getattr(cfg, name), cls):
            raise ValueError(f"{name} must be a {cls.__name__}, got {getattr(cfg, name)!r}")


def _number(v: object) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
