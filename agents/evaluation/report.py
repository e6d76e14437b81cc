"""The summary as a text table, a markdown report and PNG plots (matplotlib, Agg backend)."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.stats import Estimate, km_curve
from agents.evaluation.summary import ALL, _values

COLUMNS = (
    ("controller", "controller"),
    ("scenario", "scenario"),
    ("n", "episodes"),
    ("fail", "failed"),
    ("success", "success"),
    ("collisions", "collisions"),
    ("robot/human/wall", None),
    ("t_ball med [s]", "time_to_ball"),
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


def table_rows(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    out = [[c for c, _ in COLUMNS]]
    for r in rows:
        line = []
        for _, key in COLUMNS:
            if key is None:
                line.append(
                    "/".join(
                        _num(r[f"collisions_{k}"].value, 2) for k in ("robot", "human", "wall")
                    )
                )
            elif isinstance(r[key], Estimate):
                line.append(fmt(r[key], 1 if key == "time_to_ball" else 2))
            else:
                line.append(str(r[key]))
        out.append(line)
    return out


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """Fixed-width text table of summary rows (95% CIs in brackets)."""
    cells = table_rows(rows)
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    cells = table_rows(rows)
    head = "| " + " | ".join(cells[0]) + " |"
    sep = "|" + "|".join("---" for _ in cells[0]) + "|"
    body = ["| " + " | ".join(r) + " |" for r in cells[1:]]
    return "\n".join([head, sep, *body])


def plot(result: Any, out_dir: str | Path, prefix: str = "eval") -> list[Path]:
    """Bar charts (collisions per episode, success rate, KM median time-to-ball, each with 95% CI
    error bars) and KM time-to-ball curves per scenario. Returns the PNG paths."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [r for r in result.summary if r["scenario"] != ALL]
    ctrls, scens = result.controllers, result.scenarios
    paths = []
    width = 0.8 / max(1, len(ctrls))
    x = np.arange(len(scens))
    for metric, label in (
        ("collisions", "collisions per episode"),
        ("success", "success rate"),
        ("time_to_ball", "median time to ball [s] (KM; censored at the time limit)"),
    ):
        fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(scens)), 4))
        for i, c in enumerate(ctrls):
            vals, lo, hi = [], [], []
            for s in scens:
                r = next((r for r in rows if r["controller"] == c and r["scenario"] == s), None)
                e = r[metric] if r else Estimate(math.nan, math.nan, math.nan, 0)
                cap = max(
                    (
                        rr["time_to_ball"].value
                        for rr in rows
                        if math.isfinite(rr["time_to_ball"].value)
                    ),
                    default=1.0,
                )
                v = e.value if math.isfinite(e.value) else (cap * 1.1 if e.n else math.nan)
                vals.append(v)
                # A percentile CI need not contain the point estimate; clamp for errorbar.
                lo.append(max(0.0, v - e.low) if math.isfinite(e.low) else 0.0)
                hi.append(max(0.0, e.high - v) if math.isfinite(e.high) else 0.0)
            ax.bar(
                x + (i - (len(ctrls) - 1) / 2) * width,
                vals,
                width,
                yerr=[lo, hi],
                capsize=2,
                label=c,
            )
        ax.set_xticks(x, scens, rotation=20, ha="right")
        ax.set_ylabel(label)
        ax.legend(fontsize=7, ncols=min(4, len(ctrls)))
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        p = out / f"{prefix}_{metric}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    ncol = min(3, len(scens))
    nrow = math.ceil(len(scens) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    for ax, s in zip(axes.flat, scens, strict=False):
        for c in ctrls:
            recs = [r for r in result.records if r["controller"] == c and r["scenario"] == s]
            v = _values(recs)
            if v["time_to_ball"].size:
                t, sf = km_curve(v["time_to_ball"], v["reached"])
                ax.step(t, 1.0 - sf, where="post", label=c)
        ax.set_title(s, fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("P(reached ball)")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(scens) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    p = out / f"{prefix}_time_to_ball_km.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    paths.append(p)
    return paths


def write_markdown(
    result: Any,
    path: str | Path,
    command: str,
    plots: Sequence[Path] = (),
    elapsed: float = 0.0,
    resumed: int = 0,
    appendix: str = "",
) -> Path:
    """A results page: the command, settings, the table and the plots (paths relative to it),
    then ``appendix`` (markdown written by people: the reading of the numbers)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    s = result.settings
    n_eps = len(result.records)
    failed = sum(1 for r in result.records if r["status"] != "ok")
    lines = [
        "# Evaluation results",
        "",
        "Generated by:",
        "",
        "```",
        command,
        "```",
        "",
        f"Task GoToBall, one controlled robot (`blue_0`); perception `{s.perception}`; base seed "
        f"{s.base_seed}; time limit {s.time_limit or 'per scenario'}; {n_eps} episodes "
        f"({failed} failed){_timing(elapsed, resumed)}.",
        "Every controller runs on the same scenario instances (paired seeds). Values are means "
        "with 95% bootstrap CIs in brackets; time to ball is the Kaplan–Meier median with "
        "timeouts right-censored (`>T`: fewer than half the episodes reached the ball). "
        "`ALL` pools a controller's episodes over the scenarios.",
        "",
        markdown_table(result.summary),
        "",
    ]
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
    for q in plots:
        rel = os.path.relpath(q, p.parent)
        lines += [f"![{Path(q).stem}]({rel})", ""]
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
