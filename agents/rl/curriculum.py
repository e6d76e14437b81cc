"""A curriculum over opponent tiers and perception noise: stages switched at step thresholds.

A stage is ``(fraction of total_timesteps at which it starts, opponent tier, perception)``. The
callback calls ``set_stage`` on every training env (``ScenarioMixture.set_stage`` or the
multi-agent vector env's), which takes effect at each env's next episode. The evaluation env is
built with the final stage's settings (the config's ``opponent_tier`` and ``perception``), so the
learning curve always measures the target task.

Presets (``TrainConfig.curriculum``):

- ``tiers``: opponents ``easy`` -> ``medium`` -> the configured tier, at 0, 1/3, 2/3.
- ``noise``: perception ground truth -> ``low`` -> the configured preset, at 0, 1/3, 2/3.
- ``full``: (easy, ground truth) -> (easy, low) -> (medium, configured) -> (configured, configured)
  at 0, 1/4, 1/2, 3/4.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from agents.rl.config import TIERS, TrainConfig

CURRICULA = ("tiers", "noise", "full")


@dataclass(frozen=True)
class Stage:
    start: float  # fraction of total_timesteps in [0, 1) at which the stage begins
    tier: str  # opponent skill tier
    perception: Any  # perception preset name or None (ground truth)

    def __post_init__(self) -> None:
        if not 0.0 <= self.start < 1.0:
            raise ValueError(f"stage.start must be in [0, 1), got {self.start!r}")
        if self.tier not in TIERS:
            raise ValueError(f"stage.tier must be one of {list(TIERS)}, got {self.tier!r}")


def _easier(tier: str, steps: int) -> str:
    return TIERS[max(0, TIERS.index(tier) - steps)]


def curriculum_stages(cfg: TrainConfig) -> list[Stage]:
    """The stages of ``cfg.curriculum`` (ending on the configured tier and perception)."""
    name, tier, perc = cfg.curriculum, cfg.opponent_tier, cfg.perception
    if name == "tiers":
        return [Stage(0.0, _easier(tier, 2), perc), Stage(1 / 3, _easier(tier, 1), perc),
                Stage(2 / 3, tier, perc)]  # fmt: skip
    if name == "noise":
        return [Stage(0.0, tier, None), Stage(1 / 3, tier, "low"), Stage(2 / 3, tier, perc)]
    if name == "full":
        return [
            Stage(0.0, _easier(tier, 2), None),
            Stage(0.25, _easier(tier, 2), "low"),
            Stage(0.5, _easier(tier, 1), perc),
            Stage(0.75, tier, perc),
        ]
    raise ValueError(f"curriculum must be one of {list(CURRICULA)} or None, got {name!r}")


class CurriculumCallback(BaseCallback):
    """Switches the training envs to the stage whose start has been reached.

    Works on ``model.num_timesteps``, so a resumed run lands in the right stage at once.
    """

    def __init__(self, stages: list[Stage], total_timesteps: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        if not stages or stages[0].start != 0.0:
            raise ValueError("stages must start with a stage at 0.0")
        if any(b.start <= a.start for a, b in itertools.pairwise(stages)):
            raise ValueError("stage starts must increase")
        self.stages = stages
        self.thresholds = [int(s.start * total_timesteps) for s in stages]
        self.current = -1
        self.history: list[tuple[int, int]] = []  # (num_timesteps, stage index) at each switch

    def _stage_for(self, t: int) -> int:
        return max(i for i, th in enumerate(self.thresholds) if t >= th)

    def _switch(self) -> None:
        i = self._stage_for(self.num_timesteps)
        if i != self.current:
            s = self.stages[i]
            self.training_env.env_method("set_stage", tier=s.tier, perception=s.perception)
            self.current = i
            self.history.append((self.num_timesteps, i))
            self.logger.record("curriculum/stage", i)
            if self.verbose:
                print(f"curriculum: stage {i} ({s.tier}, {s.perception}) at {self.num_timesteps}")

    def _on_training_start(self) -> None:
        self._switch()

    def _on_step(self) -> bool:
        self._switch()
        return True
