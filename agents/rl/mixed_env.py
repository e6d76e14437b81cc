"""Training on the benchmark's families *and* library-like scenes: ``TrainConfig.scenario =
"generalisation[:families]+PRESET[@share]"`` (e.g. ``generalisation+rl_mix@0.25``) draws, per
episode, a family instance with probability ``1 - share`` and one of the preset's scenes
(:func:`agents.rl.envs.preset_scenarios`, spawn regions included) with probability ``share``
(default :data:`DEFAULT_SHARE`). The evaluation env used for model selection mixes the
families' ``validation`` split and the preset in the same proportion.

Why: a policy trained on the families alone is worse on the library's layouts (start in the own
half, ball ahead, dense static obstacles) than one trained on those layouts (docs/rl.md), and
issue 13 asks for library results no worse than before.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np

DEFAULT_SHARE = 0.25


def parse_mixture(scenario: str) -> tuple[str, str, float] | None:
    """``(families part, preset, share)`` of a ``generalisation...+PRESET[@share]`` value, or
    None when ``scenario`` is not a mixture."""
    if "+" not in scenario:
        return None
    families, _, rest = scenario.partition("+")
    preset, at, share_text = rest.partition("@")
    if not families.startswith("generalisation") or not preset:
        raise ValueError(
            f"scenario {scenario!r}: a mixture is 'generalisation[:families]+PRESET[@share]'"
        )
    try:
        share = float(share_text) if at else DEFAULT_SHARE
    except ValueError:
        raise ValueError(f"scenario {scenario!r}: share after '@' must be a number") from None
    if not 0.0 < share < 1.0:
        raise ValueError(f"scenario {scenario!r}: share must be in (0, 1), got {share}")
    return families, preset, share


class SceneMixture(gymnasium.Env):
    """Per episode one of two envs with the same spaces: ``second`` with probability ``share``.

    The draw and the child's reset seed come from this env's ``np_random``, so a seeded mixture
    replays exactly; ``set_stage`` (the curriculum) reaches both children.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(self, first: gymnasium.Env, second: gymnasium.Env, share: float) -> None:
        if first.observation_space != second.observation_space:
            raise ValueError("the two envs of a mixture must have the same observation space")
        self.first, self.second, self.share = first, second, float(share)
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.render_mode = getattr(first, "render_mode", None)
        self._current: gymnasium.Env | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        pick = self.np_random.random() < self.share
        self._current = self.second if pick else self.first
        return self._current.reset(seed=int(self.np_random.integers(2**31 - 1)), options=options)

    def step(
        self, action: np.ndarray
    ) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:  # the child's, as is
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        return self._current.step(action)

    def set_stage(self, tier: str | None = None, perception: Any = "keep") -> None:
        for env in (self.first, self.second):
            env.set_stage(tier=tier, perception=perception)  # type: ignore[attr-defined]

    def stage(self) -> dict[str, Any]:
        return self.first.stage()  # type: ignore[attr-defined, no-any-return]

    def render(self) -> Any:
        return None if self._current is None else self._current.render()

    def close(self) -> None:
        self.first.close()
        self.second.close()
