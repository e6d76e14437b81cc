"""The perception protocol and the noise-free model used when perception is switched off."""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from soccer_env.state import Percept, WorldState


class Perception(Protocol):
    """Turns ground truth into one :class:`Percept` per robot, once per control step."""

    @property
    def camera(self) -> tuple[float, float]:
        """(full horizontal field of view [rad], detection range [m]), as ``info["robot"]``
        publishes it."""
        ...

    def reset(self, state: WorldState, rng: np.random.Generator) -> None:
        """Start a new episode; all randomness must come from ``rng``."""

    def perceive(self, state: WorldState) -> list[Percept]:
        """Percepts for every robot, in ``state.robot_names`` order."""


class PerfectPerception:
    """Ground truth, everything visible: the debugging setting and the fast path the throughput
    benchmark runs. Built from the snapshot's :class:`~soccer_env.state.BodyRows`; each percept
    gets its own rows of per-step copies (no memory shared between percepts)."""

    camera = (2.0 * math.pi, math.inf)

    def reset(self, state: WorldState, rng: np.random.Generator) -> None:
        pass  # stateless

    def perceive(self, state: WorldState) -> list[Percept]:
        rows = state.body_rows()
        others, gather = rows.others, rows.gather
        n = len(others)
        pose, vel = state.robot_pose.copy(), state.robot_velocity.copy()
        ball = np.empty((n, 2))
        ball[:] = state.ball_position  # one row per percept
        obst: Any
        ovel: Any
        ids: Any
        ages: Any
        if gather is not None:  # every robot's rows in one gather (all bodies active)
            obst, ovel, ids = rows.xyr[gather], rows.velocity[gather], gather.copy()
            ages = np.zeros(gather.shape)
        else:
            obst = [rows.xyr[o] for o in others]
            ovel = [rows.velocity[o] for o in others]
            ids = [o.copy() for o in others]
            ages = [np.zeros(len(o)) for o in others]
        return [
            Percept(pose[i], vel[i], ball[i], True, 0.0, obst[i], ovel[i], ids[i], ages[i])
            for i in range(n)
        ]
