"""``EvalConfig``: everything one evaluation run needs, as one frozen dataclass; the evaluation
CLI is generated from its fields (one option per field, help from the field's metadata), as the
training CLI is from :class:`agents.rl.config.TrainConfig`.

Values are checked when the config is built (ranges, choices, types: ``ValueError`` naming the
field); controller and scenario *names* are checked by :func:`agents.evaluation.runner.evaluate`,
which builds every controller once before any episode runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from numbers import Integral
from typing import Any

from agents.evaluation.argtypes import (
    csv_list,
    families_arg,
    perception_arg,
    positive_int,
    seed_arg,
    split_arg,
    suites_arg,
    time_limit_arg,
)
from agents.evaluation.backends import BACKENDS
from agents.evaluation.checks import check_seed, check_time_limit, check_workers
from agents.evaluation.episode import ControllerSpec
from agents.evaluation.suites import GENERALISATION, LIBRARY, check_perception, check_split

DEFAULT_CONTROLLERS = ("davg_lmpc", "davg_nmpc", "straight_chaser", "potential_field", "random")
DEFAULT_SCENARIOS = (
    "paper_fig10",
    "start_inside_obstacle",
    "sudden_obstacle",
    "opponent_crossing",
    "crowded_ball",
    "gotoball_default",
)
DEFAULT_EPISODES = 20
DEFAULT_INSTANCES = 10
VIDEO_FORMATS = ("gif", "mp4")


def _f(default: Any, help: str, *, cli: bool = True, **opts: Any) -> Any:
    """A field with its help line and how the CLI takes it (``opts``: ``flag``, ``parse``,
    ``action`` "append" | "store_true" | "store_false", ``choices``, ``metavar``,
    ``cli_default`` when the command line's default differs from the Python API's)."""
    meta = {"help": help, "cli": cli, **opts}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=meta)
    return field(default=default, metadata=meta)


def _json_kwargs(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON ({exc})") from None
    if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
        raise argparse.ArgumentTypeError('must be a JSON object {"name": {kwargs}}')
    return value


@dataclass(frozen=True)
class EvalConfig:
    """What to evaluate, how, and where the records and the report go."""

    controllers: tuple[Any, ...] = _f(
        DEFAULT_CONTROLLERS,
        "comma-separated registry names (sb3:PATH for a saved model); in Python also "
        "(name, kwargs), (label, name, kwargs) or ControllerSpec",
        parse=csv_list,
    )
    controller_kwargs: Mapping[str, Mapping[str, Any]] = _f(
        {},
        'JSON {"name": {kwargs}} passed to agents.make per controller (checked against the '
        "constructor before any episode runs; stored in the records header)",
        parse=_json_kwargs,
    )
    suites: tuple[str, ...] | None = _f(
        None,
        "library (the named --scenarios) and/or generalisation (the --families); repeatable or "
        "comma-separated; default library, or only the files when --scenario-file is given",
        flag="--suite",
        parse=suites_arg,
        action="append",
        metavar="SUITE",
    )
    scenarios: tuple[str, ...] | None = _f(
        None,
        f"library suite: comma-separated scenario names; default {','.join(DEFAULT_SCENARIOS)}",
        parse=csv_list,
    )
    episodes: int | tuple[int, ...] = _f(
        DEFAULT_EPISODES,
        "library and files suites: episodes per controller x scenario (paired seeds); in "
        "Python also a tuple of episode indices",
        parse=positive_int,
    )
    families: tuple[str, ...] | None = _f(
        None, "generalisation suite: comma-separated family names (default all)", parse=families_arg
    )
    instances: int | tuple[int, ...] | None = _f(
        None,
        "generalisation suite: instances 0..N-1 per family, the same for every controller; in "
        "Python also a tuple of instance indices, or None for the same as episodes",
        parse=positive_int,
        cli_default=DEFAULT_INSTANCES,
    )
    split: str = _f(
        "validation",
        "generalisation suite: train, validation or test (test is for reporting only: never "
        "tune or select on it)",
        parse=split_arg,
    )
    scenario_files: tuple[str, ...] = _f(
        (),
        "a scenario TOML file or a folder of *.toml (repeatable): suite files, --episodes each",
        flag="--scenario-file",
        action="append",
        metavar="PATH",
    )
    base_seed: int = _f(
        0, "base seed (>= 0) of the paired seeds", flag="--seed", parse=seed_arg, metavar="SEED"
    )
    perception: str | Mapping[str, Any] | None = _f(
        "default",
        "perception preset (none, low, default, high) or 'truth' for ground truth; in Python "
        "also None, a dict or a PerceptionConfig",
        parse=perception_arg,
    )
    ball_known: bool = _f(
        False,
        "the robot is told the true ball position (ball_known in the perception config; no "
        "effect under ground truth)",
        action="store_true",
    )
    time_limit: float | None = _f(
        None, "episode time limit [s] > 0 (default: each scenario's)", parse=time_limit_arg
    )
    env_kwargs: Mapping[str, Any] = _f({}, "extra keyword arguments of every env", cli=False)
    workers: int = _f(1, "parallel workers (>= 1)", parse=positive_int)
    backend: str = _f("local", "local processes or ray", choices=BACKENDS)
    ray_address: str | None = _f(
        None, "address of a running Ray cluster (default: start a local one)"
    )
    records_path: str | None = _f(
        None,
        "JSONL file the per-episode records are appended to (first line: the run header); "
        "None: no file",
        flag="--records",
        cli_default="results/records.jsonl",
        metavar="PATH",
    )
    resume: bool = _f(
        False,
        "continue the records file (same settings and controller kwargs), skipping finished "
        "episodes; failed ones run again",
        action="store_true",
    )
    overwrite: bool = _f(False, "start the records file afresh", action="store_true")
    record: tuple[str, ...] = _f(
        (),
        "film matching episodes (globs allowed, e.g. 'davg_lmpc:sudden_*:0'; split from the "
        "right, so CTRL may contain ':'; for a family EPISODE is the instance index)",
        action="append",
        metavar="CTRL:SCENARIO:EPISODE",
    )
    video_dir: str = _f("videos", "where --record writes videos")
    video_format: str = _f("gif", "video format of --record", choices=VIDEO_FORMATS)
    imports: tuple[str, ...] = _f(
        (),
        "import MODULE first in every worker (to register custom controllers)",
        flag="--import",
        action="append",
        metavar="MODULE",
    )
    progress: bool | None = _f(
        None,
        "progress bar (None: when stderr is a terminal)",
        flag="--no-progress",
        action="store_false",
    )
    out: str | None = _f(
        None, "markdown report path (plots go beside it in <stem>_plots/); none if omitted"
    )
    append: str | None = _f(
        None,
        "a markdown file appended to the --out report (e.g. the reading of the results)",
        metavar="MARKDOWN",
    )
    summary_json: str | None = _f(
        None,
        "also write the summary rows as JSON (one per suite x controller x scenario, with a "
        "pooled ALL row per suite and controller)",
    )

    def __post_init__(self) -> None:
        for name in ("controllers", "scenario_files", "record", "imports"):
            value = getattr(self, name)
            if isinstance(value, str):
                raise ValueError(f"{name} must be a sequence, got the string {value!r}")
            object.__setattr__(self, name, tuple(value))
        for name in ("suites", "scenarios", "families"):
            value = getattr(self, name)
            if isinstance(value, str):
                raise ValueError(f"{name} must be a sequence of names, got the string {value!r}")
            if value is not None:
                object.__setattr__(self, name, tuple(value))
        if not self.controllers:
            raise ValueError("controllers must name at least one controller")
        object.__setattr__(self, "episodes", _episodes(self.episodes, "episodes"))
        if self.instances is not None:
            object.__setattr__(self, "instances", _episodes(self.instances, "instances"))
        check_seed(self.base_seed)
        check_workers(self.workers)
        object.__setattr__(self, "time_limit", check_time_limit(self.time_limit))
        check_split(self.split)
        check_perception(self.perception, bool(self.ball_known))
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {list(BACKENDS)}, got {self.backend!r}")
        if self.video_format not in VIDEO_FORMATS:
            raise ValueError(
                f"video_format must be one of {list(VIDEO_FORMATS)}, got {self.video_format!r}"
            )
        if self.suites is not None:
            bad = [s for s in self.suites if s not in (LIBRARY, GENERALISATION)]
            if bad or not self.suites:
                raise ValueError(
                    f"suites must be library and/or generalisation, got {list(self.suites)}"
                )
            if self.scenarios is not None and LIBRARY not in self.suites:
                raise ValueError("scenarios (--scenarios) need the library suite (--suite library)")
            if self.families is not None and GENERALISATION not in self.suites:
                raise ValueError(
                    "families (--families) need the generalisation suite (--suite generalisation)"
                )

    # -- what to run ---------------------------------------------------------------------------

    def scenario_names(self) -> list[str]:
        """The library scenarios, families and scenario files' scenarios to run, in order:
        ``suites`` when given, else the library when ``scenarios`` is given or nothing else is,
        and the generalisation suite when ``families`` is given; the files' scenarios last.

        :raises ValueError: a scenario file that does not exist or does not load.
        """
        from agents.evaluation.suites import expand_scenario_files, load_scenario_files
        from soccer_env.scenarios.families import family_names

        if self.suites is None:
            chosen = set()
            if self.scenarios is not None or not (self.scenario_files or self.families):
                chosen.add(LIBRARY)
            if self.families is not None:
                chosen.add(GENERALISATION)
        else:
            chosen = set(self.suites)
        names: list[str] = []
        if LIBRARY in chosen:
            names += list(self.scenarios if self.scenarios is not None else DEFAULT_SCENARIOS)
        if GENERALISATION in chosen:
            names += list(self.families if self.families is not None else family_names())
        files = load_scenario_files(expand_scenario_files(self.scenario_files))
        return names + [n for n in files if n not in names]

    def controller_specs(self) -> list[ControllerSpec]:
        """The controllers as specs, ``controller_kwargs`` merged in by name."""
        specs = [ControllerSpec.parse(c) for c in self.controllers]
        names = [s.label for s in specs]
        for name, kwargs in self.controller_kwargs.items():
            if name not in names:
                close = difflib.get_close_matches(name, names, n=1)
                hint = f" Did you mean {close[0]!r}?" if close else ""
                raise ValueError(
                    f"controller_kwargs: {name!r} is not one of the controllers.{hint} "
                    f"Controllers: {names}"
                )
            if not isinstance(kwargs, Mapping):
                raise ValueError(f"controller_kwargs[{name!r}] must be a dict, got {kwargs!r}")
        return [
            dataclasses.replace(
                s,
                kwargs=tuple(sorted({**dict(s.kwargs), **self.controller_kwargs[s.label]}.items())),
            )
            if s.label in self.controller_kwargs
            else s
            for s in specs
        ]

    def replace(self, **changes: Any) -> EvalConfig:
        return dataclasses.replace(self, **changes)


def _episodes(value: Any, what: str) -> int | tuple[int, ...]:
    """A count >= 1 or distinct indices >= 0."""
    if isinstance(value, bool):
        raise ValueError(f"{what} must be a count >= 1 or episode indices, got {value!r}")
    if isinstance(value, Integral):
        if value < 1:
            raise ValueError(f"{what} (per scenario) must be >= 1, got {value}")
        return int(value)
    if isinstance(value, str) or not isinstance(value, Sequence | range):
        raise ValueError(f"{what} must be a count >= 1 or episode indices, got {value!r}")
    eps = tuple(int(e) for e in value)
    if not eps or any(e < 0 for e in eps) or len(set(eps)) != len(eps):
        raise ValueError(f"{what} must be distinct episode indices >= 0, got {list(eps)}")
    return eps


# -- CLI ---------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """One option per CLI field of :class:`EvalConfig` (``--kebab-case`` unless it names its
    flag), with the field's help and its command-line default."""
    p = argparse.ArgumentParser(
        prog="evaluate",
        description="Evaluate controllers with paired seeds on the scenario library, the "
        "procedural generalisation families and/or scenario TOML files.",
    )
    for f in dataclasses.fields(EvalConfig):
        meta = f.metadata
        if not meta.get("cli", True):
            continue
        flag = meta.get("flag", "--" + f.name.replace("_", "-"))
        if "cli_default" in meta:
            default = meta["cli_default"]
        elif f.default is not dataclasses.MISSING:
            default = f.default
        else:
            factory = f.default_factory
            assert callable(factory)  # every EvalConfig field has a default or a default_factory
            default = factory()
        kw: dict[str, Any] = {"dest": f.name, "help": meta["help"]}
        action = meta.get("action")
        if action in ("store_true", "store_false"):
            kw["action"] = action
            kw["default"] = default if action == "store_true" else None
        else:
            if action == "append":
                kw["action"] = "append"
                kw["default"] = None
            else:
                kw["default"] = default
            for key in ("choices", "metavar"):
                if key in meta:
                    kw[key] = meta[key]
            if "parse" in meta:
                kw["type"] = meta["parse"]
        if isinstance(default, tuple) and default and action != "append":
            kw["help"] += f"; default {','.join(map(str, default))}"
        elif default not in (None, (), False, {}) and action is None:
            kw["help"] += (
                f"; default {default!r}" if isinstance(default, str) else f"; default {default}"
            )
        p.add_argument(flag, **kw)
    return p


def config_from_args(args: argparse.Namespace) -> EvalConfig:
    """The :class:`EvalConfig` of parsed CLI arguments (repeated options concatenated)."""
    values = dict(vars(args))
    if values.get("suites") is not None:
        values["suites"] = [s for group in values["suites"] for s in group]
    for name in ("scenario_files", "record", "imports"):
        values[name] = values.get(name) or ()
    if values.get("progress") is None:
        values.pop("progress", None)
    return EvalConfig(**values)


def parse_config(argv: Sequence[str] | None = None) -> EvalConfig:
    """Parse command-line arguments into an :class:`EvalConfig` (usage error on a bad value)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return config_from_args(args)
    except ValueError as exc:
        parser.error(str(exc))
        raise  # pragma: no cover - parser.error exits
