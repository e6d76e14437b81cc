"""Perception layer: what each robot believes (the world itself stays ground truth)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from soccer_env.perception.base import Perception, PerfectPerception
from soccer_env.perception.config import PRESETS, PerceptionConfig
from soccer_env.perception.model import NoisyPerception


def make_perception(config: Any = None, *, dt: float) -> Perception:
    """The perception model for an env config value; ``None`` means ground truth.

    :param config: ``None`` (:class:`PerfectPerception`), a :class:`PerceptionConfig`, a dict of
        its fields (optionally with ``"preset"``), or a preset name (one of ``PRESETS``: ``"none"``,
        ``"low"``, ``"default"``, ``"high"``) -> :class:`NoisyPerception`.
    :param dt: control period (s): rates and latencies in the config are converted with it.
    """
    if config is None:
        return PerfectPerception()
    if isinstance(config, PerceptionConfig):
        return NoisyPerception(config, dt=dt)
    if isinstance(config, str):
        return NoisyPerception(PerceptionConfig.preset(config), dt=dt)
    if isinstance(config, Mapping):
        return NoisyPerception(PerceptionConfig.from_dict(dict(config)), dt=dt)
    raise ValueError(
        "perception must be None, a PerceptionConfig, a dict or a preset name "
        f"{list(PRESETS)}, got {type(config).__name__} {config!r}"
    )


__all__ = [
    "PRESETS",
    "NoisyPerception",
    "Perception",
    "PerceptionConfig",
    "PerfectPerception",
    "make_perception",
]
