"""Humanoid soccer simulator (pymunk) with PettingZoo and Gymnasium APIs.

``soccer_env.parallel_env(**kwargs)`` / ``soccer_env.env(**kwargs)`` build the multi-agent envs;
importing the package registers the single-agent Gymnasium ids ``soccer_env/GoToBall-v0`` and
``soccer_env/Match-v0``, and ``soccer_env/GoToBallFamilies-v0`` (go-to-ball on a new instance of
the generalisation benchmark's families every episode: :mod:`soccer_env.envs.family_env`).

Every env takes ``info_mode``: ``"vector"`` (default; fixed-shape numbers that vector envs and
replay buffers accept, :mod:`soccer_env.envs.info_vector`) or ``"full"`` (the structured view
a planner reads, :mod:`soccer_env.envs.info_full`). ``examples/`` shows the env with Gymnasium's
``make_vec``, CleanRL, SuperSuit + SB3, TorchRL, Tianshou and RLlib.
"""

from __future__ import annotations

import gymnasium

from soccer_env.config import (
    EnvConfig,
    FieldConfig,
    PhysicsConfig,
    RobotConfig,
    TaskConfig,
    make_config,
)
from soccer_env.envs.parallel import SoccerParallelEnv
from soccer_env.soccer_v0 import env, parallel_env, raw_env

GYM_IDS = ("soccer_env/GoToBall-v0", "soccer_env/Match-v0")

if "soccer_env/GoToBall-v0" not in gymnasium.registry:
    gymnasium.register(
        id="soccer_env/GoToBall-v0", entry_point="soccer_env.envs.gym_envs:GoToBallEnv"
    )
if "soccer_env/Match-v0" not in gymnasium.registry:
    gymnasium.register(id="soccer_env/Match-v0", entry_point="soccer_env.envs.gym_envs:MatchEnv")
FAMILIES_GYM_ID = "soccer_env/GoToBallFamilies-v0"
if FAMILIES_GYM_ID not in gymnasium.registry:
    gymnasium.register(
        id=FAMILIES_GYM_ID, entry_point="soccer_env.envs.family_env:GoToBallFamiliesEnv"
    )

__all__ = [
    "FAMILIES_GYM_ID",
    "GYM_IDS",
    "EnvConfig",
    "FieldConfig",
    "PhysicsConfig",
    "RobotConfig",
    "SoccerParallelEnv",
    "TaskConfig",
    "env",
    "make_config",
    "parallel_env",
    "raw_env",
]
