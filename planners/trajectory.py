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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np


@dataclass(frozen=True)
class TrajectoryConfig:
    """Nominal motion used to time a path.

    :ivar nominal_speed: walking speed along segments [m/s], > 0.
    :ivar turn_rate: turning-in-place rate at corners [rad/s], > 0.
    """

    nominal_speed: float = 1.0  # m/s
    turn_rate: float = 1.5  # rad/s

    def __post_init__(self) -> None:
        for name in ("nominal_speed", "turn_rate"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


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
) -> float:
    """Time [s] to walk the whole path at the nominal speed, turning in place at the turn rate."""
    times, _ = path_knots(waypoints, start_heading, config or TrajectoryConfig(), goal_heading)
    return float(times[-1])


def sample_path(
    waypoints: np.ndarray,
    start_heading: float,
    dt: float,
    n_steps: int,
    config: TrajectoryConfig | None = None,
    goal_heading: float | None = None,
    elapsed: float = 0.0,
) -> Reference:
    """Sample the timed path at ``elapsed + k·dt``, k = 0..n_steps (holds the goal after the end).

    :param waypoints: (m, 2) path, e.g. ``Path.waypoints`` [m].
    :param start_heading: heading at the first waypoint [rad].
    :param dt: sampling step [s], > 0 (the paper's MPC uses 0.25 s).
    :param n_steps: number of steps N ≥ 1 (the MPC horizon).
    :param elapsed: time already spent along the path [s], ≥ 0.
    """
    dt = _finite(dt, "dt")
    if dt <= 0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps must be an integer >= 1, got {n_steps!r}")
    elapsed = _finite(elapsed, "elapsed")
    if elapsed < 0:
        raise ValueError(f"elapsed must be >= 0 s, got {elapsed}")
    times, poses = path_knots(waypoints, start_heading, config or TrajectoryConfig(), goal_heading)
    t = elapsed + dt * np.arange(n_steps + 1)
    x = np.column_stack([np.interp(t, times, poses[:, c]) for c in range(3)])
    dx = np.diff(x, axis=0) / dt
    c, s = np.cos(x[:-1, 2]), np.sin(x[:-1, 2])
    u = np.column_stack([c * dx[:, 0] + s * dx[:, 1], -s * dx[:, 0] + c * dx[:, 1], dx[:, 2]])
    return Reference(t, x, u)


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
