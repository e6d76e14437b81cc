"""Command line of the evaluation (``scripts/evaluate.py`` calls :func:`main`).

Example (what the README's main command, ``make eval``, runs)::

    python -m scripts.evaluate --workers 2 --overwrite --out results/report.md

runs the default controllers on the default scenarios with paired seeds, prints the summary table,
appends per-episode records to ``--records`` (JSONL; ``--resume`` continues an interrupted run) and
writes the markdown report with PNG plots. The committed report ``docs/results.md`` names the
command that generated it at its top.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

from agents.evaluation.backends import BACKENDS
from agents.evaluation.report import format_table, plot, write_markdown
from agents.evaluation.runner import evaluate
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


def _csv(value: str) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="evaluate",
        description="Evaluate controllers on the scenario library with paired seeds.",
    )
    p.add_argument(
        "--controllers",
        type=_csv,
        default=list(DEFAULT_CONTROLLERS),
        help="comma-separated registry names (sb3:PATH for a saved model); "
        f"default {','.join(DEFAULT_CONTROLLERS)}",
    )
    p.add_argument(
        "--controller-kwargs",
        default="{}",
        help='JSON {"name": {kwargs}} passed to agents.make per controller',
    )
    p.add_argument(
        "--scenarios",
        type=_csv,
        default=list(DEFAULT_SCENARIOS),
        help=f"comma-separated scenario names; default {','.join(DEFAULT_SCENARIOS)}",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=DEFAULT_EPISODES,
        help="episodes per controller x scenario (paired seeds)",
    )
    p.add_argument("--seed", type=int, default=0, help="base seed of the paired episode seeds")
    p.add_argument(
        "--perception",
        default="default",
        help="perception preset (none, low, default, high) or 'truth' for ground truth",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="episode time limit [s] (default: each scenario's)",
    )
    p.add_argument("--workers", type=int, default=1, help="parallel workers")
    p.add_argument("--backend", choices=BACKENDS, default="local", help="local processes or ray")
    p.add_argument(
        "--ray-address",
        default=None,
        help="address of a running Ray cluster (default: start a local one)",
    )
    p.add_argument(
        "--records",
        default="results/records.jsonl",
        help="JSONL file the per-episode records are appended to",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the records file, skipping finished episodes",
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
    p.add_argument("--summary-json", default=None, help="also write the summary rows as JSON")
    p.add_argument(
        "--record",
        action="append",
        default=[],
        metavar="CTRL:SCENARIO:EPISODE",
        help="film matching episodes (globs allowed, e.g. 'davg_lmpc:sudden_*:0')",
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


def main(argv: list[str] | None = None) -> int:
    """Run the evaluation CLI; returns 0 on success, 2 on bad input (message on stderr)."""
    args = build_parser().parse_args(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        kwargs = json.loads(args.controller_kwargs)
        if not isinstance(kwargs, dict):
            raise ValueError("--controller-kwargs must be a JSON object {name: {kwargs}}")
        specs = [(c, c, kwargs.get(c, {})) for c in args.controllers]
        if args.append and not Path(args.append).is_file():
            raise ValueError(f"--append: no such markdown file {args.append!r}")
        perception = None if args.perception in ("truth", "None") else args.perception
        records = Path(args.records)
        if args.overwrite and records.exists() and not args.resume:
            records.unlink()
        t0 = time.perf_counter()
        result = evaluate(
            specs,
            args.scenarios,
            args.episodes,
            base_seed=args.seed,
            perception=perception,
            time_limit=args.time_limit,
            imports=args.imports,
            backend=args.backend,
            workers=args.workers,
            ray_address=args.ray_address,
            records_path=records,
            resume=args.resume,
            record=args.record,
            video_dir=args.video_dir,
            video_format=args.video_format,
            progress=None if not args.no_progress else False,
        )
        elapsed = time.perf_counter() - t0
    except (ValueError, json.JSONDecodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(format_table(result.summary))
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
        pngs = plot(result, out.parent / f"{out.stem}_plots", prefix="eval")
        command = "python -m scripts.evaluate " + shlex.join(sys.argv[1:] if argv is None else argv)
        appendix = Path(args.append).read_text(encoding="utf-8") if args.append else ""
        write_markdown(
            result, out, command.strip(), pngs, elapsed, resumed=result.resumed, appendix=appendix
        )
        print(f"report: {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
