"""SI body-frame commands ``(vx, vy, omega[, kick])`` -> the env's normalised action, from the
limits the env publishes in ``info["robot"]["limits"]`` (so a controller needs no env config)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from soccer_env.config import RobotConfig
from soccer_env.envs.actions import command_to_action

_LIMIT_KEYS = ("vx_min", "vx_max", "vy_max", "omega_max", "ax_max", "ay_max", "alpha_max")


class ActionMapper:
    """Maps commands to actions with :func:`soccer_env.envs.actions.command_to_action`.

    Built once per episode from ``info["robot"]`` (a :class:`RobotConfig` carrying the published
    limits), so the per-tick cost is one small array operation.
    """

    def __init__(self, robot_info: Mapping[str, Any] | None = None) -> None:
        self.robot = robot_config_from_info(robot_info)
        self.u_min = (self.robot.vx_min, -self.robot.vy_max, -self.robot.omega_max)
        self.u_max = (self.robot.vx_max, self.robot.vy_max, self.robot.omega_max)
        self._cmd = np.zeros(4)

    def __call__(self, vx: float, vy: float, omega: float, kick: bool = False) -> np.ndarray:
        c = self._cmd
        c[0], c[1], c[2], c[3] = vx, vy, omega, 1.0 if kick else 0.0
        return command_to_action(c, self.robot)


def robot_config_from_info(robot_info: Mapping[str, Any] | None) -> RobotConfig:
    """A :class:`RobotConfig` with the radius and limits of ``info["robot"]`` (defaults if None)."""
    if robot_info is None:
        return RobotConfig()
    limits = robot_info.get("limits", {})
    kwargs = {k: float(limits[k]) for k in _LIMIT_KEYS if k in limits}
    if "radius" in robot_info:
        kwargs["radius"] = float(robot_info["radius"])
    return RobotConfig(**kwargs)
