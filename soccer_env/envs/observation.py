"""The fixed-size float32 observation vector for learning, built from a robot's :class:`Percept`.

Layout (``K`` = ``EnvConfig.n_obs_bodies``, default 6; every entry clipped to [-1, 1]):

======== ============================================================ =============================
index    entry                                                        scale
======== ============================================================ =============================
0, 1     own position estimate x, y                                   / half length, / half width
2, 3     cos, sin of own heading estimate                             1
4, 5, 6  own velocity estimate vx, vy (body frame), omega             / vx_max, vy_max, omega_max
7, 8     ball (last known) relative position, body frame              / half length (0: unseen)
9        ball detected this step                                      0 or 1
10       time since the ball was last seen                            / 5 s, capped at 1
11+6k .. nearest K perceived bodies by estimated distance, each:
         dx, dy relative position (body frame)                        / half length
         radius                                                       / 1 m
         dvx, dvy velocity relative to own (body frame)               / 2 m/s
         mask: 1 if the slot holds a body, 0 if empty                 0 or 1
11+6K    target relative position dx, dy (body frame)                 / half length
13+6K    team: +1 blue (attacks +x), -1 red                           1
14+6K    time remaining in the episode                                / time limit
======== ============================================================ =============================
"""

from __future__ import annotations

import math

import numpy as np

from soccer_env.config import EnvConfig
from soccer_env.state import Percept

BODY_FEATURES = 6
BALL_AGE_SCALE = 5.0  # s
RADIUS_SCALE = 1.0  # m
REL_SPEED_SCALE = 2.0  # m/s
_ZEROS = [0.0] * (BODY_FEATURES * 64)  # padding source for the empty body slots


def observation_size(n_bodies: int) -> int:
    return 11 + BODY_FEATURES * n_bodies + 4


class ObservationBuilder:
    """Builds the vector for one robot per call; scales are fixed per env config."""

    def __init__(self, config: EnvConfig) -> None:
        f, r = config.field, config.robot
        self.k = config.n_obs_bodies
        self.size = observation_size(self.k)
        self.pos_scale = (2.0 / f.length, 2.0 / f.width)
        self.inv_range = 2.0 / f.length
        self.vel_scale = (1.0 / r.vx_max, 1.0 / max(r.vy_max, 1e-9), 1.0 / r.omega_max)
        self._constants = (*self.pos_scale, *self.vel_scale, self.inv_range, self.k)

    def build(
        self, percept: Percept, target: np.ndarray, team_sign: float, time_left: float
    ) -> np.ndarray:
        """The clipped float32 vector of one robot."""
        arr = np.array(self.entries(percept, target, team_sign, time_left), dtype=np.float32)
        return clip_unit(arr)

    def entries(
        self, percept: Percept, target: np.ndarray, team_sign: float, time_left: float
    ) -> list[float]:
        """The vector's entries as Python floats, not yet clipped (the env stacks every agent's
        into one array and clips it with :func:`clip_unit`)."""
        out: list[float] = []
        t = target.tolist() if type(target) is np.ndarray else target
        self.extend(out, percept, (float(t[0]), float(t[1])), team_sign, time_left)
        return out

    def extend(
        self,
        out: list[float],
        percept: Percept,
        target: tuple[float, float] | None,
        team_sign: float,
        time_left: float,
    ) -> None:
        """Append the entries of one robot to ``out`` (what :meth:`entries` returns).

        ``target``: world (x, y) floats, or None for the last known ball (the robot's own
        position estimate, i.e. no offset, if the ball was never seen)."""
        # Scalar Python on purpose: a handful of entries per robot, where numpy's per-call
        # overhead would dominate the env step (tests compare against a numpy reference).
        x, y, th = percept.pose.tolist()
        c, s = math.cos(th), math.sin(th)
        vx, vy, w = percept.velocity.tolist()
        sx, sy, vsx, vsy, vsw, inv, k = self._constants
        out += (x * sx, y * sy, c, s, (c * vx + s * vy) * vsx, (-s * vx + c * vy) * vsy, w * vsw)
        bx, by = percept.ball.tolist()
        if math.isfinite(bx) and math.isfinite(by):
            dx, dy = bx - x, by - y
            out += ((c * dx + s * dy) * inv, (-s * dx + c * dy) * inv)
        else:
            out += (0.0, 0.0)
        out += (1.0 if percept.ball_visible else 0.0, min(percept.ball_age / BALL_AGE_SCALE, 1.0))
        if k:
            obstacles = percept.obstacles
            n_rows = len(obstacles)
            if n_rows:
                rows = []
                for (ox, oy, r), (ovx, ovy) in zip(
                    obstacles.tolist(), percept.obstacle_velocity.tolist(), strict=True
                ):
                    dx, dy = ox - x, oy - y
                    rows.append((dx * dx + dy * dy, dx, dy, r, ovx - vx, ovy - vy))
                if n_rows > 1:
                    rows.sort()
                rscale, vscale = RADIUS_SCALE, REL_SPEED_SCALE
                for _, dx, dy, r, dvx, dvy in rows[:k] if n_rows > k else rows:
                    out += (
                        (c * dx + s * dy) * inv,
                        (-s * dx + c * dy) * inv,
                        r / rscale,
                        (c * dvx + s * dvy) / vscale,
                        (-s * dvx + c * dvy) / vscale,
                        1.0,
                    )
            if n_rows < k:
                out += _ZEROS[: BODY_FEATURES * (k - n_rows)]
        if target is None:
            target = (bx, by) if math.isfinite(bx) else (x, y)
        dx, dy = target[0] - x, target[1] - y
        out += ((c * dx + s * dy) * inv, (-s * dx + c * dy) * inv, team_sign, time_left)


def clip_unit(arr: np.ndarray) -> np.ndarray:
    """Clip to [-1, 1] in place (NaN stays NaN) and return ``arr``: ``ndarray.clip``'s result
    with two ufunc calls instead of its Python-level wrapper."""
    np.minimum(arr, 1.0, out=arr)
    np.maximum(arr, -1.0, out=arr)
    return arr
