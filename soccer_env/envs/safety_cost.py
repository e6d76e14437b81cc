"""The per-step safety ``cost`` in ``info[agent]["cost"]``, in the Safety-Gymnasium sense.

Safety-Gymnasium's ``step`` returns a ``cost`` beside the reward; constrained RL (e.g. Lagrangian
PPO in OmniSafe) maximises the return subject to ``E[sum_t cost_t] <= d`` for a budget ``d``.
This env keeps Gymnasium's five-tuple and puts the same signal in ``info["cost"]`` (a float on
every step, 0 at reset, in both info modes), so a wrapper can return it as the sixth element.

``cost_t = collision_t + clearance_t`` in [0, 2]:

- ``collision_t``: 1 when the robot had at least one new collision this step (any body or the
  wall, as ``episode_metrics["collisions"]`` counts them), else 0;
- ``clearance_t``: ``clip(1 - g / CLEARANCE_BAND, 0, 1)`` with ``g`` the true edge-to-edge gap to
  the nearest other body after the step (m): 0 beyond the band, growing linearly to 1 at contact.
  It gives a gradient before the collision (a near miss costs something), which a collision
  indicator alone does not. Walls are not in ``g``.

The band is the baseline planner's safety margin (``BaselineConfig.margin``, 0.10 m): a robot
that keeps the margin the planner keeps pays nothing.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from soccer_env.tasks.base import StepContext

CLEARANCE_BAND = 0.10  # m, edge-to-edge gap below which the clearance term is > 0


def step_costs(
    new_collisions: Sequence[int], gaps: Sequence[float], band: float = CLEARANCE_BAND
) -> np.ndarray:
    """``cost_t`` per robot from its new collisions this step and its gap ``(n,)`` [m] (inf:
    no other body)."""
    return np.array(_costs(new_collisions, gaps, band))


def _costs(new_collisions: Sequence[int], gaps: Sequence[float], band: float) -> list[float]:
    # Scalar Python: a handful of robots, where numpy's per-call overhead would dominate.
    return [
        (1.0 if c > 0 else 0.0) + min(max(1.0 - float(g) / band, 0.0), 1.0)
        for c, g in zip(new_collisions, gaps, strict=True)
    ]


def set_costs(
    infos: dict[str, dict[str, Any]],
    ctx: StepContext,
    new_collisions: Sequence[int],
    gaps: Sequence[float],
) -> None:
    """Write ``info[agent]["cost"]`` for the step's live agents (``new_collisions`` and ``gaps``
    per robot; ``gaps`` is :func:`soccer_env.tasks.metrics.clearances` of the step, as the
    episode metrics computed it)."""
    cost = _costs(new_collisions, gaps, CLEARANCE_BAND)
    for agent, i in zip(ctx.agents, ctx.robots, strict=True):
        infos[agent]["cost"] = cost[i]
