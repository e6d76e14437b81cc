"""Perception layer: what each robot believes (the world itself stays ground truth)."""

from soccer_env.perception.base import Perception, PerfectPerception

__all__ = ["Perception", "PerfectPerception"]
