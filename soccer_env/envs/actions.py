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
_SHAPE = (ACTION_DIM,)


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


def stacked_commands(
    actions: Mapping[str, np.ndarray], live: list[str], robot: RobotConfig
) -> list[list[float]]:
    """Validate the live agents' actions and convert them to SI commands, all at once (the
    per-step hot path): per live agent ``[vx, vy, omega, kick]``, exactly
    :func:`action_to_command`'s values.

    One stacked array (shape check) and one finiteness test per agent for the common, valid
    case; anything unusual (missing or extra keys, ragged shapes, non-numbers, NaN/inf) goes
    through :func:`validate_actions`, which raises the per-agent ``ValueError``.
    """
    n = len(live)
    values: list | None = None
    if type(actions) is dict and len(actions) == n and n:
        # The common case first: float32/float64 arrays of shape (4,), whose tolist() is what
        # stacking them as float64 would give, without the stacking.
        values = []
        for agent in live:
            a = actions.get(agent)
            if type(a) is np.ndarray and a.shape == _SHAPE and a.dtype.char in "fd":
                values.append(a.tolist())
            else:
                values = None
                break
        if values is None:
            try:
                stacked = np.array([actions[a] for a in live], dtype=float)
            except (KeyError, TypeError, ValueError):
                stacked = None
            if stacked is not None and stacked.shape == (n, ACTION_DIM):
                values = stacked.tolist()
    if values is None:
        checked = validate_actions(actions, live)
        values = [checked[a] for a in live]
    vx_max, vx_neg, vy_max, w_max = robot.vx_max, -robot.vx_min, robot.vy_max, robot.omega_max
    isfinite = math.isfinite
    out = []
    for ax, ay, aw, ak in values:
        # A sum is non-finite whenever an entry is (or, rarely, on overflow: then the checked
        # path accepts what is finite).
        if not isfinite(ax + ay + aw + ak):
            validate_actions(actions, live)  # raises, naming the agent
        # Clipping and scaling exactly as _to_command.
        ax = -1.0 if ax < -1.0 else (1.0 if ax > 1.0 else ax)
        ay = -1.0 if ay < -1.0 else (1.0 if ay > 1.0 else ay)
        aw = -1.0 if aw < -1.0 else (1.0 if aw > 1.0 else aw)
        out.append(
            [ax * (vx_max if ax > 0 else vx_neg), ay * vy_max, aw * w_max, 1.0 if ak > 0 else 0.0]
        )
    return out
