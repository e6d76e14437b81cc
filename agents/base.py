"""One interface for everything that drives a robot: planners, scripted controllers, RL policies.

A controller sees what a robot sees: the env's observation vector and its ``info`` dict (the
``info[agent]`` of the parallel env, or the Gymnasium env's ``info``), whose ``"estimate"`` part is
the robot's noisy percept. Ground truth (``info["truth"]``) is for metrics and privileged learning;
fair controllers do not read it.

That structured info is the env's ``info_mode="full"`` (the default ``"vector"`` info is flat
fixed-shape numbers for vector envs and replay buffers): build the env with
``info_mode="full"``, as :mod:`agents.evaluation` does. Controllers that read it check it with
:func:`structured_info`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np


def structured_info(info: Any, who: str) -> dict[str, Any]:
    """``info`` if it is the env's structured (``info_mode="full"``) info, else ``ValueError``
    naming ``who`` and how to build the env."""
    if not isinstance(info, dict) or "estimate" not in info:
        got = sorted(info)[:4] if isinstance(info, dict) else type(info).__name__
        raise ValueError(
            f"{who} reads the structured info (info['estimate'], info['robot'], ...): build the "
            "env with info_mode='full', e.g. gymnasium.make('soccer_env/GoToBall-v0', "
            f"info_mode='full') or soccer_env.parallel_env(info_mode='full'); got info {got}"
        )
    return info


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
