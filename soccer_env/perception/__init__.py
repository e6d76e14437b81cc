"""Perception layer: what each robot believes (the world itself stays ground truth)."""

from __future__ import annotations

from typing import Any

from soccer_env.perception.base import Perception, PerfectPerception


def make_perception(config: Any = None, *, dt: float) -> Perception:
    """The perception model for an env config value; ``None`` means ground truth.

    :param dt: control period (s): rates and latencies in the config are converted with it.
    """
    if config is None:
        return PerfectPerception()
    raise TypeError(f"perception: expected None, got {type(config).__name__}")


__all__ = ["Perception", "PerfectPerception", "make_perception"]
