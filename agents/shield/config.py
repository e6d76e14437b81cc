"""Settings of the cf-MPC safety shield (:class:`agents.shield.SafetyShield`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from soccer_env.validation import is_int, is_real, unknown_name_error

MEMORY_MODELS = ("track", "baseline")


@dataclass(frozen=True)
class ShieldConfig:
    """Settings of the safety filter. Units in brackets; the reason for each default after it.

    The keep-out circles are the baseline's (:class:`agents.baseline.BaselineConfig`): a body of
    radius ``r`` seen at range ``rho`` becomes a circle of radius ``r + robot radius + margin +
    margin_per_m * rho`` around which the robot's centre must stay, from the same perceived and
    remembered bodies (:mod:`agents.baseline.obstacles`).

    :ivar horizon: ``N``, prediction steps of the filter QP, >= 2. With ``dt`` it must cover a
        stop from full speed: 2.0 m/s at 1.5 m/s^2 takes 1.33 s, so 8 x 0.2 s = 1.6 s.
    :ivar dt: step of the filter's discrete model [s], in (0, 1]. 0.2 s: the chord between two
        samples at 2 m/s cuts ~3 cm into a 0.7 m circle, inside the margin.
    :ivar margin: added to ``body radius + robot radius`` [m], >= 0.
    :ivar margin_per_m: added per metre of range to the body [m/m], >= 0. With ``margin`` the
        1.5 sigma of what the default perception gets wrong about a body's place at range rho,
        0.055 + 0.045 rho (derived in :class:`agents.baseline.BaselineConfig`): ~0.09 m beside
        the robot, 0.19 m at 3 m. On 25 validation instances of the five families with bodies
        near the path it gave 0.56 collisions per episode against 0.72 for the baseline's flat
        0.10 m and 0.80 for a flat 0.15 m, with fewer QP failures (1.0 against 2.4 per episode).
    :ivar obstacle_range: bodies farther than this are ignored [m], > 0 (baseline: 6 m).
    :ivar moving_inflation: a body perceived moving at speed ``s`` (capped at 2 m/s) gets its
        keep-out radius grown by ``s * moving_inflation`` [s], >= 0 (the QP's circles stand
        still over the horizon).
    :ivar memory: how long a body that left the camera's view stays an obstacle [s], >= 0
        (baseline: 3 s; without it a body beside the robot is forgotten as it passes).
    :ivar memory_moving: memory of a body seen moving [s], >= 0 (baseline: 0.5 s).
    :ivar memory_stale: a body the perception reports from its own memory (age > 0, velocity 0)
        is remembered from when it was last seen, with the speed and memory length of the
        sighting it continues (``BaselineConfig.memory_stale``), so ``moving_inflation`` still
        applies to a body that walked out of view; off: a standing phantom for ``memory``.
    :ivar memory_model: ``"baseline"`` (default): the baseline's
        :class:`~agents.baseline.obstacles.ObstacleMemory` with ``memory``, ``memory_moving``,
        ``memory_stale``; ``"track"`` (option, session 7):
        :class:`~agents.shield.memory.TrackMemory`, one track per body, standing bodies kept
        ``track_static_memory`` out of view, walking ones moved on at their velocity and
        entered as moving circles (``velocity_horizon``).
        The session-7 replays found most shielded contacts with bodies beside or behind the
        robot that the baseline memory had forgotten, but on 40 `train` episodes per
        controller the track memory did not lower the collisions and cost success (SAC with
        the escape 0.80 -> 0.75; the chaser with the escape 0.62 -> 1.25 collisions per
        episode): kept off.
    :ivar track_static_memory: how long a standing body out of view stays a track [s], >= 0.
        The shielded chaser lingered 10-30 s beside standing bodies in ``static_clutter`` (with
        10 s it lost them and touched them again); a standing body does not go anywhere, and a
        track whose place comes back into view with nothing there is dropped, so a memory
        longer than the episodes (40 s) costs little.
    :ivar track_moving_memory: how long a walking body out of view stays a track [s], >= 0. At
        1.2 m/s a body walks 1.8 m in 1.5 s: beyond that its place is a guess.
    :ivar track_predict: a walking track moves on at its last velocity for at most this long
        [s], >= 0, then stands (constant velocity is wrong for turning bodies).
    :ivar track_static_growth: radius growth of a standing track per second out of view [m/s],
        >= 0: the robot's own pose estimate drifts (0.08-0.10 m over seconds near walls).
    :ivar track_moving_growth: radius growth of a walking track per second out of view [m/s],
        >= 0: its velocity is known to ~0.15 m/s per axis and it may turn.
    :ivar track_max_growth: cap of a track's radius growth [m], >= 0 (a circle grown without
        bound would shut the robot in).
    :ivar velocity_horizon: moving keep-out circles [s], >= 0: a body perceived (or tracked)
        walking faster than 0.5 m/s has its circle moved on at its velocity over the fast
        check's samples and the QP's rows (``planners.mpc`` moving circles), for at most this
        long; 0: circles stand still over the horizon (before session 7).
    :ivar blind_speed: backwards speed cap [m/s], >= 0, or None (off). The camera sees a 90
        degree cone ahead: a body behind the robot that was never in it is in no memory, and
        half of the shielded SAC policy's contacts with unperceived bodies came while it
        walked backwards. Off: 0.15 m/s doubled its time to the ball (docs/shield.md).
    :ivar escape_push: on a QP failure (OSQP's iteration limit, nearly always a robot already
        inside a circle) a third fallback candidate beside the proposal and a stop: the
        proposal with its velocity components into the circles within ``escape_band`` removed,
        plus ``escape_push`` [1/s], > 0, x the depth out of each circle the robot is in (2/s:
        5 cm inside gives 0.1 m/s out); the safest of the three applies. None: proposal or stop
        (before session 7: a stop leaves the robot inside the circle, and the wrapped
        controller pushes it back in; 25 such stops in one ``static_clutter`` episode).
    :ivar escape_band: circles nearer than this [m] (edge to robot centre) take part in the
        escape, >= 0: a robot sliding along a circle's edge may keep sliding, not turn into it.
    :ivar first_weight: weight of the deviation of the command applied now, ``u_0`` [-], > 0.
    :ivar recovery_weight: weight of the deviation of ``u_1..u_{N-1}`` [-], >= 0; small, so the
        rest of the horizon is free to brake or swerve (the backup trajectory of a predictive
        safety filter) and only ``u_0`` is pulled to the proposal.
    :ivar axis_weight: per-axis weight of a deviation ``(vx, vy, omega)`` [(s/m)^2, (s/m)^2,
        (s/rad)^2], each > 0. The forward speed is the cheapest to change: a turn and a sideways
        step change the proposal's direction, which the wrapped policy did not ask for.
    :ivar rho: slack weight of the keep-out rows [1/m^2], > 0. High (1e4): a row is violated only
        where no command keeps clear (noise put the estimate inside the circle); the slack keeps
        the QP feasible, so the filter never switches mode.
    :ivar pass_tolerance: the proposal passes unchanged when the filtered ``u_0`` is within this
        of it on every axis [m/s, rad/s], >= 0 (OSQP's solution is accurate to ~1e-4 here).
    :ivar walls: half extents ``(x, y)`` of the walled area [m], each > 0, or None (no walls).
        The env's default pitch: 14 x 9 m plus a 1 m run-off border gives (8.0, 5.5); the env's
        info does not publish the pitch, so a different field needs its own value. Each wall
        nearer than ``wall_range`` becomes one more keep-out row: a circle so large (radius
        ``WALL_RADIUS``) that its tangent plane facing the robot is the wall's line moved in by
        robot radius + margin, so walls enter the same QP rows as bodies.
    :ivar wall_margin: the robot's centre keeps ``robot radius + wall_margin`` from a wall
        [m], >= 0. Larger than ``margin``: the wall's place rests on the robot's own pose
        estimate, which under the default perception was 0.08-0.10 m off for seconds at a time
        on validation episodes (a body's relative place shares most of that error; a wall's
        does not).
    :ivar wall_range: walls farther than this from the robot centre are left out [m], > 0
        (a stop from 2 m/s needs 1.33 m).
    :ivar max_obstacles: obstacle slots of the QP (the nearest are kept), >= 1.
    :ivar osqp_eps: OSQP absolute and relative tolerance [-], > 0.
    :ivar osqp_max_iter: OSQP iteration limit per tick, >= 1 (past it: the fallback).
    """

    horizon: int = 8
    dt: float = 0.2  # s
    margin: float = 0.055  # m
    margin_per_m: float = 0.045  # m/m
    obstacle_range: float = 6.0  # m
    moving_inflation: float = 0.5  # s
    memory: float = 3.0  # s
    memory_moving: float = 0.5  # s
    memory_stale: bool = False
    memory_model: str = "baseline"
    track_static_memory: float = 60.0  # s
    track_moving_memory: float = 1.5  # s
    track_predict: float = 1.0  # s
    track_static_growth: float = 0.02  # m/s
    track_moving_growth: float = 0.2  # m/s
    track_max_growth: float = 0.2  # m
    velocity_horizon: float = 1.0  # s
    blind_speed: float | None = None  # m/s
    escape_push: float | None = 2.0  # 1/s
    escape_band: float = 0.05  # m
    first_weight: float = 1.0
    recovery_weight: float = 0.1
    axis_weight: tuple[float, float, float] = (1.0, 4.0, 0.25)
    rho: float = 1.0e3  # 1/m^2
    pass_tolerance: float = 0.02  # m/s, rad/s
    walls: tuple[float, float] | None = (8.0, 5.5)  # m
    wall_margin: float = 0.2  # m
    wall_range: float = 2.5  # m
    max_obstacles: int = 8
    osqp_eps: float = 1.0e-3
    osqp_max_iter: int = 1000

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("horizon", 2, 100),
            ("max_obstacles", 1, 64),
            ("osqp_max_iter", 1, 10**6),
        ):
            v = getattr(self, name)
            if not (is_int(v) and lo <= v <= hi):
                raise ValueError(f"shield {name} must be an integer in [{lo}, {hi}], got {v!r}")
        positive = ("dt", "obstacle_range", "first_weight", "rho", "osqp_eps", "wall_range")
        non_negative = (
            "margin",
            "margin_per_m",
            "moving_inflation",
            "wall_margin",
            "memory",
            "memory_moving",
            "recovery_weight",
            "pass_tolerance",
            "track_static_memory",
            "track_moving_memory",
            "track_predict",
            "track_static_growth",
            "track_moving_growth",
            "track_max_growth",
            "velocity_horizon",
            "escape_band",
        )
        for name in (*positive, *non_negative):
            v = getattr(self, name)
            ok = is_real(v) and math.isfinite(v) and (v > 0 if name in positive else v >= 0)
            if not ok:
                allowed = "> 0" if name in positive else ">= 0"
                raise ValueError(f"shield {name} must be a finite number {allowed}, got {v!r}")
        if not self.dt <= 1.0:
            raise ValueError(f"shield dt must be in (0, 1] s, got {self.dt!r}")
        w = self.axis_weight
        if not (
            isinstance(w, tuple | list)
            and len(w) == 3
            and all(is_real(x) and math.isfinite(x) and x > 0 for x in w)
        ):
            raise ValueError(f"shield axis_weight must be 3 finite numbers > 0, got {w!r}")
        object.__setattr__(self, "axis_weight", tuple(float(x) for x in w))
        e = self.escape_push
        if e is not None and not (is_real(e) and math.isfinite(e) and e > 0):
            raise ValueError(f"shield escape_push must be None or a finite number > 0, got {e!r}")
        b = self.blind_speed
        if b is not None and not (is_real(b) and math.isfinite(b) and b >= 0):
            raise ValueError(f"shield blind_speed must be None or a finite number >= 0, got {b!r}")
        if self.memory_model not in MEMORY_MODELS:
            raise ValueError(
                f"shield memory_model must be one of {MEMORY_MODELS}, got {self.memory_model!r}"
            )
        if not isinstance(self.memory_stale, bool):
            raise ValueError(f"shield memory_stale must be a bool, got {self.memory_stale!r}")
        h = self.walls
        if h is not None:
            if not (
                isinstance(h, tuple | list)
                and len(h) == 2
                and all(is_real(x) and math.isfinite(x) and x > 0 for x in h)
            ):
                raise ValueError(f"shield walls must be None or 2 finite numbers > 0 m, got {h!r}")
            object.__setattr__(self, "walls", (float(h[0]), float(h[1])))

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> ShieldConfig:
        """A config from a dict; an unknown key is rejected with the closest valid name."""
        names = [f.name for f in dataclasses.fields(cls)]
        for key in values:
            if key not in names:
                raise unknown_name_error("shield option", key, names)
        return cls(**values)
