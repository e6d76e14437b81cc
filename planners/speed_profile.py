"""The speed profile's timing of a path (``TrajectoryConfig.speed_profile``; the rules are in
:mod:`planners.trajectory`'s docstring): vertex speeds from a forward and a backward pass, then
pieces of constant acceleration along the arc length and heading knots, sampled in time."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the config lives with the public timing API, which imports this module
    from planners.trajectory import TrajectoryConfig

__all__ = ["SpeedProfile", "vertex_speeds"]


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


class SpeedProfile:
    """The speed-profile timing of a path (module docstring): pieces of constant acceleration
    along the arc length, and heading knots (time, unwrapped heading)."""

    def __init__(
        self,
        pts: np.ndarray,
        start_heading: float,
        cfg: TrajectoryConfig,
        goal_heading: float | None,
        start_speed: float,
        caps: list[float],
        seg_caps: list[float] | None = None,
        until: float = math.inf,
    ) -> None:
        """Inputs already checked (:func:`planners.trajectory.path_duration`): ``pts`` (m, 2)
        finite waypoints, ``start_speed`` >= 0, ``caps`` (m,) and ``seg_caps`` (m - 1,) speed
        caps > 0. ``until``: only the pieces up to this time [s] are needed (the sampled
        horizon): later segments are not timed (their vertex speeds still bound the earlier
        ones)."""
        pts_kept, length, turns, in_place, v, top = vertex_speeds(
            pts.tolist(), start_heading, cfg, start_speed, caps, seg_caps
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

        def piece(start: float, at: float, speed: float, accel: float) -> None:
            pt.append(start)
            ps.append(at)
            pv.append(speed)
            pa.append(accel)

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
                    piece(t, s_knots[i], 0.0, 0.0)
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
                    piece(t, s0, v_start, acc)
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
            piece(end, s_knots[-1], 0.0, 0.0)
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
