"""``evaluate(controllers, scenarios, seeds, ...)``: every controller on the same scenario
instances (paired seeds), records appended as episodes finish, summary per suite x controller x
scenario. ``scenarios`` may mix library scenarios, generalisation families (episode ``e`` is the
family's instance ``e`` of ``split``) and scenarios of ``scenario_files``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.evaluation.backends import BACKENDS, run_tasks
from agents.evaluation.checks import (
    check_controllers,
    check_seed,
    check_time_limit,
    check_workers,
    record_matcher,
    safe_name,
)
from agents.evaluation.episode import ControllerSpec, EpisodeTask, RunSettings
from agents.evaluation.records import RecordWriter
from agents.evaluation.suites import (
    GENERALISATION,
    ScenarioSource,
    check_perception,
    check_split,
    expand_scenario_files,
)
from agents.evaluation.summary import summarize


@dataclass
class EvaluationResult:
    """Records (sorted by controller, scenario, episode) and the summary rows (each with its
    ``suite``); ``suites`` maps each suite run to its scenario/family names in run order."""

    records: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    controllers: list[str]
    scenarios: list[str]
    settings: RunSettings
    resumed: int = 0  # episodes taken from the records file instead of being run
    suites: dict[str, list[str]] = field(default_factory=dict)


def _episodes(seeds: int | Iterable[int], what: str = "seeds") -> list[int]:
    if isinstance(seeds, bool):
        raise ValueError(f"{what} must be an episode count or episode indices, got {seeds!r}")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ValueError(f"{what} (episodes per scenario) must be >= 1, got {seeds}")
        return list(range(seeds))
    eps = [int(s) for s in seeds]
    if not eps or any(e < 0 for e in eps) or len(set(eps)) != len(eps):
        raise ValueError(f"{what} must be distinct episode indices >= 0, got {eps}")
    return eps


def validate_names(
    controllers: Sequence[ControllerSpec],
    scenarios: Sequence[str],
    source: ScenarioSource | None = None,
) -> None:
    """ValueError naming the valid choices for an unknown controller, controller keyword or
    scenario (every controller is built once here, before any episode runs)."""
    source = source or ScenarioSource("validation")
    check_controllers(controllers)
    source.check(scenarios)
    if len(set(scenarios)) != len(scenarios):
        raise ValueError(f"scenarios must be distinct, got {list(scenarios)}")


def _video_path(task: EpisodeTask, video_dir: str | Path, split: str, fmt: str) -> Path:
    scenario = task.scenario
    if task.suite == GENERALISATION:
        scenario = f"{scenario}-{split}"
    name = f"{safe_name(task.controller.label)}_{safe_name(scenario)}_{task.episode}.{fmt}"
    return Path(video_dir) / name


def evaluate(
    controllers: Sequence[Any],
    scenarios: Sequence[str],
    seeds: int | Iterable[int],
    *,
    instances: int | Iterable[int] | None = None,
    split: str = "validation",
    ball_known: bool = False,
    scenario_files: Sequence[str | Path] = (),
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
    overwrite: bool = False,
    record: Sequence[str] = (),
    video_dir: str | Path = "videos",
    video_format: str = "gif",
    progress: bool | None = None,
) -> EvaluationResult:
    """Run every controller on every scenario for the episodes ``seeds`` (a count ``n`` means
    episodes ``0..n-1``). Episode ``e`` of scenario ``s`` resets the env with a seed derived from
    ``(base_seed, s, e)`` for every controller (paired), so per-episode differences between
    controllers are differences of behaviour, not of luck.

    :param scenarios: library scenario names, generalisation family names
        (:func:`soccer_env.scenarios.families.family_names`) and names of scenarios in
        ``scenario_files``; each record's ``suite`` says which.
    :param instances: the instances of every family (count or indices; default ``seeds``),
        drawn from ``split``; the env seed of a family episode depends on the split too.
    :param ball_known: report the ball's true position (``ball_known`` merged into the env's and
        the scenarios' perception configs; no change under ground truth).
    :param scenario_files: TOML files or folders of them (suite ``files``; their scenarios not
        named in ``scenarios`` are appended to it), loaded from these paths in every worker.
    :param controllers: registry names, ``(name, kwargs)``, ``(label, name, kwargs)`` tuples or
        :class:`ControllerSpec`.
    :param records_path: JSONL file the records are appended to as episodes finish; with
        ``resume`` the episodes already in it (status ``ok``) are not run again; ``overwrite``
        starts it afresh (only after every check passed).
    :param record: ``CONTROLLER:SCENARIO:EPISODE`` glob patterns (split from the right) of
        episodes to film into ``video_dir`` (``video_format`` ``"gif"`` or ``"mp4"``).
    :param imports: modules imported in every worker first (register custom controllers there).
    :raises ValueError: unknown controller/scenario names or controller keywords (listing the
        valid ones), bad options.
    """
    specs = [ControllerSpec.parse(c) for c in controllers]
    scenarios = list(scenarios)
    if not specs or not (scenarios or scenario_files):
        raise ValueError("controllers and scenarios must not be empty")
    if video_format not in ("gif", "mp4"):
        raise ValueError(f"video_format must be 'gif' or 'mp4', got {video_format!r}")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    workers = check_workers(workers)
    episodes = _episodes(seeds)
    family_eps = episodes if instances is None else _episodes(instances, "instances")
    check_perception(perception, bool(ball_known))
    settings = RunSettings(
        base_seed=check_seed(base_seed),
        perception=perception,
        time_limit=check_time_limit(time_limit),
        env_kwargs=tuple(sorted((env_kwargs or {}).items())),
        imports=tuple(imports),
        split=check_split(split),
        ball_known=bool(ball_known),
        scenario_files=expand_scenario_files(scenario_files),
    )
    for module in settings.imports:
        __import__(module)
    source = ScenarioSource(settings.split, settings.scenario_files)
    scenarios += [name for name in source.files if name not in scenarios]
    validate_names(specs, scenarios, source)
    suite_of = {s: source.suite_of(s) for s in scenarios}
    suites = {
        suite: [s for s in scenarios if suite_of[s] == suite]
        for suite in dict.fromkeys(suite_of.values())
    }
    to_film = record_matcher(record)
    tasks = []
    for spec in specs:
        for s in scenarios:
            for e in family_eps if suite_of[s] == GENERALISATION else episodes:
                t = EpisodeTask(spec, s, e, suite=suite_of[s])
                if record and to_film(t):
                    path = _video_path(t, video_dir, settings.split, video_format)
                    t = EpisodeTask(spec, s, e, str(path), suite=suite_of[s])
                tasks.append(t)
    writer = None
    done: dict[tuple[str, str, int], dict[str, Any]] = {}
    if records_path is not None:
        writer = RecordWriter(
            records_path,
            settings.as_dict(),
            resume=resume,
            overwrite=overwrite,
            controllers={c.label: {"name": c.name, "kwargs": dict(c.kwargs)} for c in specs},
        )
        for r in writer.existing:  # file order: a later ok record supersedes an earlier one
            if r["status"] == "ok":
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
    summary = []
    for suite, names in suites.items():
        mine = [r for r in results if r["scenario"] in names]
        summary += [{**row, "suite": suite} for row in summarize(mine, labels, names)]
    resumed = len(tasks) - len(todo)
    return EvaluationResult(results, summary, labels, scenarios, settings, resumed, suites)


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
