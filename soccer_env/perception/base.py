"""The perception protocol and the noise-free model used when perception is switched off."""

from __future__ import annotations

import math
from typing import Protocol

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
    """Ground truth, everything visible: the debugging setting."""

    camera = (2.0 * math.pi, math.inf)

    def reset(self, state: WorldState, rng: np.random.Generator) -> None:
        self._n = state.n_robots

    def perceive(self, state: WorldState) -> list[Percept]:
        bodies = state.bodies()
        vel = state.body_velocities()
        active = state.body_active()
        out = []
        for i in range(state.n_robots):
            mask = active.copy()
            mask[i] = False
            ids = np.flatnonzero(mask)
            out.append(
                Percept(
                    pose=state.robot_pose[i].copy(),
                    velocity=state.robot_velocity[i].copy(),
                    ball=state.ball_position.copy(),
                    ball_visible=True,
                    ball_age=0.0,
                    obstacles=bodies[ids].copy(),
                    obstacle_velocity=vel[ids].copy(),
                    obstacle_ids=ids,
                    obstacle_age=np.zeros(ids.shape[0]),
                )
            )
        return out
