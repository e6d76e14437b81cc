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

import numpy as np

from soccer_env.envs.family_env import GoToBallFamiliesEnv
from soccer_env.scenarios.families import family_names, get_family

PREFIX = "generalisation"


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


class FamilyMixture(GoToBallFamiliesEnv):
    """``soccer_env/GoToBallFamilies-v0`` for training: ``train`` or ``validation`` only (never
    ``test``), an optional opponent tier override and :meth:`set_stage` for the curriculum, and
    ``info["is_success"]`` at an episode's end (read by SB3's EvalCallback).

    :param families: family names drawn uniformly per episode.
    :param split: ``"train"`` (indices drawn from a pool of 2**31) or ``"validation"`` (indices
        drawn from the first ``pool`` instances of each family, so evaluations see a fixed set).
    :param perception: the env's perception (``mixed`` instances carry their own, which wins).
    :param tier: if set, every scripted opponent's skill tier (the curriculum uses it).
    """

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
        if split not in ("train", "validation"):
            raise ValueError(f"split must be 'train' or 'validation' for training, got {split!r}")
        if env_id != "soccer_env/GoToBall-v0":
            raise ValueError(
                f"the families are go-to-ball scenes: env_id must be GoToBall-v0, got {env_id!r}"
            )
        self.env_id = env_id
        self._tier = tier
        # info_mode "full": episode_metrics at the end (is_success, the curves' callbacks).
        kwargs: dict[str, Any] = {
            "perception": perception,
            "n_obs_bodies": n_obs_bodies,
            "info_mode": "full",
        }
        if task:
            kwargs["task"] = dict(task)
        super().__init__(split, families, pool, render_mode, **kwargs)

    def _scenario(self, scenario: Any) -> Any:
        if self._tier is None:
            return scenario
        return scenario.with_tier(self._tier)

    def set_stage(self, tier: str | None = None, perception: Any = "keep") -> None:
        """Change the opponents' tier and/or the perception from the next episode on."""
        if tier is not None:
            self._tier = tier
        if perception != "keep":
            self.env_kwargs["perception"] = perception

    def stage(self) -> dict[str, Any]:
        return {"tier": self._tier, "perception": self.env_kwargs.get("perception")}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, rew, term, trunc, info = super().step(action)
        if term or trunc:
            em = info.get("episode_metrics")
            if em is not None:
                info["is_success"] = bool(em["success"])  # read by SB3's EvalCallback
        return obs, float(rew), bool(term), bool(trunc), info
