"""Shared by the evaluation tests: :func:`run_eval`, ``evaluate(EvalConfig(...))`` with the
defaults those tests share (one short episode of ``random`` on ``gotoball_default``, no progress
bar), so that each call names only what its test is about; :func:`family_episode`, one episode of a
controller on a generalisation family instance."""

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


def family_episode(ctrl: Any, family: str, index: int, perception: str = "default") -> dict:
    """One episode of ``ctrl`` on ``train`` instance ``index`` of ``family`` (env and controller
    seeded with ``index``, structured info); the env's episode metrics."""
    import gymnasium

    import soccer_env  # noqa: F401  (registers the envs)
    from soccer_env.scenarios.families import make_instance

    env = gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=make_instance(family, "train", index),
        perception=perception,
        disable_env_checker=True,
        info_mode="full",
    )
    obs, info = env.reset(seed=index)
    ctrl.reset(index, info)
    while True:
        obs, _, term, trunc, info = env.step(ctrl.act(obs, info))
        if term or trunc:
            break
    metrics = env.unwrapped.episode_metrics()
    env.close()
    return metrics
