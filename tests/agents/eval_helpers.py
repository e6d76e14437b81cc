"""Shared by the evaluation tests: :func:`run_eval`, ``evaluate(EvalConfig(...))`` with the
defaults those tests share (one short episode of ``random`` on ``gotoball_default``, no progress
bar), so that each call names only what its test is about."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from agents.evaluation import EvalConfig, EvaluationResult, evaluate


def run_eval(
    controllers: Sequence[Any] = ("random",),
    scenarios: Sequence[str] = ("gotoball_default",),
    episodes: int | Sequence[int] = 1,
    *,
    time_limit: float | None = 1.0,
    progress: bool = False,
    **options: Any,
) -> EvaluationResult:
    """``evaluate(EvalConfig(...))``; ``options`` are further :class:`EvalConfig` fields."""
    return evaluate(
        EvalConfig(
            controllers=controllers,
            scenarios=scenarios,
            episodes=episodes,
            time_limit=time_limit,
            progress=progress,
            **options,
        )
    )
