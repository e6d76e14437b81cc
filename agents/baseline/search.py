"""Looking for a ball never seen: visit search points, turning a full circle at each.

The perception has a 90 degree field of view, a range limit and occlusion, so one fixed spot can
hide the ball behind a body; cycling through a few spots across the pitch always finds it.
"""

from __future__ import annotations

import math

import numpy as np

#: The centre spot first (the ball usually starts near the middle), then the four quarters.
SEARCH_POINTS = ((0.0, 0.0), (2.5, 2.0), (2.5, -2.0), (-2.5, -2.0), (-2.5, 2.0))


class SearchPattern:
    """State of the search: which point is next, and since when the robot has been turning.

    :param points: (x, y) points visited in order, cyclically [m].
    :param omega: turning rate at a point [rad/s], > 0.
    :param arrive: distance counting as "at the point" [m], > 0.
    """

    def __init__(
        self,
        points: tuple[tuple[float, float], ...] = SEARCH_POINTS,
        omega: float = 1.5,
        arrive: float = 0.3,
    ) -> None:
        if not points:
            raise ValueError("points must hold at least one (x, y) search point")
        if not (math.isfinite(omega) and omega > 0):
            raise ValueError(f"omega must be finite and > 0 rad/s, got {omega!r}")
        if not (math.isfinite(arrive) and arrive > 0):
            raise ValueError(f"arrive must be finite and > 0 m, got {arrive!r}")
        self.points = np.asarray(points, dtype=float).reshape(-1, 2)
        self.omega = float(omega)
        self.arrive = float(arrive)
        self.reset()

    def reset(self) -> None:
        self.index = 0
        self._spin_start: float | None = None

    def step(self, position: np.ndarray, now: float) -> np.ndarray | None:
        """The point to walk to, or None to turn on the spot at ``omega`` this tick."""
        point = self.points[self.index]
        if self._spin_start is None:
            if math.hypot(point[0] - position[0], point[1] - position[1]) > self.arrive:
                return point
            self._spin_start = now
        if now - self._spin_start < 2.0 * math.pi / self.omega:
            return None
        self.index = (self.index + 1) % len(self.points)
        self._spin_start = None
        return self.points[self.index]
