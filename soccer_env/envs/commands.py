"""Per-step commands of the scripted actors (robot behaviours and humans), sanitised for the world.

A scripted behaviour must not crash the control loop: non-finite command entries become zero.
Split out of :mod:`soccer_env.envs.parallel` (the per-step hot path; scalar Python on purpose).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from soccer_env.state import Percept, WorldState


def agent_commands(rows: list[list[float]], idx: list[int], n: int) -> list[list[float]]:
    """Per robot ``[vx, vy, omega, kick]``: the agents' ``rows`` at their robot indices ``idx``,
    zeros elsewhere (the rows themselves when every robot is an agent, in order)."""
    if len(idx) == n and idx == list(range(n)):
        return rows
    cmd = [[0.0, 0.0, 0.0, 0.0] for _ in range(n)]
    for i, row in zip(idx, rows, strict=True):
        cmd[i] = row
    return cmd


def apply_robot_behaviours(
    cmd: list[list[float]],
    behaviours: dict[int, Any],
    state: WorldState,
    percepts: list[Percept],
    dt: float,
) -> None:
    """Write each scripted robot's command into ``cmd`` (in place)."""
    for i, beh in behaviours.items():
        raw = np.asarray(beh.act(i, state, percepts[i], dt), dtype=float).reshape(-1)
        c = [v if math.isfinite(v) else 0.0 for v in raw[:4].tolist()]
        cmd[i][: len(c)] = c


def human_commands(
    behaviours: list[Any], state: WorldState, dt: float
) -> tuple[list[list[float]], list[bool], list[np.ndarray | None]]:
    """Every human's (velocity [vx, vy], active, teleport target or None) for the world."""
    isfinite = math.isfinite
    hv = []
    active = []
    teleport: list[np.ndarray | None] = []
    for j, beh in enumerate(behaviours):
        hc = beh.act(j, state, dt)
        v = hc.velocity
        if type(v) is np.ndarray and v.shape == (2,) and v.dtype.kind == "f":
            v = v.tolist()
        else:
            v = np.asarray(v, dtype=float).reshape(2).tolist()
        vx, vy = v
        hv.append([vx if isfinite(vx) else 0.0, vy if isfinite(vy) else 0.0])
        active.append(bool(hc.active))
        teleport.append(hc.teleport)
    return hv, active, teleport
