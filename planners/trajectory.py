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
        prof = _Profile(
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
        prof = _Profile(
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


def vertex_speeds(
    pts: list[list[float]],
    start_heading: float,
    cfg: TrajectoryConfig,
    start_speed: float,
    caps: list[float],
    seg_caps: list[float] | None = None,
) -> tuple[list[list[float]], list[float], list[float], list[bool], list[float], list[float]]:
    """The speed profile's vertex speeds (module docstring) in plain Python floats (a path has
    a handful of vertices: numpy's per-call overhead would dominate).

    :param pts: (m, 2) waypoints; a repeated waypoint is dropped.
    :param caps: (m,) speed caps at the waypoints [m/s] (``inf``: none).
    :param seg_caps: (m - 1,) speed caps along the segments [m/s] (None: none).
    :returns: the kept waypoints (m', 2), segment lengths (n = m' - 1), the wrapped turn before
        each segment [rad] (the first from ``start_heading``), whether it is turned on the spot,
        the (n + 1) vertex speeds [m/s] after the forward and backward passes, and the (n)
        segments' top speeds [m/s].
    """
    kept, kept_caps, length, phi, top = [pts[0]], [caps[0]], [], [], []
    seg_caps = [math.inf] * (len(pts) - 1) if seg_caps is None else seg_caps
    for q, cap, seg_cap in zip(pts[1:], caps[1:], seg_caps, strict=True):
        p = kept[-1]
        dx, dy = q[0] - p[0], q[1] - p[1]
        seg_length = math.hypot(dx, dy)
        if seg_length > 0.0:
            kept.append(q)
            kept_caps.append(cap)
            length.append(seg_length)
            phi.append(math.atan2(dy, dx))
            top.append(min(cfg.max_speed, seg_cap))
    n = len(length)
    two_pi, lat, walk = 2.0 * math.pi, cfg.lateral_speed, cfg.walk_turn
    w, a, vmax = cfg.turn_rate, cfg.max_accel, cfg.max_speed
    turns, in_place = [], []
    v = [min(vmax, c) for c in kept_caps]
    for i, seg_top in enumerate(top):  # a vertex is on both its segments
        v[i], v[i + 1] = min(v[i], seg_top), min(v[i + 1], seg_top)
    prev = start_heading
    for i in range(n):
        turn = (phi[i] - prev + math.pi) % two_pi - math.pi  # wrapped to [-pi, pi)
        prev = phi[i]
        mag = abs(turn)
        turns.append(turn)
        if i == 0:  # the start: the slower the robot, the less of the first turn it walks
            in_place.append(mag > walk * min(1.0, start_speed / lat))
        else:
            in_place.append(mag > walk)
        if in_place[i]:
            v[i] = 0.0
            continue
        if mag > 0.0:
            half_sin = math.sin(0.5 * mag)
            if half_sin > 0.0:
                v[i] = min(v[i], lat / half_sin)
            v[i] = min(v[i], w * min(length[i], length[i - 1] if i else length[0]) / mag)
        if i == 0:
            # At the start the robot moves along its heading: the reference sets off along the
            # first segment at the part of that speed its lateral limit allows.
            sin0 = abs(math.sin(turn))
            v[0] = min(v[0], start_speed if sin0 == 0.0 else min(start_speed, lat / sin0))
    v[n] = 0.0  # at rest at the goal
    for i in range(1, n + 1):  # forward: reachable from the previous vertex
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * a * length[i - 1]))
    for i in range(n - 1, -1, -1):  # backward: can stop in time for the next one
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * a * length[i]))
    return kept, length, turns, in_place, v, top


class _Profile:
    """The speed-profile timing of a path (module docstring): pieces of constant acceleration
    along the arc length, and heading knots (time, unwrapped heading)."""

    def __init__(
        self,
        waypoints: object,
        start_heading: object,
        cfg: TrajectoryConfig,
        goal_heading: float | None,
        start_speed: object,
        speed_limits: np.ndarray | None,
        segment_limits: np.ndarray | None = None,
        until: float = math.inf,
    ) -> None:
        """``until``: only the pieces up to this time [s] are needed (the sampled horizon):
        later segments are not timed (their vertex speeds still bound the earlier ones)."""
        pts = _waypoints(waypoints)
        start_heading = _finite(start_heading, "start_heading")
        goal_heading = None if goal_heading is None else _finite(goal_heading, "goal_heading")
        start_speed = max(0.0, _finite(start_speed, "start_speed"))
        m = len(pts)
        cap_list = _limits(speed_limits, m, "speed_limits") or [math.inf] * m
        pts_kept, length, turns, in_place, v, top = vertex_speeds(
            pts.tolist(),
            start_heading,
            cfg,
            start_speed,
            cap_list,
            _limits(segment_limits, m - 1, "segment_limits"),
        )
        self.pts = np.asarray(pts_kept)
        s_knots = [0.0]
        for seg_length in length:
            s_knots.append(s_knots[-1] + seg_length)
        self.s_knots = np.asarray(s_knots)
        n = len(length)
        w, a = cfg.turn_rate, cfg.max_accel
        # Pieces of constant acceleration: start time, arc length, speed, acceleration.
        pt, ps, pv, pa = [0.0], [0.0], [0.0], [0.0]
        t = 0.0
        theta = start_heading
        kt, kth = [0.0], [theta]

        def ramp(start: float, delta: float) -> None:
            nonlocal theta
            start = max(start, kt[-1])
            kt.extend((start, start + abs(delta) / w))
            kth.extend((theta, theta + delta))
            theta += delta

        complete = True
        for i in range(n):
            if t > until:
                complete = False
                break
            if turns[i] != 0.0:
                if in_place[i]:
                    pt.append(t), ps.append(s_knots[i]), pv.append(0.0), pa.append(0.0)
                    ramp(t, turns[i])
                    t = kt[-1]
                else:  # through the corner: centred on it (from the start: now)
                    ramp(t - (0.5 * abs(turns[i]) / w if i else 0.0), turns[i])
            v0, v1, s0 = v[i], v[i + 1], s_knots[i]
            peak = min(top[i], math.sqrt(max(0.0, a * length[i] + 0.5 * (v0 * v0 + v1 * v1))))
            peak = max(peak, v0, v1)
            d_acc = (peak * peak - v0 * v0) / (2 * a)
            d_dec = (peak * peak - v1 * v1) / (2 * a)
            cruise = max(0.0, length[i] - d_acc - d_dec)
            for dur, v_start, acc, ds in (
                ((peak - v0) / a, v0, a, d_acc),
                (cruise / peak if peak > 0 else 0.0, peak, 0.0, cruise),
                ((peak - v1) / a, peak, -a, d_dec),
            ):
                if dur > 0.0:
                    pt.append(t), ps.append(s0), pv.append(v_start), pa.append(acc)
                    t += dur
                    s0 += ds
        end = t
        if complete and goal_heading is not None:
            delta = math.remainder(goal_heading - theta, 2.0 * math.pi)
            if delta == -math.pi:
                delta = math.pi
            if delta != 0.0:
                ramp(end, delta)
        if complete:  # at rest at the goal from ``end`` on
            pt.append(end), ps.append(s_knots[-1]), pv.append(0.0), pa.append(0.0)
        self.pt, self.ps, self.pv, self.pa = (np.asarray(z) for z in (pt, ps, pv, pa))
        self.kt, self.kth = np.asarray(kt), np.asarray(kth)
        self.complete = complete
        self.duration = float(max(end, self.kt[-1])) if complete else math.inf

    def sample(self, t: np.ndarray) -> np.ndarray:
        """(len(t), 3) poses at times ``t`` [s]."""
        k = np.searchsorted(self.pt, t, side="right") - 1
        tau = t - self.pt[k]
        s = self.ps[k] + self.pv[k] * tau + 0.5 * self.pa[k] * tau * tau
        s = np.minimum(s, self.s_knots[-1])
        if k.size and self.complete:  # in the last piece (at rest at the goal) s stays put
            s = np.where(k == len(self.pt) - 1, self.s_knots[-1], s)
        out = np.empty((len(t), 3))
        out[:, 0] = np.interp(s, self.s_knots, self.pts[:, 0])
        out[:, 1] = np.interp(s, self.s_knots, self.pts[:, 1])
        out[:, 2] = np.interp(t, self.kt, self.kth)
        return out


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
