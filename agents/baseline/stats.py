"""The baseline's per-episode counters and stage timings (``DAVGMPCController.stats``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["STAGES", "ControllerStats"]

STAGES = ("obstacles", "davg", "trajectory", "mpc", "total")


@dataclass
class ControllerStats:
    """Per-episode counters (deterministic) and stage timings (wall clock) of the baseline."""

    ticks: int = 0
    replans: int = 0
    searching: int = 0  # ticks spent searching for a ball not in view (or never seen: pattern)
    mpc_failures: int = 0
    errors: int = 0  # exceptions caught in act (fallback used)
    last_error: str | None = None
    planner_status: dict[str, int] = field(default_factory=dict)
    time_s: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    timed_ticks: int = 0  # ticks that ran the whole pipeline

    def counts(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "replans": self.replans,
            "searching": self.searching,
            "mpc_failures": self.mpc_failures,
            "errors": self.errors,
            "last_error": self.last_error,
            "planner_status": dict(sorted(self.planner_status.items())),
        }

    def mean_ms(self) -> dict[str, float]:
        n = max(1, self.timed_ticks)
        return {k: 1e3 * v / n for k, v in self.time_s.items()}
