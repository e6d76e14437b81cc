"""``evaluate(config)``: every controller of an :class:`~agents.evaluation.config.EvalConfig` on
the same scenario instances (paired seeds), records appended as episodes finish, summary per
suite x controller x scenario. The scenarios may mix library scenarios, generalisation families
(episode ``e`` is the family's instance ``e`` of the split) and scenarios of scenario files.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from agents.evaluation.backends import run_tasks
from agents.evaluation.checks import (
    check_controllers,
    record_matcher,
    safe_name,
)
from agents.evaluation.config import EvalConfig
from agents.evaluation.episode import ControllerSpec, EpisodeTask, RunSettings
from agents.evaluation.records import RecordWriter
from agents.evaluation.schema import EpisodeRecord, SummaryRow
from agents.evaluation.suites import (
    GENERALISATION,
    ScenarioSource,
    expand_scenario_files,
)
from agents.evaluation.summary import summarize


@dataclass
class EvaluationResult:
    """Records (sorted by controller, scenario, episode) and the summary rows (each with its
    ``suite``); ``suites`` maps each suite run to its scenario/family names in run order."""

    records: list[EpisodeRecord]
    summary: list[SummaryRow]
    controllers: list[str]
    scenarios: list[str]
    settings: RunSettings
    resumed: int = 0  # episodes taken from the records file instead of being run
    suites: dict[str, list[str]] = field(default_factory=dict)


def _indices(value: int | tuple[int, ...]) -> list[int]:
    """Episode indices of a validated count or index tuple (see ``EvalConfig``)."""
    return list(range(value)) if isinstance(value, int) else list(value)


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


def evaluate(config: EvalConfig) -> EvaluationResult:
    """Run every controller of ``config`` on every scenario for its episodes. Episode ``e`` of
    scenario ``s`` resets the env with a seed derived from ``(base_seed, s, e)`` for every
    controller (paired), so per-episode differences between controllers are differences of
    behaviour, not of luck.

    Scenarios (:meth:`EvalConfig.scenario_names`) may mix library scenario names, generalisation
    family names (:func:`soccer_env.scenarios.families.family_names`; episode ``e`` is instance
    ``e`` of ``config.split``, over ``config.instances``) and the scenarios of
    ``config.scenario_files`` (suite ``files``; loaded from these paths in every worker); each
    record's ``suite`` says which. Records are appended to ``config.records_path`` as episodes
    finish; with ``resume`` the episodes already in it (status ``ok``) are not run again;
    ``overwrite`` starts it afresh (only after every check passed). ``record`` patterns
    (``CONTROLLER:SCENARIO:EPISODE`` globs, split from the right) film episodes into
    ``video_dir``.

    :raises ValueError: unknown controller/scenario names or controller keywords (listing the
        valid ones), bad options.
    """
    if not isinstance(config, EvalConfig):
        raise TypeError(
            f"evaluate() takes an EvalConfig, got {type(config).__name__}; e.g. "
            "evaluate(EvalConfig(controllers=('davg_lmpc',), scenarios=('paper_fig10',)))"
        )
    specs = config.controller_specs()
    scenarios = config.scenario_names()
    episodes = _indices(config.episodes)
    family_eps = episodes if config.instances is None else _indices(config.instances)
    settings = RunSettings(
        base_seed=config.base_seed,
        perception=config.perception,
        time_limit=config.time_limit,  # checked (and made a float) by EvalConfig
        env_kwargs=tuple(sorted(config.env_kwargs.items())),
        imports=config.imports,
        split=config.split,
        ball_known=bool(config.ball_known),
        scenario_files=expand_scenario_files(config.scenario_files),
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
    record = config.record
    to_film = record_matcher(record)
    tasks = []
    for spec in specs:
        for s in scenarios:
            for e in family_eps if suite_of[s] == GENERALISATION else episodes:
                t = EpisodeTask(spec, s, e, suite=suite_of[s])
                if record and to_film(t):
                    path = _video_path(t, config.video_dir, settings.split, config.video_format)
                    t = EpisodeTask(spec, s, e, str(path), suite=suite_of[s])
                tasks.append(t)
    writer = None
    done: dict[tuple[str, str, int], EpisodeRecord] = {}
    if config.records_path is not None:
        writer = RecordWriter(
            config.records_path,
            settings.as_dict(),
            resume=config.resume,
            overwrite=config.overwrite,
            controllers={c.label: {"name": c.name, "kwargs": dict(c.kwargs)} for c in specs},
        )
        for r in writer.existing:  # file order: a later ok record supersedes an earlier one
            if r["status"] == "ok":
                done[(r["controller"], r["scenario"], int(r["episode"]))] = r
    wanted = {t.key for t in tasks}
    todo = [t for t in tasks if t.key not in done]
    results = [r for k, r in done.items() if k in wanted]
    bar = _progress(len(tasks), len(tasks) - len(todo), config.progress)
    try:
        if todo:
            for rec in run_tasks(
                todo,
                settings,
                backend=config.backend,
                workers=config.workers,
                ray_address=config.ray_address,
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
    summary: list[SummaryRow] = []
    for suite, names in suites.items():
        mine = [r for r in results if r["scenario"] in names]
        summary += [{**row, "suite": suite} for row in summarize(mine, labels, names)]
    resumed = len(tasks) - len(todo)
    return EvaluationResult(results, summary, labels, scenarios, settings, resumed, suites)


def _progress(
    total: int, initial: int, enabled: bool | None
) -> Callable[[EpisodeRecord | None], None]:
    """A progress bar (tqdm when installed, else one stderr line); ``None`` closes it."""
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return lambda rec: None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the rl extra
        count = [initial]

        def plain(rec: EpisodeRecord | None) -> None:
            if rec is None:
                print(file=sys.stderr)
                return
            count[0] += 1
            print(f"\r{count[0]}/{total} episodes", end="", file=sys.stderr, flush=True)

        return plain
    bar = tqdm(total=total, initial=initial, unit="ep", dynamic_ncols=True)

    def update(rec: EpisodeRecord | None) -> None:
        if rec is None:
            bar.close()
            return
        bar.set_postfix_str(f"{rec['controller']} {rec['scenario']}", refresh=False)
        bar.update(1)

    return update
