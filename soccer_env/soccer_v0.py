"""The entry module (PettingZoo's versioned convention): ``from soccer_env import soccer_v0``.

``parallel_env(**kwargs)`` is the ParallelEnv, ``env(**kwargs)`` its AEC version, ``raw_env`` the
class (:class:`soccer_env.envs.parallel.SoccerParallelEnv`, whose docstring is the datasheet);
``soccer_env`` re-exports all three and registers the Gymnasium ids.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec
from pettingzoo.utils.env import AECEnv

from soccer_env.envs.parallel import SoccerParallelEnv
from soccer_env.envs.parallel import SoccerParallelEnv as raw_env


def parallel_env(**kwargs: Any) -> SoccerParallelEnv:
    """The ParallelEnv; see :class:`~soccer_env.envs.parallel.SoccerParallelEnv` for the
    arguments."""
    return SoccerParallelEnv(**kwargs)


def env(**kwargs: Any) -> AECEnv:
    """The AEC version (``parallel_to_aec`` of :func:`parallel_env`)."""
    return parallel_to_aec(SoccerParallelEnv(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
