"""Versioned public module (PettingZoo convention): ``from soccer_env import soccer_v0``."""

from soccer_env.env import SoccerParallelEnv as raw_env
from soccer_env.factory import env, parallel_env

__all__ = ["env", "parallel_env", "raw_env"]
