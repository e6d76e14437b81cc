"""Where a ball that left the view has rolled to: its velocity from the last sightings and the
pitch's rolling resistance.

A ball kicked past the robot (an opponent at the ball, a deflection off a body) leaves the 90
degree view at once; the last estimate then sits where the ball was, the lost-ball check refutes
it within a few ticks and the search starts from nothing, turning whichever way scores first
(on ``opponent_crossing`` it turned the long way round on most episodes). The sightings say
which way the ball went: a line fitted to the last ``window`` seconds of them gives its velocity,
and the ball decelerates as the pitch's physics says, ``dv/dt = -(decel + damping * v)``, to its
rest point. The controller walks (and so looks) toward that point until it has looked there.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from soccer_env.config import FieldConfig, PhysicsConfig


class BallTrack:
    """The last sightings of the ball and its predicted place since.

    :param window: sightings this recent are fitted [s], > 0.
    :param min_speed: a fitted speed below this is noise: no prediction [m/s], >= 0.
    :param decel: the ball's rolling resistance [m/s^2], >= 0 (the pitch's).
    :param damping: its speed-proportional drag [1/s], >= 0 (the pitch's).
    :param half_length: the pitch's half length, minus the ball's radius [m], > 0.
    :param half_width: its half width, minus the ball's radius [m], > 0.
    """

    def __init__(
        self,
        window: float = 0.5,
        min_speed: float = 0.6,
        decel: float | None = None,
        damping: float | None = None,
        half_length: float | None = None,
        half_width: float | None = None,
    ) -> None:
        phys, pitch = PhysicsConfig(), FieldConfig()
        self.window, self.min_speed = float(window), float(min_speed)
        self.decel = phys.ball_rolling_decel if decel is None else float(decel)
        self.damping = phys.ball_damping if damping is None else float(damping)
        ball_r = phys.ball_radius
        self.half_length = 0.5 * pitch.length - ball_r if half_length is None else half_length
        self.half_width = 0.5 * pitch.width - ball_r if half_width is None else half_width
        self.reset()

    def reset(self) -> None:
        self._sightings: deque[tuple[float, float, float]] = deque()  # (t, x, y)
        self.velocity: np.ndarray | None = None  # fitted at the last sighting [m/s]

    def update(self, target: np.ndarray | None, visible: bool, now: float) -> None:
        """Record this tick's ball estimate ``target`` when the ball is ``visible``."""
        if not visible or target is None:
            return
        s = self._sightings
        s.append((now, float(target[0]), float(target[1])))
        while s and now - s[0][0] > self.window:
            s.popleft()
        self.velocity = _fit(s) if len(s) >= 3 else None

    def rolled(self, speed: float, age: float) -> float:
        """Distance [m] a ball rolling at ``speed`` [m/s] covers in ``age`` [s] (until it
        stops)."""
        a, k = self.decel, self.damping
        if k <= 0.0:
            t = min(age, speed / a) if a > 0 else age
            return speed * t - 0.5 * a * t * t
        stop = math.log1p(k * speed / a) / k if a > 0 else math.inf
        t = min(age, stop)
        return (speed + a / k) * (1.0 - math.exp(-k * t)) / k - a / k * t

    def predict(self, now: float) -> np.ndarray | None:
        """Where the ball is now [m], from the last sighting rolled on at the fitted velocity;
        None without a fit or below ``min_speed``."""
        if self.velocity is None or not self._sightings:
            return None
        speed = float(np.hypot(*self.velocity))
        if not speed >= self.min_speed:
            return None
        t, x, y = self._sightings[-1]
        d = self.rolled(speed, max(0.0, now - t)) / speed
        px = min(max(x + d * self.velocity[0], -self.half_length), self.half_length)
        py = min(max(y + d * self.velocity[1], -self.half_width), self.half_width)
        return np.array([px, py])


def _fit(s: deque[tuple[float, float, float]]) -> np.ndarray | None:
    """Least-squares velocity of the sightings (x and y linear in t)."""
    a = np.asarray(s)
    t = a[:, 0] - a[:, 0].mean()
    var = float(t @ t)
    if var <= 0.0:
        return None
    return np.array([t @ a[:, 1], t @ a[:, 2]]) / var
