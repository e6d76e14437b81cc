"""Training on the generalisation benchmark: a single-agent env that draws a new family instance
(:mod:`soccer_env.scenarios.families`) every episode.

``TrainConfig.scenario = "generalisation"`` trains on every family's ``train`` split;
``"generalisation:open_field,crowd"`` on some families. The evaluation env used for model
selection draws from the ``validation`` split instead (never ``test``). Family and instance index
come from the env's ``np_random``, so a seeded env replays exactly, and SB3's EvalCallback
(which reseeds its env before every evaluation) sees the same validation episodes every time.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from soccer_env.scenarios.families import SPLITS, family_names, get_family, make_instance

PREFIX = "generalisation"
#: instance indices drawn for training: large enough that no instance repeats in practice
TRAIN_POOL = 2**31 - 1


def parse_families(scenario: str) -> tuple[str, ...] | None:
    """The families of a ``generalisation[:a,b]`` scenario value, or None for anything else."""
    if scenario != PREFIX and not scenario.startswith(PREFIX + ":"):
        return None
    _, _, names = scenario.partition(":")
    if not names:
        return family_names()
    families = tuple(n.strip() for n in names.split(",") if n.strip())
    for f in families:
        get_family(f)  # ValueError with "did you mean"
    if not families:
        raise ValueError(f"scenario {scenario!r}: name at least one family after ':'")
    return families


class FamilyMixture(gymnasium.Env):
    """One family instance per episode, from ``split``; the same spaces for every instance.

    :param families: family names drawn uniformly per episode.
    :param split: ``"train"`` (indices drawn from a pool of 2**31) or ``"validation"`` (indices
        drawn from the first ``pool`` instances of each family, so evaluations see a fixed set).
    :param perception: the env's perception (``mixed`` instances carry their own, which wins).
    :param tier: if set, every scripted opponent's skill tier (the curriculum uses it).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(
        self,
        env_id: str,
        families: tuple[str, ...],
        split: str = "train",
        perception: Any = None,
        tier: str | None = None,
        n_obs_bodies: int = 6,
        render_mode: str | None = None,
        task: dict[str, Any] | None = None,
        pool: int | None = None,
    ) -> None:
        if split not in SPLITS or split == "test":
            raise ValueError(f"split must be 'train' or 'validation' for training, got {split!r}")
        if not families:
            raise ValueError("families must name at least one family")
        self.env_id = env_id
        self.families = tuple(families)
        self.split = split
        self.pool = int(pool if pool is not None else (TRAIN_POOL if split == "train" else 50))
        self.n_obs_bodies = n_obs_bodies
        self.render_mode = render_mode
        self.task = dict(task or {})
        self._perception = perception
        self._tier = tier
        self._current: gymnasium.Env | None = None
        self.instance: str | None = None  # name of the current episode's scenario
        probe = self._make(make_instance(self.families[0], split, 0))
        self.observation_space = probe.observation_space
        self.action_space = probe.action_space
        probe.close()

    def _make(self, scenario: Any) -> gymnasium.Env:
        if self._tier is not None:
            from agents.rl.envs import retier

            scenario = retier(scenario, self._tier)
        return gymnasium.make(
            self.env_id,
            scenario=scenario,
            perception=self._perception,
            n_obs_bodies=self.n_obs_bodies,
            render_mode=self.render_mode,
            disable_env_checker=True,
            **({"task": dict(self.task)} if self.task else {}),
        ).unwrapped

    def set_stage(self, tier: str | None = None, perception: Any = "keep") -> None:
        """Change the opponents' tier and/or the perception from the next episode on."""
        if tier is not None:
            self._tier = tier
        if perception != "keep":
            self._perception = perception

    def stage(self) -> dict[str, Any]:
        return {"tier": self._tier, "perception": self._perception}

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
        obs, info = self._current.reset(seed=int(self.np_random.integers(2**31 - 1)))
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        obs, rew, term, trunc, info = self._current.step(action)
        if term or trunc:
            em = info.get("episode_metrics")
            if em is not None:
                info["is_success"] = bool(em["success"])  # read by SB3's EvalCallback
        return obs, float(rew), bool(term), bool(trunc), info

    def render(self) -> np.ndarray | None:
        return None if self._current is None else self._current.render()

    def close(self) -> None:
        if self._current is not None:
            self._current.close()
            self._current = None
