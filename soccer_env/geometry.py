"""Small geometry helpers shared by the simulator, perception and scripted behaviours."""

from __future__ import annotations

import math
from typing import overload

import numpy as np

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@overload
def wrap_angle(a: float) -> float: ...
@overload
def wrap_angle(a: np.ndarray) -> np.ndarray: ...
def wrap_angle(a: float | np.ndarray) -> float | np.ndarray:
    """Wrap an angle (rad), a float or an array elementwise, to (-pi, pi] (the convention of
    :mod:`soccer_env.state`).

    Computed as ``(a + pi) % 2 pi - pi`` (bit for bit what the simulator always used), with the
    one value that lands on ``-pi`` moved to ``+pi``, so ``wrap_angle(pi) == pi``."""
    w = (a + _PI) % _TWO_PI - _PI
    if isinstance(w, np.ndarray):
        return np.where(w == -_PI, _PI, w) if w.ndim else (_PI if w == -_PI else w[()])
    return _PI if w == -_PI else w
