"""``soccer_env/GoToBallFamilies-v0``: the go-to-ball task on a new instance of the
generalisation benchmark's families every episode (:mod:`soccer_env.scenarios.families`).

Each ``reset`` draws a family uniformly from ``families`` and an instance index uniformly from
``range(pool)`` of ``split`` with the env's ``np_random``, builds that scene and resets it with a
seed from the same generator: a seeded env replays exactly. Spaces, rewards, ``info`` and episode
ends are those of ``soccer_env/GoToBall-v0`` (one controlled robot, ``blue_0``); the current
scene's name is :attr:`GoToBallFamiliesEnv.instance`.

Train on ``split="train"`` (default; a pool of 2**31 instances: no episode repeats in practice),
select models on ``"validation"``; ``"test"`` is for the final report only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import gymnasium
import numpy as np

from soccer_env.scenarios import Scenario
from soccer_env.scenarios.families import SPLITS, family_names, get_family, make_instance

if TYPE_CHECKING:
    from soccer_env.envs.gym_envs import GoToBallEnv

TRAIN_POOL = 2**31 - 1
EVAL_POOL = 50  # instances per family drawn from on validation / test by default


class GoToBallFamiliesEnv(gymnasium.Env):
    """One family instance per episode.

    :param split: ``"train"``, ``"validation"`` or ``"test"``.
    :param families: family names drawn uniformly (default: all eight).
    :param pool: instance indices drawn from ``range(pool)`` (default: 2**31 on train, 50 on
        validation and test, so repeated evaluations see a fixed set).
    :param env_kwargs: passed to ``soccer_env/GoToBall-v0`` (``perception``, ``n_obs_bodies``,
        ``task``, ...); a ``mixed`` instance's own perception replaces ``perception``.
    """

    # gymnasium.Env annotates its class-level metadata as an instance attribute.
    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": ["human", "rgb_array"],
        "render_fps": 20,
    }

    def __init__(
        self,
        split: str = "train",
        families: tuple[str, ...] | list[str] | None = None,
        pool: int | None = None,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        if split not in SPLITS:
            raise ValueError(f"split must be one of {list(SPLITS)}, got {split!r}")
        families = tuple(family_names() if families is None else families)
        if not families:
            raise ValueError("families must name at least one family")
        for f in families:
            get_family(f)  # ValueError with "did you mean"
        if pool is None:
            pool = TRAIN_POOL if split == "train" else EVAL_POOL
        if isinstance(pool, bool) or not isinstance(pool, int) or not 1 <= pool <= TRAIN_POOL:
            raise ValueError(f"pool must be an int in [1, {TRAIN_POOL}], got {pool!r}")
        if "scenario" in env_kwargs:
            raise ValueError("scenario is drawn per episode: pass split/families, not scenario")
        self.split, self.families, self.pool = split, families, pool
        self.render_mode = render_mode
        self.env_kwargs = dict(env_kwargs)
        self._current: GoToBallEnv | None = None
        self.instance: str | None = None  # name of the current episode's scenario
        probe = self._make(make_instance(families[0], split, 0))
        self.observation_space = probe.observation_space
        self.action_space = probe.action_space
        probe.close()

    def _scenario(self, scenario: Scenario) -> Scenario:
        """Hook for subclasses (e.g. a curriculum changing the opponents' tier)."""
        return scenario

    def _make(self, scenario: Scenario) -> GoToBallEnv:
        from soccer_env.envs.gym_envs import GoToBallEnv

        return GoToBallEnv(
            render_mode=self.render_mode, scenario=self._scenario(scenario), **self.env_kwargs
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        family = self.families[int(self.np_random.integers(len(self.families)))]
        index = int(self.np_random.integers(self.pool))
        scenario = make_instance(family, self.split, index)
        if self._current is not None:
            self._current.close()
        self._current = self._make(scenario)
        self.instance = scenario.name
        return self._current.reset(seed=int(self.np_random.integers(2**31 - 1)))

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        return self._current.step(action)

    @property
    def overlay(self) -> Any:
        """The current scene's render overlay (None before the first reset)."""
        # (_current is a bare GoToBallEnv, its own ``unwrapped``)
        return None if self._current is None else self._current.overlay

    def render(self) -> np.ndarray | None:
        return None if self._current is None else self._current.render()

    def close(self) -> None:
        if self._current is not None:
            self._current.close()
            self._current = None
