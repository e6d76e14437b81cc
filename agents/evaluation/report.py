"""The summary as text and markdown tables, and the markdown report: per suite its table, the
rliable aggregates (:mod:`.aggregate`) and the Pareto plots, under a header stating the protocol
(command, suites, split, instances, seeds, perception, ball_known, wall time). The plots
themselves are drawn by :mod:`.plots`."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.evaluation.schema import EpisodeRecord, RowKey, ShieldKey, SummaryRow
from agents.evaluation.stats import Estimate
from agents.evaluation.summary import DEFAULT_SUITE, suite_of

if TYPE_CHECKING:
    from agents.evaluation.runner import EvaluationResult

#: (header, row key); None: the collisions by type in one cell.
COLUMNS: tuple[tuple[str, RowKey | None], ...] = (
    ("controller", "controller"),
    ("scenario", "scenario"),
    ("n", "episodes"),
    ("fail", "failed"),
    ("success", "success"),
    ("collisions", "collisions"),
    ("robot/human/wall", None),
    ("t_ball med [s]", "time_to_ball"),
    ("t_sight [s]", "time_to_first_sight"),
    ("t_appr [s]", "approach_time"),
    ("path [m]", "path_length"),
    ("min clear [m]", "min_clearance"),
)


def _num(v: float, digits: int) -> str:
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return ">T" if v > 0 else "-inf"
    return f"{v:.{digits}f}"


def fmt(est: Estimate, digits: int = 2) -> str:
    """``value [low, high]``."""
    if est.n == 0:
        return "-"
    if math.isnan(est.low):
        return _num(est.value, digits)
    return f"{_num(est.value, digits)} [{_num(est.low, digits)}, {_num(est.high, digits)}]"


KM_COLUMNS = ("time_to_ball", "time_to_first_sight", "approach_time")


def table_rows(rows: Sequence[SummaryRow]) -> list[list[str]]:
    """Header and cells of the table; a ``suite`` column first when the rows span suites."""
    columns = list(COLUMNS)
    if len({r.get("suite", DEFAULT_SUITE) for r in rows}) > 1:
        columns.insert(0, ("suite", "suite"))
    out = [[c for c, _ in columns]]
    for r in rows:
        line = []
        for _, key in columns:
            if key is None:
                by_type = (r["collisions_robot"], r["collisions_human"], r["collisions_wall"])
                line.append("/".join(_num(e.value, 2) for e in by_type))
            elif key not in r:  # rows summarised before the metric existed
                line.append("-")
            elif isinstance(value := r[key], Estimate):
                line.append(fmt(value, 1 if key in KM_COLUMNS else 2))
            else:
                line.append(str(value))
        out.append(line)
    return out


def format_table(rows: Sequence[SummaryRow]) -> str:
    """Fixed-width text table of summary rows (95% CIs in brackets)."""
    cells = table_rows(rows)
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(rows: Sequence[SummaryRow]) -> str:
    cells = table_rows(rows)
    head = "| " + " | ".join(cells[0]) + " |"
    sep = "|" + "|".join("---" for _ in cells[0]) + "|"
    body = ["| " + " | ".join(r) + " |" for r in cells[1:]]
    return "\n".join([head, sep, *body])


SHIELD_COLUMNS: tuple[tuple[str, ShieldKey], ...] = (
    ("intervention rate", "shield_intervention_rate"),
    ("mean change", "shield_command_change_mean"),
    ("max change", "shield_command_change_max"),
    ("QP failures/ep", "shield_qp_failures"),
)


def shield_table(rows: Sequence[SummaryRow]) -> str:
    """Markdown table of the shield metrics of the rows that have them ("" if none): share of
    ticks changed, mean and max change of the normalised (vx, vy, omega) action, QP failures."""
    rows = [r for r in rows if "shield_intervention_rate" in r]
    if not rows:
        return ""
    head = ["controller", "scenario", *(c for c, _ in SHIELD_COLUMNS)]
    body = [[r["controller"], r["scenario"], *(fmt(r[k]) for _, k in SHIELD_COLUMNS)] for r in rows]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(b) + " |" for b in body])


SUITE_TITLES = {
    "library": "Library scenes",
    "generalisation": "Generalisation families",
    "files": "Scenario files",
}


def _suites(result: EvaluationResult) -> dict[str, list[str]]:
    """Suite -> scenario names, from ``result.suites`` or (older results) the records."""
    suites = getattr(result, "suites", None)
    if suites:
        return {k: list(v) for k, v in suites.items()}
    out: dict[str, list[str]] = {}
    for s in result.scenarios:
        suite = next((suite_of(r) for r in result.records if r["scenario"] == s), DEFAULT_SUITE)
        out.setdefault(suite, []).append(s)
    return out


def _counts(records: Sequence[EpisodeRecord], names: Sequence[str]) -> str:
    """The number of distinct episodes per scenario (one number when they all agree)."""
    per = {s: len({int(r["episode"]) for r in records if r["scenario"] == s}) for s in names}
    values = sorted(set(per.values()))
    if len(values) == 1:
        return str(values[0])
    return ", ".join(f"{s}: {n}" for s, n in per.items())


def _perception(s: Any) -> str:
    p = getattr(s, "perception", "default")
    return "ground truth" if p is None else f"`{p}`"


def header_lines(
    result: EvaluationResult, command: str, elapsed: float = 0.0, resumed: int = 0
) -> list[str]:
    """The protocol: command, suites (split, instances/episodes), seeds, perception,
    ball_known, time limit, episode count and wall time."""
    s = result.settings
    split = getattr(s, "split", None)
    ball_known = getattr(s, "ball_known", None)
    base = getattr(s, "base_seed", 0)
    n_eps = len(result.records)
    failed = sum(1 for r in result.records if r["status"] != "ok")
    lines = ["# Evaluation results", "", "Generated by:", "", "```", command, "```", ""]
    lines += [
        "Task GoToBall, one controlled robot (`blue_0`). Controllers: "
        + ", ".join(f"`{c}`" for c in result.controllers)
        + ".",
        "",
    ]
    for suite, names in _suites(result).items():
        recs = [r for r in result.records if suite_of(r) == suite]
        n = _counts(recs, names)
        if suite == "generalisation":
            lines.append(
                f"- Suite `generalisation`: {len(names)} families ({', '.join(names)}), {n} "
                f"instances per family from split `{split or 'validation'}` (`test` is for "
                "reporting only: nothing is tuned or selected on it). Instance i of a family is "
                "`make_instance(family, split, i)`, drawn from the split's own seed stream "
                "(independent of the base seed): the same scene for every controller."
            )
        else:
            lines.append(
                f"- Suite `{suite}`: {len(names)} scenes ({', '.join(names)}), {n} "
                "episodes per scene."
            )
    lines += [
        f"- Seeds: base seed {base}. Episode e of scenario s resets the env with "
        "`SeedSequence([base_seed, crc32(s), e])` (generalisation: split words appended) and "
        "each controller with its own stream (`crc32(label)` appended): the same env seed for "
        "every controller (paired), whatever the worker count or backend.",
        f"- Perception {_perception(s)}; ball_known "
        f"{'not recorded' if ball_known is None else f'`{bool(ball_known)}`'}; time limit "
        f"{getattr(s, 'time_limit', None) or 'per scenario'}.",
        f"- {n_eps} episodes ({failed} failed){_timing(elapsed, resumed)}.",
        "",
        "Values are means with 95% bootstrap CIs in brackets. Times are Kaplan–Meier medians "
        "with right-censoring (`>T`: fewer than half the episodes got there): `t_ball` time "
        "to ball (censored at the time limit), `t_sight` time until the perception first "
        "reported the ball (censored at the time limit; 0 under ground truth), `t_appr` "
        "first sight to contact over the episodes in which the ball was seen (censored at "
        "the time left after first sight). `ALL` pools a controller's episodes over its "
        "suite's scenarios.",
        "",
    ]
    return lines


def _aggregates(result: EvaluationResult, aggregates: Sequence[dict[str, Any]] | None) -> Any:
    if aggregates is not None:
        return {a["suite"]: a for a in aggregates}
    from agents.evaluation.aggregate import suite_aggregates

    try:
        return {a["suite"]: a for a in suite_aggregates(result)}
    except ImportError as exc:
        return str(exc)


def write_markdown(
    result: EvaluationResult,
    path: str | Path,
    command: str,
    plots: Sequence[Path] = (),
    elapsed: float = 0.0,
    resumed: int = 0,
    appendix: str = "",
    aggregates: Sequence[dict[str, Any]] | None = None,
) -> Path:
    """A results page: the protocol header, then per suite its table, its aggregates
    (``aggregates`` from :func:`agents.evaluation.aggregate.suite_aggregates`, computed here
    when None; a note when rliable is missing) and its Pareto/IQM plots (the ``plots`` named
    ``*_pareto_<suite>``/``*_iqm_<suite>``), then the other plots and ``appendix`` (markdown
    written by people: the reading of the numbers). Plot paths are written relative to it."""
    from agents.evaluation.aggregate import aggregate_markdown

    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    lines = header_lines(result, command, elapsed, resumed)
    aggs = _aggregates(result, aggregates)
    placed: set[Path] = set()

    def image(q: Path) -> list[str]:
        placed.add(q)
        return [f"![{Path(q).stem}]({os.path.relpath(q, p.parent)})", ""]

    for suite in _suites(result):
        rows = [r for r in result.summary if r.get("suite", DEFAULT_SUITE) == suite]
        title = SUITE_TITLES.get(suite, suite)
        if suite == "generalisation":
            title += f" (split `{getattr(result.settings, 'split', 'validation')}`)"
        lines += [f"## {title}", "", markdown_table(rows), ""]
        shield = shield_table(rows)
        if shield:
            lines += ["### Safety shield (agents.shield)", "", shield, ""]
        lines += ["### Aggregates over tasks (IQM, probability of improvement)", ""]
        if isinstance(aggs, str):
            lines += [f"Not computed: {aggs}", ""]
        elif suite in aggs:
            lines += [aggregate_markdown(aggs[suite]), ""]
        for q in plots:
            if Path(q).stem.endswith(f"_iqm_{suite}"):
                lines += image(q)
        pareto = [q for q in plots if Path(q).stem.endswith(f"_pareto_{suite}")]
        if pareto:
            lines += [
                "### Time to ball vs collisions (Pareto)",
                "",
                "KM median time to ball against collisions per episode, 95% CI whiskers; "
                "lower-left is better, filled points are on the Pareto front.",
                "",
            ]
            for q in pareto:
                lines += image(q)
    errors = sorted(
        {
            (r["controller"], r["scenario"], r["error"])
            for r in result.records
            if r["status"] != "ok"
        }
    )
    if errors:
        lines += ["Failed episodes (controller, scenario, error):", ""]
        lines += [f"- {c}, {sc}: `{e}`" for c, sc, e in errors[:20]]
        lines.append("")
    rest = [q for q in plots if q not in placed]
    if rest:
        lines += ["## Plots", ""]
        for q in rest:
            lines += image(q)
    if appendix:
        lines += [appendix.rstrip(), ""]
    p.write_text("\n".join(lines), encoding="utf-8")
    return p


def _timing(elapsed: float, resumed: int) -> str:
    if not elapsed:
        return ""
    if resumed:
        return f"; {resumed} episodes resumed from the records file, {elapsed:.0f} s for the rest"
    return f"; wall time {elapsed:.0f} s"
