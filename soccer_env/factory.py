"""Constructors for the PettingZoo APIs."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec
from pettingzoo.utils.env import AECEnv

from soccer_env.env import SoccerParallelEnv


def parallel_env(**kwargs: Any) -> SoccerParallelEnv:
    """The ParallelEnv; see :class:`soccer_env.env.SoccerParallelEnv` for the arguments."""
    return SoccerParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """The AEC version (``parallel_to_aec`` of :func:`parallel_env`)."""
    return parallel_to_aec(SoccerParallelEnv(**kwargs))
