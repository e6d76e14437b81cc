"""Normalised actions ``[-1, 1]^4`` <-> SI commands ``(vx, vy, omega, kick)``.

``a[0]`` scales vx asymmetrically: ``a < 0 -> a * |vx_min|``, ``a > 0 -> a * vx_max`` (defaults
0.6 and 2.0 m/s); ``a[1] * vy_max``; ``a[2] * omega_max``; kick when ``a[3] > 0``. Finite values
outside [-1, 1] are clipped; NaN/inf, a wrong shape or a bad agent key raise ``ValueError``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from soccer_env.config import RobotConfig

ACTION_DIM = 4


def action_to_command(action: np.ndarray, robot: RobotConfig) -> np.ndarray:
    """SI command ``(vx, vy, omega, kick)`` for a normalised action (clipped to [-1, 1])."""
    return np.array(
        _to_command(np.asarray(action, dtype=float).reshape(ACTION_DIM).tolist(), robot)
    )


def _to_command(a: list[float], robot: RobotConfig) -> list[float]:
    ax, ay, aw, kick = (min(1.0, max(-1.0, v)) for v in a)
    vx = ax * (robot.vx_max if ax > 0 else -robot.vx_min)
    return [vx, ay * robot.vy_max, aw * robot.omega_max, 1.0 if kick > 0 else 0.0]


def command_to_action(command: np.ndarray, robot: RobotConfig) -> np.ndarray:
    """The normalised float32 action for an SI command (inverse of :func:`action_to_command`;
    commands beyond the limits saturate at +-1; kick ``> 0.5`` maps to +1, else -1)."""
    c = np.asarray(command, dtype=float).reshape(-1)
    if c.shape[0] not in (3, 4):
        raise ValueError(f"command must have 3 or 4 entries (vx, vy, omega[, kick]), got {c.shape}")
    vx = c[0] / robot.vx_max if c[0] > 0 else (c[0] / -robot.vx_min if robot.vx_min < 0 else 0.0)
    vy = c[1] / robot.vy_max if robot.vy_max > 0 else 0.0
    kick = 1.0 if c.shape[0] == 4 and c[3] > 0.5 else -1.0
    out = np.array([vx, vy, c[2] / robot.omega_max, kick])
    return np.clip(out, -1.0, 1.0).astype(np.float32)


def validate_actions(
    actions: Mapping[str, np.ndarray], expected: Iterable[str]
) -> dict[str, list[float]]:
    """Check an action dict for the live agents: every key known and present, shape (4,), finite.

    Returns the actions as lists of 4 floats (not yet clipped: :func:`action_to_command` clips).
    """
    if not isinstance(actions, Mapping):
        raise ValueError(f"actions must be a dict agent -> array, got {type(actions).__name__}")
    expected = list(expected)
    unknown = [k for k in actions if k not in expected]
    if unknown:
        raise ValueError(f"action for unknown or inactive agent {unknown[0]!r}; live: {expected}")
    out: dict[str, list[float]] = {}
    for agent in expected:
        if agent not in actions:
            raise ValueError(f"missing action for agent {agent!r}")
        a = actions[agent]
        if not (isinstance(a, np.ndarray) and a.dtype.kind == "f"):
            try:
                a = np.asarray(a, dtype=float)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"action for agent {agent!r} is not numeric: {exc}") from None
        if a.shape != (ACTION_DIM,):
            raise ValueError(f"action for agent {agent!r} must have shape (4,), got {a.shape}")
        values = a.tolist()
        if not all(map(math.isfinite, values)):
            raise ValueError(f"action for agent {agent!r} contains NaN or inf: {values}")
        out[agent] = values
    return out
