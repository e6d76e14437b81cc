"""The DAVG + trajectory + cf-MPC baseline of the paper as a controller.

Usage::

    import agents
    ctrl = agents.make("davg_lmpc")            # or "davg_nmpc"
    ctrl.reset(seed, info)
    action = ctrl.act(observation, info)
    ctrl.draw(env.unwrapped.overlay)           # Fig. 13 view: paths, MPC horizon, keep-out
"""

from agents.baseline.actions import ActionMapper, robot_config_from_info
from agents.baseline.config import MPC_KINDS, OLD_BASELINE, REPLAN_POLICIES, BaselineConfig
from agents.baseline.controller import DAVGMPCController
from agents.baseline.obstacles import ObstacleConverter, ObstacleMemory
from agents.baseline.stats import ControllerStats

__all__ = [
    "MPC_KINDS",
    "OLD_BASELINE",
    "REPLAN_POLICIES",
    "ActionMapper",
    "BaselineConfig",
    "ControllerStats",
    "DAVGMPCController",
    "ObstacleConverter",
    "ObstacleMemory",
    "robot_config_from_info",
]
