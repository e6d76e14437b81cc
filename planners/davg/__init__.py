"""DAVG: dynamic augmented visibility graph path planner (paper section II)."""

from planners.davg.config import DAVGConfig
from planners.davg.planner import STATUSES, DAVGPlanner, Path

__all__ = ["STATUSES", "DAVGConfig", "DAVGPlanner", "Path"]
