"""Command line of the evaluation (``scripts/evaluate.py`` calls :func:`main`).

Example (what the README's main command, ``make eval``, runs)::

    python -m scripts.evaluate --workers 2 --overwrite --out results/report.md

runs the default controllers on the default library scenarios with paired seeds, prints the
summary table, appends per-episode records to ``--records`` (JSONL; ``--resume`` continues an
interrupted run) and writes the markdown report with PNG plots. The committed report
``docs/results.md`` names the command that generated it at its top.

Suites (one summary table each):

- ``--suite library`` (default): ``--scenarios``, ``--episodes`` seeded draws each.
- ``--suite generalisation``: the procedural families (``--families``, default all), instances
  ``0..N-1`` (``--instances N``) of ``--split`` (default ``validation``; ``test`` is for reporting
  only: tune and select on ``train``/``validation``).
- ``--scenario-file PATH`` (repeatable; a TOML file or a folder of them): suite ``files``,
  ``--episodes`` each. Without an explicit ``--suite`` only the files run.

``--suite`` may be repeated or comma-separated; without it, ``--families`` alone selects the
generalisation suite and ``--scenarios`` the library. ``--ball-known`` reports the true ball
position to the robot (``ball_known`` in the perception config). ``--record CTRL:SCENARIO:EPISODE``
is split from the right (labels may contain ``:``); video names keep only ``[A-Za-z0-9._-]``.

Integrity: bad options (unknown names or controller keywords, perception presets, time limits
<= 0 or not finite, negative seeds, fewer than one worker) are rejected before any episode runs
and before the records file is created or truncated. ``--resume`` needs a records file that starts
with its run header and has the same settings and controller specs; failed episodes run again.
Local worker processes exit when this process dies.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from agents.evaluation.aggregate import suite_aggregates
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
from agents.evaluation.plots import report_plots
from agents.evaluation.report import format_table, write_markdown
from agents.evaluation.runner import EvaluationResult, evaluate
from agents.evaluation.suites import FILES, GENERALISATION, LIBRARY
from agents.evaluation.summary import rows_as_dicts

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


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="evaluate",
        description="Evaluate controllers with paired seeds on the scenario library, the "
        "procedural generalisation families and/or scenario TOML files.",
    )
    p.add_argument(
        "--controllers",
        type=csv_list,
        default=list(DEFAULT_CONTROLLERS),
        help="comma-separated registry names (sb3:PATH for a saved model); "
        f"default {','.join(DEFAULT_CONTROLLERS)}",
    )
    p.add_argument(
        "--controller-kwargs",
        default="{}",
        help='JSON {"name": {kwargs}} passed to agents.make per controller (checked against '
        "the constructor before any episode runs; stored in the records header)",
    )
    p.add_argument(
        "--suite",
        dest="suites",
        type=suites_arg,
        action="append",
        default=None,
        metavar="SUITE",
        help="library (the named --scenarios) and/or generalisation (the --families); "
        "repeatable or comma-separated; default library, or only the files when "
        "--scenario-file is given",
    )
    p.add_argument(
        "--scenarios",
        type=csv_list,
        default=None,
        help="library suite: comma-separated scenario names; "
        f"default {','.join(DEFAULT_SCENARIOS)}",
    )
    p.add_argument(
        "--episodes",
        type=positive_int,
        default=DEFAULT_EPISODES,
        help="library and files suites: episodes per controller x scenario (paired seeds); "
        f"default {DEFAULT_EPISODES}",
    )
    p.add_argument(
        "--families",
        type=families_arg,
        default=None,
        help="generalisation suite: comma-separated family names (default all)",
    )
    p.add_argument(
        "--instances",
        type=positive_int,
        default=DEFAULT_INSTANCES,
        help="generalisation suite: instances 0..N-1 per family, the same for every "
        f"controller; default {DEFAULT_INSTANCES}",
    )
    p.add_argument(
        "--split",
        type=split_arg,
        default="validation",
        help="generalisation suite: train, validation (default) or test (test is for reporting "
        "only: never tune or select on it)",
    )
    p.add_argument(
        "--scenario-file",
        dest="scenario_files",
        action="append",
        default=[],
        metavar="PATH",
        help="a scenario TOML file or a folder of *.toml (repeatable): suite files, "
        "--episodes each",
    )
    p.add_argument("--seed", type=seed_arg, default=0, help="base seed (>= 0) of the paired seeds")
    p.add_argument(
        "--perception",
        type=perception_arg,
        default="default",
        help="perception preset (none, low, default, high) or 'truth' for ground truth",
    )
    p.add_argument(
        "--ball-known",
        action="store_true",
        help="the robot is told the true ball position (ball_known in the perception config; "
        "no effect under --perception truth)",
    )
    p.add_argument(
        "--time-limit",
        type=time_limit_arg,
        default=None,
        help="episode time limit [s] > 0 (default: each scenario's)",
    )
    p.add_argument("--workers", type=positive_int, default=1, help="parallel workers (>= 1)")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local processes or ray")
    p.add_argument(
        "--ray-address",
        default=None,
        help="address of a running Ray cluster (default: start a local one)",
    )
    p.add_argument(
        "--records",
        default="results/records.jsonl",
        help="JSONL file the per-episode records are appended to (first line: the run header)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the records file (same settings and controller kwargs), skipping "
        "finished episodes; failed ones run again",
    )
    p.add_argument("--overwrite", action="store_true", help="start the records file afresh")
    p.add_argument(
        "--out",
        default=None,
        help="markdown report path (plots go beside it in <stem>_plots/); none if omitted",
    )
    p.add_argument(
        "--append",
        default=None,
        metavar="MARKDOWN",
        help="a markdown file appended to the --out report (e.g. the reading of the results)",
    )
    p.add_argument(
        "--summary-json",
        default=None,
        help="also write the summary rows as JSON (one per suite x controller x scenario, "
        "with a pooled ALL row per suite and controller)",
    )
    p.add_argument(
        "--record",
        action="append",
        default=[],
        metavar="CTRL:SCENARIO:EPISODE",
        help="film matching episodes (globs allowed, e.g. 'davg_lmpc:sudden_*:0'; split from "
        "the right, so CTRL may contain ':'; for a family EPISODE is the instance index)",
    )
    p.add_argument("--video-dir", default="videos", help="where --record writes videos")
    p.add_argument("--video-format", choices=("gif", "mp4"), default="gif")
    p.add_argument(
        "--import",
        dest="imports",
        action="append",
        default=[],
        metavar="MODULE",
        help="import MODULE first in every worker (to register custom controllers)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def select_scenarios(args: argparse.Namespace) -> list[str]:
    """The scenario/family names to run, from ``--suite``, ``--scenarios``, ``--families`` and
    ``--scenario-file`` (see the module docstring); ``ValueError`` for contradicting flags."""
    from agents.evaluation.suites import expand_scenario_files, load_scenario_files
    from soccer_env.scenarios.families import family_names

    files = list(load_scenario_files(expand_scenario_files(args.scenario_files)))
    if args.suites is None:
        chosen = set()
        if args.scenarios is not None or not (files or args.families):
            chosen.add(LIBRARY)
        if args.families is not None:
            chosen.add(GENERALISATION)
    else:
        chosen = {s for group in args.suites for s in group}
        if not chosen:
            raise ValueError("--suite: give library and/or generalisation")
        if args.scenarios is not None and LIBRARY not in chosen:
            raise ValueError("--scenarios needs the library suite (--suite library)")
        if args.families is not None and GENERALISATION not in chosen:
            raise ValueError("--families needs the generalisation suite (--suite generalisation)")
    names: list[str] = []
    if LIBRARY in chosen:
        names += args.scenarios if args.scenarios is not None else list(DEFAULT_SCENARIOS)
    if GENERALISATION in chosen:
        names += args.families if args.families is not None else list(family_names())
    return names + files


def _controller_specs(args: argparse.Namespace) -> list[tuple[str, str, dict[str, Any]]]:
    kwargs = json.loads(args.controller_kwargs)
    if not isinstance(kwargs, dict) or not all(isinstance(v, dict) for v in kwargs.values()):
        raise ValueError("--controller-kwargs must be a JSON object {name: {kwargs}}")
    for name in kwargs:
        if name not in args.controllers:
            close = difflib.get_close_matches(name, args.controllers, n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise ValueError(
                f"--controller-kwargs: {name!r} is not one of --controllers.{hint} "
                f"Controllers: {args.controllers}"
            )
    return [(c, c, kwargs.get(c, {})) for c in args.controllers]


def suite_tables(result: EvaluationResult) -> str:
    """One text table per suite, each under a heading naming it (and the split)."""
    blocks = []
    for suite in result.suites:
        rows = [r for r in result.summary if r.get("suite") == suite]
        title = {LIBRARY: "library scenarios", FILES: "scenario files"}.get(suite, suite)
        if suite == GENERALISATION:
            title = f"generalisation families (split {result.settings.split})"
        blocks.append(f"== {title} ==\n{format_table(rows)}")
    return "\n\n".join(blocks)


def main(argv: list[str] | None = None) -> int:
    """Run the evaluation CLI; returns 0 on success, 2 on bad input (message on stderr; a bad
    option value exits with argparse's usage error, status 2)."""
    args = build_parser().parse_args(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("MPLBACKEND", "Agg")
    records = Path(args.records)
    try:
        specs = _controller_specs(args)
        if args.append and not Path(args.append).is_file():
            raise ValueError(f"--append: no such markdown file {args.append!r}")
        scenarios = select_scenarios(args)
        t0 = time.perf_counter()
        result = evaluate(
            specs,
            scenarios,
            args.episodes,
            instances=args.instances,
            split=args.split,
            ball_known=args.ball_known,
            scenario_files=args.scenario_files,
            base_seed=args.seed,
            perception=args.perception,
            time_limit=args.time_limit,
            imports=args.imports,
            backend=args.backend,
            workers=args.workers,
            ray_address=args.ray_address,
            records_path=records,
            resume=args.resume,
            overwrite=args.overwrite,
            record=args.record,
            video_dir=args.video_dir,
            video_format=args.video_format,
            progress=None if not args.no_progress else False,
        )
        elapsed = time.perf_counter() - t0
    except (ValueError, json.JSONDecodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(suite_tables(result))
    n_fail = sum(1 for r in result.records if r["status"] != "ok")
    print(
        f"\n{len(result.records)} episodes ({n_fail} failed) in {elapsed:.1f} s; records: {records}"
    )
    if args.summary_json:
        Path(args.summary_json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.summary_json).write_text(json.dumps(rows_as_dicts(result.summary), indent=1))
    if args.out:
        out = Path(args.out)
        # "<stem>_plots", not "<stem>/": the repo ignores every "results/" directory.
        aggs = None
        try:
            aggs = suite_aggregates(result)
        except ImportError as exc:  # rliable missing: the report says so instead
            print(f"warning: no aggregates: {exc}", file=sys.stderr)
        plots = out.parent / f"{out.stem}_plots"
        pngs = report_plots(result, plots, prefix="eval", aggregates=aggs)
        if aggs is not None:
            (plots / "aggregates.json").write_text(json.dumps(aggs, indent=1) + "\n")
        command = "python -m scripts.evaluate " + shlex.join(sys.argv[1:] if argv is None else argv)
        appendix = Path(args.append).read_text(encoding="utf-8") if args.append else ""
        write_markdown(
            result,
            out,
            command.strip(),
            pngs,
            elapsed,
            resumed=result.resumed,
            appendix=appendix,
            aggregates=aggs,
        )
        print(f"report: {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
