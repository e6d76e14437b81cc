"""One interface for everything that drives a robot: planners, scripted controllers, RL policies.

A controller sees what a robot sees: the env's observation vector and its ``info`` dict (the
``info[agent]`` of the parallel env, or the Gymnasium env's ``info``), whose ``"estimate"`` part is
the robot's noisy percept. Ground truth (``info["truth"]``) is for metrics and privileged learning;
fair controllers do not read it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np


class Controller(ABC):
    """Drives one robot. Actions are in the env's action space: ``Box(-1, 1, (4,))``
    (vx, vy, omega scaled to the robot's limits, kick when the last entry is > 0)."""

    #: registry name, set by :func:`agents.make`
    name: str = "controller"

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:  # noqa: B027 (optional hook)
        """Start an episode. ``info`` is the agent's info from ``env.reset``; all randomness the
        controller uses must come from ``seed``."""

    @abstractmethod
    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The action for this control step."""

    def draw(self, overlay: Any) -> None:  # noqa: B027 (optional hook)
        """Optionally draw planned paths / predictions through the renderer's overlay
        (``overlay.polyline``, ``overlay.circles``)."""
