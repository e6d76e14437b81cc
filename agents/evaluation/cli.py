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

import json
import os
import shlex
import sys
import time
from pathlib import Path

from agents.evaluation.aggregate import suite_aggregates
from agents.evaluation.config import parse_config
from agents.evaluation.plots import report_plots
from agents.evaluation.report import format_table, write_markdown
from agents.evaluation.runner import EvaluationResult, evaluate
from agents.evaluation.suites import FILES, GENERALISATION, LIBRARY
from agents.evaluation.summary import rows_as_dicts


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
    config = parse_config(argv)
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("MPLBACKEND", "Agg")
    records = Path(config.records_path or "")
    try:
        if config.append and not Path(config.append).is_file():
            raise ValueError(f"--append: no such markdown file {config.append!r}")
        t0 = time.perf_counter()
        result = evaluate(config)
        elapsed = time.perf_counter() - t0
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(suite_tables(result))
    n_fail = sum(1 for r in result.records if r["status"] != "ok")
    print(
        f"\n{len(result.records)} episodes ({n_fail} failed) in {elapsed:.1f} s; records: {records}"
    )
    if config.summary_json:
        Path(config.summary_json).parent.mkdir(parents=True, exist_ok=True)
        Path(config.summary_json).write_text(json.dumps(rows_as_dicts(result.summary), indent=1))
    if config.out:
        out = Path(config.out)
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
        appendix = Path(config.append).read_text(encoding="utf-8") if config.append else ""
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
