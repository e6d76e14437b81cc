"""Checks run before any episode (so a bad option fails fast, without touching a records file),
and the ``--record`` patterns with their video file names."""

from __future__ import annotations

import dataclasses
import difflib
import fnmatch
import inspect
import math
import re
import zlib
from collections.abc import Callable, Sequence
from numbers import Integral, Real
from typing import Any

from agents.evaluation.episode import ControllerSpec, EpisodeTask


def check_time_limit(value: Any) -> float | None:
    """``None`` or a finite number of seconds > 0."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"time_limit must be a finite number of seconds > 0, got {value!r}")
    if value <= 0:
        raise ValueError(f"time_limit must be > 0 s, got {value!r}")
    return float(value)


def check_seed(value: Any) -> int:
    """A base seed: an integer >= 0 (``SeedSequence`` entropy)."""
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 0:
        raise ValueError(f"base_seed must be an integer >= 0, got {value!r}")
    return int(value)


def check_workers(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 1:
        raise ValueError(f"workers must be an integer >= 1, got {value!r}")
    return int(value)


def _accepted_kwargs(name: str) -> set[str] | None:
    """Keyword arguments ``agents.make(name, ...)`` takes: the controller class's constructor
    parameters, plus the fields of its ``config`` dataclass when it forwards ``**overrides``
    there (the baseline). ``None`` when they cannot be known (``sb3:``, opaque factories)."""
    import agents

    if name.startswith("sb3:"):
        return None
    try:
        probe = agents.make(name)
    except Exception:
        return None
    params = inspect.signature(type(probe)).parameters.values()
    names = {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)} - {
        "self"
    }
    if any(p.kind is p.VAR_KEYWORD for p in params):
        config = getattr(probe, "config", None)
        if not (dataclasses.is_dataclass(config) and not isinstance(config, type)):
            return None
        names |= {f.name for f in dataclasses.fields(config)}
    return names


def build_controller(spec: ControllerSpec) -> Any:
    """``agents.make(spec.name, **spec.kwargs)``, turning a rejected keyword argument into a
    ``ValueError`` naming the controller, the closest valid name and all valid ones."""
    import agents

    kwargs = dict(spec.kwargs)
    try:
        return agents.make(spec.name, **kwargs)
    except (TypeError, ValueError) as exc:
        if not kwargs:
            if isinstance(exc, ValueError):
                raise
            raise ValueError(f"controller {spec.label!r} ({spec.name}): {exc}") from exc
        valid = _accepted_kwargs(spec.name)
        bad = [k for k in kwargs if valid is not None and k not in valid]
        if bad and valid is not None:
            close = difflib.get_close_matches(bad[0], sorted(valid), n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"controller {spec.label!r} ({spec.name}): unknown keyword argument "
                f"{bad[0]!r}.{hint} Valid: {sorted(valid)}"
            ) from exc
        raise ValueError(
            f"controller {spec.label!r} ({spec.name}) rejected its kwargs {kwargs}: "
            f"{type(exc).__name__}: {exc}"
        ) from exc


def check_controllers(specs: Sequence[ControllerSpec]) -> None:
    """Build every controller once (bad names, kwargs and model paths fail here, before any
    episode runs); labels must be distinct."""
    labels = [c.label for c in specs]
    if len(set(labels)) != len(labels):
        raise ValueError(f"controller labels must be distinct, got {labels}")
    for spec in specs:
        ctrl = build_controller(spec)
        close = getattr(ctrl, "close", None)
        if callable(close):
            close()


def parse_record_pattern(pattern: str) -> tuple[str, str, str]:
    """``CONTROLLER:SCENARIO:EPISODE`` split from the right, so a controller label may contain
    ``:`` (``sb3:models/x.zip:paper_fig10:0``)."""
    parts = pattern.rsplit(":", 2)
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"record pattern must be CONTROLLER:SCENARIO:EPISODE, got {pattern!r}")
    return parts[0], parts[1], parts[2]


def record_matcher(patterns: Sequence[str]) -> Callable[[EpisodeTask], bool]:
    """A predicate on tasks from ``CONTROLLER:SCENARIO:EPISODE`` glob patterns (``*``
    anywhere)."""
    parsed = [parse_record_pattern(p) for p in patterns]

    def match(t: EpisodeTask) -> bool:
        return any(
            fnmatch.fnmatchcase(t.controller.label, c)
            and fnmatch.fnmatchcase(t.scenario, s)
            and fnmatch.fnmatchcase(str(t.episode), e)
            for c, s, e in parsed
        )

    return match


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


def safe_name(text: str) -> str:
    """``text`` as a file-name part of ``[A-Za-z0-9._-]``: unsafe characters become ``_`` and a
    CRC of the original is appended, so distinct texts stay distinct (safe texts unchanged)."""
    safe = _UNSAFE.sub("_", text)
    if safe != text or not safe or set(safe) == {"."}:
        safe = f"{safe}-{zlib.crc32(text.encode('utf-8')):08x}"
    return safe
