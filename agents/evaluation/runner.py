"""``evaluate(controllers, scenarios, seeds, ...)``: every controller on the same scenario
instances (paired seeds), records appended as episodes finish, summary per controller x scenario.
"""

from __future__ import annotations

import fnmatch
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.evaluation.backends import run_tasks
from agents.evaluation.episode import ControllerSpec, EpisodeTask, RunSettings
from agents.evaluation.records import RecordWriter
from agents.evaluation.summary import summarize


@dataclass
class EvaluationResult:
    """Records (sorted by controller, scenario, episode) and the summary rows."""

    records: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    controllers: list[str]
    scenarios: list[str]
    settings: RunSettings
    resumed: int = 0  # episodes taken from the records file instead of being run


def _episodes(seeds: int | Iterable[int]) -> list[int]:
    if isinstance(seeds, bool):
        raise ValueError(f"seeds must be an episode count or episode indices, got {seeds!r}")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ValueError(f"seeds (episodes per scenario) must be >= 1, got {seeds}")
        return list(range(seeds))
    eps = [int(s) for s in seeds]
    if not eps or any(e < 0 for e in eps) or len(set(eps)) != len(eps):
        raise ValueError(f"seeds must be distinct episode indices >= 0, got {eps}")
    return eps


def validate_names(controllers: Sequence[ControllerSpec], scenarios: Sequence[str]) -> None:
    """ValueError naming the valid choices for an unknown controller or scenario."""
    import agents
    from soccer_env.scenarios import available_scenarios, get_scenario

    valid = agents.available()
    for spec in controllers:
        if not spec.name.startswith("sb3:") and spec.name not in valid:
            agents.make(spec.name)  # raises the registry's error, listing valid names
        if spec.name.startswith("sb3:"):
            agents.make(spec.name, **dict(spec.kwargs))  # fails early on a bad model path
    for s in scenarios:
        get_scenario(s)  # raises, listing the available scenarios
    labels = [c.label for c in controllers]
    if len(set(labels)) != len(labels):
        raise ValueError(f"controller labels must be distinct, got {labels}")
    if len(set(scenarios)) != len(scenarios):
        raise ValueError(
            f"scenarios must be distinct, got {list(scenarios)}; available: {available_scenarios()}"
        )


def _record_matcher(patterns: Sequence[str]) -> Callable[[EpisodeTask], bool]:
    """``CONTROLLER:SCENARIO:EPISODE`` glob patterns (``*`` anywhere)."""
    parsed = []
    for p in patterns:
        parts = p.split(":")
        if len(parts) != 3:
            raise ValueError(f"record pattern must be CONTROLLER:SCENARIO:EPISODE, got {p!r}")
        parsed.append(parts)

    def match(t: EpisodeTask) -> bool:
        return any(
            fnmatch.fnmatchcase(t.controller.label, c)
            and fnmatch.fnmatchcase(t.scenario, s)
            and fnmatch.fnmatchcase(str(t.episode), e)
            for c, s, e in parsed
        )

    return match


def evaluate(
    controllers: Sequence[Any],
    scenarios: Sequence[str],
    seeds: int | Iterable[int],
    *,
    base_seed: int = 0,
    perception: Any = "default",
    time_limit: float | None = None,
    env_kwargs: dict[str, Any] | None = None,
    imports: Sequence[str] = (),
    backend: str = "local",
    workers: int = 1,
    ray_address: str | None = None,
    records_path: str | Path | None = None,
    resume: bool = False,
    record: Sequence[str] = (),
    video_dir: str | Path = "videos",
    video_format: str = "gif",
    progress: bool | None = None,
) -> EvaluationResult:
    """Run every controller on every scenario for the episodes ``seeds`` (a count ``n`` means
    episodes ``0..n-1``). Episode ``e`` of scenario ``s`` resets the env with a seed derived from
    ``(base_seed, s, e)`` for every controller (paired), so per-episode differences between
    controllers are differences of behaviour, not of luck.

    :param controllers: registry names, ``(name, kwargs)``, ``(label, name, kwargs)`` tuples or
        :class:`ControllerSpec`.
    :param records_path: JSONL file the records are appended to as episodes finish; with
        ``resume`` the episodes already in it are not run again.
    :param record: ``CONTROLLER:SCENARIO:EPISODE`` glob patterns of episodes to film into
        ``video_dir`` (``video_format`` ``"gif"`` or ``"mp4"``).
    :param imports: modules imported in every worker first (register custom controllers there).
    :raises ValueError: unknown controller/scenario names (listing the valid ones), bad options.
    """
    specs = [ControllerSpec.parse(c) for c in controllers]
    scenarios = list(scenarios)
    if not specs or not scenarios:
        raise ValueError("controllers and scenarios must not be empty")
    if video_format not in ("gif", "mp4"):
        raise ValueError(f"video_format must be 'gif' or 'mp4', got {video_format!r}")
    episodes = _episodes(seeds)
    settings = RunSettings(
        base_seed=int(base_seed),
        perception=perception,
        time_limit=None if time_limit is None else float(time_limit),
        env_kwargs=tuple(sorted((env_kwargs or {}).items())),
        imports=tuple(imports),
    )
    for module in settings.imports:
        __import__(module)
    validate_names(specs, scenarios)
    to_film = _record_matcher(record)
    tasks = []
    for spec in specs:
        for s in scenarios:
            for e in episodes:
                t = EpisodeTask(spec, s, e)
                if record and to_film(t):
                    path = Path(video_dir) / f"{spec.label}_{s}_{e}.{video_format}"
                    t = EpisodeTask(spec, s, e, str(path))
                tasks.append(t)
    writer = None
    done: dict[tuple[str, str, int], dict[str, Any]] = {}
    if records_path is not None:
        writer = RecordWriter(records_path, settings.as_dict(), resume=resume)
        for r in writer.existing:
            done[(r["controller"], r["scenario"], int(r["episode"]))] = r
    wanted = {t.key for t in tasks}
    todo = [t for t in tasks if t.key not in done]
    results = [r for k, r in done.items() if k in wanted]
    bar = _progress(len(tasks), len(tasks) - len(todo), progress)
    try:
        if todo:
            for rec in run_tasks(
                todo, settings, backend=backend, workers=workers, ray_address=ray_address
            ):
                results.append(rec)
                if writer is not None:
                    writer.append(rec)
                bar(rec)
    finally:
        bar(None)
        if writer is not None:
            writer.close()
    results.sort(key=lambda r: (r["controller"], r["scenario"], r["episode"]))
    labels = [s.label for s in specs]
    summary = summarize(results, labels, scenarios)
    resumed = len(tasks) - len(todo)
    return EvaluationResult(results, summary, labels, scenarios, settings, resumed)


def _progress(total: int, initial: int, enabled: bool | None) -> Callable[[Any], None]:
    """A progress bar (tqdm when installed, else one stderr line); ``None`` closes it."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return lambda rec: None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the rl extra
        count = [initial]

        def plain(rec: Any) -> None:
            if rec is None:
                print(file=sys.stderr)
                return
            count[0] += 1
            print(f"\r{count[0]}/{total} episodes", end="", file=sys.stderr, flush=True)

        return plain
    bar = tqdm(total=total, initial=initial, unit="ep", dynamic_ncols=True)

    def update(rec: Any) -> None:
        if rec is None:
            bar.close()
            return
        bar.set_postfix_str(f"{rec['controller']} {rec['scenario']}", refresh=False)
        bar.update(1)

    return update
