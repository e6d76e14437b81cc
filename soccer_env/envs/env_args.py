"""The env's own keyword arguments (beside :class:`~soccer_env.config.EnvConfig`) and how the
task's kind and time limit are chosen between the caller and the scenario.

Precedence, highest first: ``max_cycles`` (control steps; PettingZoo's convention) > a time limit
the caller gave (``task={"time_limit": ...}``, or a ``TaskConfig`` / ``EnvConfig.task`` whose
``time_limit`` differs from the default) > the scenario's ``time_limit`` > ``TaskConfig``'s default
(30 s). The task's kind likewise: the caller's (``task="match"``, a dict with ``kind``, a
``TaskConfig`` whose kind is not the default) > the kind the scenario declares (``task = "match"``
in its TOML) > ``"gotoball"``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from soccer_env.config import EnvConfig, TaskConfig
from soccer_env.validation import is_real

INFO_MODES = ("vector", "full")
_DEFAULT_TASK = TaskConfig()


def check_info_mode(value: Any) -> str:
    if value not in INFO_MODES:
        raise ValueError(f"info_mode must be one of {list(INFO_MODES)}, got {value!r}")
    return value


def check_max_cycles(value: Any) -> int | None:
    """``None`` or a whole number of control steps in [1, 10**8]."""
    if value is None:
        return None
    if isinstance(value, bool) or not is_real(value) or not float(value).is_integer():
        raise ValueError(f"max_cycles must be a whole number of control steps >= 1, got {value!r}")
    if not 1 <= value <= 10**8:
        raise ValueError(f"max_cycles must be in [1, 1e8] control steps, got {value!r}")
    return int(value)


def check_max_obstacles(value: Any, default: int) -> int:
    """``info_max_obstacles``: None (``default``) or a whole number of rows in [0, 1000]."""
    if value is None:
        return default
    ok = not isinstance(value, bool) and is_real(value) and float(value).is_integer()
    if not ok or not 0 <= value <= 1000:
        raise ValueError(f"info_max_obstacles must be a whole number in [0, 1000], got {value!r}")
    return int(value)


def given_task_fields(task: Any, config: Any) -> set[str]:
    """Which of ``kind`` and ``time_limit`` the caller chose (see the module docstring)."""
    given: set[str] = set()
    if isinstance(config, dict) and isinstance(config.get("task"), dict):
        given |= {"kind", "time_limit"} & set(config["task"])
    elif isinstance(config, EnvConfig):
        given |= _non_default(config.task)
    if isinstance(task, str):
        given.add("kind")
    elif isinstance(task, dict):
        given |= {"kind", "time_limit"} & set(task)
    elif isinstance(task, TaskConfig):
        given |= _non_default(task)
    return given


def _non_default(task: TaskConfig) -> set[str]:
    return {f for f in ("kind", "time_limit") if getattr(task, f) != getattr(_DEFAULT_TASK, f)}


def with_scenario_kind(cfg: EnvConfig, kind: str | None, given: set[str]) -> EnvConfig:
    """``cfg`` with the task kind the scenario declares, unless the caller chose one."""
    if kind is None or "kind" in given or kind == cfg.task.kind:
        return cfg
    return dataclasses.replace(cfg, task=dataclasses.replace(cfg.task, kind=kind))


def time_limit(
    cfg: EnvConfig, scenario_limit: float | None, given: set[str], max_cycles: int | None
) -> float:
    """The episode's time limit (s)."""
    if max_cycles is not None:
        return max_cycles * cfg.physics.control_dt
    if "time_limit" in given or scenario_limit is None:
        return cfg.task.time_limit
    assert math.isfinite(scenario_limit)
    return float(scenario_limit)
