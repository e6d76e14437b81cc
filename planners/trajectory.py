"""Time-stamped reference from a DAVG path: the paper's linear interpolation (sections I, III).

The robot turns in place at each corner at ``turn_rate``, then walks the segment facing along it at
``nominal_speed``; at the end it turns in place to the goal heading if one is given, then holds the
goal. The pose is linear in time between these knots (C0, as in the paper), and the reference is
that pose sampled every ``dt``.

Headings in the reference are **unwrapped**: each turn is the wrapped Δ ∈ (-π, π] added to the
previous heading, so θ is continuous along the reference (it may leave (-π, π]); the MPC should
compare headings through a wrapped difference or use this continuous value directly.

Inputs are body-frame ``(vx, vy, ω)`` defined from consecutive samples so that the discrete humanoid
model of section III-A, ``X_{k+1} = X_k + R(θ_k) [vx, vy, ω]ᵀ dt``, reproduces the states from the
inputs exactly (up to round-off). Over a step that contains a corner the input is the chord, so
``vy`` may be non-zero there.

**Speed profile** (``TrajectoryConfig.speed_profile``, off by default; then everything above holds
unchanged). The robot walks the polyline at up to ``max_speed`` and speeds up and slows down at
``max_accel`` (a trapezoid per segment, from a forward pass and a backward pass over the vertex
speeds), starting at ``start_speed``:

* a corner turning by more than ``walk_turn`` is turned on the spot (the paper's model: speed 0
  there, then ``|Δ| / turn_rate`` of turning);
* a gentler corner is turned while walking through it, the heading ramping at ``turn_rate`` over
  a window centred on the corner. The motion then deviates from the heading by up to ``|Δ|/2``,
  so the corner speed is at most ``lateral_speed / sin(|Δ|/2)`` (the sideways component within
  the robot's ``vy`` limit) and at most ``turn_rate · L / |Δ|`` (the turn fits in either
  neighbouring segment of length ``L``): the turn's cost in time, as the AVG's turn weight;
* at the start the robot walks at ``start_speed`` along its heading: it walks through up to
  ``walk_turn * min(1, start_speed / lateral_speed)`` of the first turn (a standing robot turns
  on the spot first, a walking one carries its speed; continuous in ``start_speed`` except
  where that angle meets the turn, where the start speed drops by at most ``lateral_speed``);
* ``speed_limits`` caps the speed at given waypoints (e.g. near bodies), ``segment_limits``
  along whole segments (e.g. the last stretch to a contested ball), and the goal is reached
  at rest (no overshoot).

Positions are then quadratic in time within each phase (C1 along the path, except at on-the-spot
corners where the speed is 0), headings still piecewise linear; inputs are defined as above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from planners.speed_profile import SpeedProfile


@dataclass(frozen=True)
class TrajectoryConfig:
    """Nominal motion used to time a path.

    :ivar nominal_speed: walking speed along segments [m/s], > 0 (without the profile).
    :ivar turn_rate: turning rate at corners [rad/s], > 0 (in place; with the profile also
        while walking through a gentle corner).
    :ivar speed_profile: time the path with the speed profile (module docstring) instead of
        the constant ``nominal_speed``.
    :ivar max_speed: profile: top speed on clear straight segments [m/s], > 0 (the robot's
        ``vx_max``).
    :ivar max_accel: profile: acceleration and deceleration along the path [m/s^2], > 0 (the
        robot's ``ax_max``).
    :ivar lateral_speed: profile: sideways speed allowed while turning through a corner
        [m/s], > 0 (the robot's ``vy_max``).
    :ivar walk_turn: profile: corners turning by more than this are turned on the spot [rad],
        in [0, pi].
    """

    nominal_speed: float = 1.0  # m/s
    turn_rate: float = 1.5  # rad/s
    speed_profile: bool = False
    max_speed: float = 2.0  # m/s
    max_accel: float = 1.5  # m/s^2
    lateral_speed: float = 0.6  # m/s
    walk_turn: float = math.pi / 2  # rad

    def __post_init__(self) -> None:
        for name in ("nominal_speed", "turn_rate", "max_speed", "max_accel", "lateral_speed"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        if not isinstance(self.speed_profile, bool):
            raise ValueError(f"speed_profile must be a bool, got {self.speed_profile!r}")
        w = self.walk_turn
        if not isinstance(w, (int, float)) or not 0.0 <= w <= math.pi:
            raise ValueError(f"walk_turn must be in [0, pi] rad, got {w!r}")

    @property
    def top_speed(self) -> float:
        """The fastest the reference walks [m/s]: ``max_speed`` with the profile, else
        ``nominal_speed``."""
        return self.max_speed if self.speed_profile else self.nominal_speed


@dataclass(frozen=True)
class Reference:
    """Sampled reference: ``t`` (n+1,) [s], ``x`` (n+1, 3) states (x, y, θ) [m, m, rad] with θ
    unwrapped, ``u`` (n, 3) body-frame inputs (vx, vy, ω) [m/s, m/s, rad/s]."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray


def path_knots(
    waypoints: np.ndarray,
    start_heading: float,
    config: TrajectoryConfig,
    goal_heading: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Knot times (M,) [s] and poses (M, 3) of the piecewise-linear timed path."""
    pts = _waypoints(waypoints)
    theta = _finite(start_heading, "start_heading")
    times, poses = [0.0], [(pts[0, 0], pts[0, 1], theta)]
    t = 0.0

    def turn_to(target: float) -> None:
        nonlocal t, theta
        delta = math.remainder(target - theta, 2.0 * math.pi)
        if delta == -math.pi:  # keep the convention Δ ∈ (-π, π]
            delta = math.pi
        if delta != 0.0:
            theta += delta
            t += abs(delta) / config.turn_rate
            times.append(t)
            poses.append((poses[-1][0], poses[-1][1], theta))

    for p, q in pairwise(pts):
        dx, dy = q[0] - p[0], q[1] - p[1]
        length = math.hypot(dx, dy)
        if length == 0.0:
            continue
        turn_to(math.atan2(dy, dx))
        t += length / config.nominal_speed
        times.append(t)
        poses.append((q[0], q[1], theta))
    if goal_heading is not None:
        turn_to(_finite(goal_heading, "goal_heading"))
    return np.asarray(times), np.asarray(poses, dtype=float)


def path_duration(
    waypoints: np.ndarray,
    start_heading: float,
    config: TrajectoryConfig | None = None,
    goal_heading: float | None = None,
    start_speed: float = 0.0,
    speed_limits: np.ndarray | None = None,
    segment_limits: np.ndarray | None = None,
) -> float:
    """Time [s] to walk the whole path at the nominal speed, turning in place at the turn rate
    (with ``config.speed_profile``: along the profile, ``start_speed`` and ``speed_limits`` as
    in :func:`sample_path`, and ``segment_limits``)."""
    cfg = config or TrajectoryConfig()
    if cfg.speed_profile:
        prof = _profile(
            waypoints, start_heading, cfg, goal_heading, start_speed, speed_limits, segment_limits
        )
        return prof.duration
    times, _ = path_knots(waypoints, start_heading, cfg, goal_heading)
    return float(times[-1])


def sample_path(
    waypoints: np.ndarray,
    start_heading: float,
    dt: float,
    n_steps: int,
    config: TrajectoryConfig | None = None,
    goal_heading: float | None = None,
    elapsed: float = 0.0,
    start_speed: float = 0.0,
    speed_limits: np.ndarray | None = None,
    segment_limits: np.ndarray | None = None,
) -> Reference:
    """Sample the timed path at ``elapsed + k·dt``, k = 0..n_steps (holds the goal after the end).

    :param waypoints: (m, 2) path, e.g. ``Path.waypoints`` [m].
    :param start_heading: heading at the first waypoint [rad].
    :param dt: sampling step [s], > 0 (the paper's MPC uses 0.25 s).
    :param n_steps: number of steps N ≥ 1 (the MPC horizon).
    :param elapsed: time already spent along the path [s], ≥ 0.
    :param start_speed: profile only: forward speed at the start [m/s] (negative: 0).
    :param speed_limits: profile only: (m,) speed caps at the waypoints [m/s], > 0 (``inf``: no
        cap).
    :param segment_limits: profile only: (m - 1,) speed caps along the segments [m/s], > 0.
    """
    dt = _finite(dt, "dt")
    if dt <= 0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    elapsed = _finite(elapsed, "elapsed")
    if elapsed < 0:
        raise ValueError(f"elapsed must be >= 0 s, got {elapsed}")
    cfg = config or TrajectoryConfig()
    t = elapsed + dt * np.arange(n_steps + 1)
    if cfg.speed_profile:
        prof = _profile(
            waypoints,
            start_heading,
            cfg,
            goal_heading,
            start_speed,
            speed_limits,
            segment_limits,
            until=float(t[-1]),
        )
        x = prof.sample(t)
    else:
        times, poses = path_knots(waypoints, start_heading, cfg, goal_heading)
        x = np.column_stack([np.interp(t, times, poses[:, c]) for c in range(3)])
    dx = (x[1:] - x[:-1]) / dt
    th = x[:-1, 2]
    c, s = np.cos(th), np.sin(th)
    u = np.empty_like(dx)
    u[:, 0] = c * dx[:, 0] + s * dx[:, 1]
    u[:, 1] = c * dx[:, 1] - s * dx[:, 0]
    u[:, 2] = dx[:, 2]
    return Reference(t, x, u)


def _profile(
    waypoints: object,
    start_heading: object,
    cfg: TrajectoryConfig,
    goal_heading: float | None,
    start_speed: object,
    speed_limits: np.ndarray | None,
    segment_limits: np.ndarray | None,
    until: float = math.inf,
) -> SpeedProfile:
    """The checked inputs' :class:`~planners.speed_profile.SpeedProfile`."""
    pts = _waypoints(waypoints)
    m = len(pts)
    return SpeedProfile(
        pts,
        _finite(start_heading, "start_heading"),
        cfg,
        None if goal_heading is None else _finite(goal_heading, "goal_heading"),
        max(0.0, _finite(start_speed, "start_speed")),
        _limits(speed_limits, m, "speed_limits") or [math.inf] * m,
        _limits(segment_limits, m - 1, "segment_limits"),
        until,
    )


def _limits(value: object, n: int, name: str) -> list[float] | None:
    if value is None:
        return None
    out = np.asarray(value, dtype=float).ravel().tolist()
    if len(out) != n or not all(c > 0.0 for c in out):  # NaN fails too
        raise ValueError(f"{name} must be ({n},) speeds > 0 m/s, got {value!r}")
    return out


def _finite(value: object, name: str) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return out


def _waypoints(value: object) -> np.ndarray:
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("waypoints must be an (m, 2) array") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 1:
        raise ValueError(f"waypoints must have shape (m, 2) with m >= 1, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("waypoints must be finite (no NaN/inf)")
    return pts
