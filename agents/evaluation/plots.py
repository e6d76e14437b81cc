"""PNG plots of an evaluation (matplotlib, Agg backend): bar charts and KM curves per scenario
(:func:`plot`), time-vs-collisions Pareto plots per suite (:func:`plot_pareto`), the rliable
interval plot of the aggregates (:func:`plot_aggregates`); :func:`report_plots` draws them all."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.evaluation.schema import MetricKey, SummaryRow
from agents.evaluation.stats import Estimate, km_curve
from agents.evaluation.summary import ALL, DEFAULT_SUITE, _values, suite_of

if TYPE_CHECKING:
    from agents.evaluation.runner import EvaluationResult


def _pyplot() -> Any:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot(result: EvaluationResult, out_dir: str | Path, prefix: str = "eval") -> list[Path]:
    """Bar charts (collisions per episode, success rate, KM median time-to-ball, each with 95% CI
    error bars) and KM time-to-ball curves per scenario. Returns the PNG paths."""
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [r for r in result.summary if r["scenario"] != ALL]
    ctrls, scens = result.controllers, result.scenarios
    paths = []
    width = 0.8 / max(1, len(ctrls))
    x = np.arange(len(scens))
    bars: tuple[tuple[MetricKey, str], ...] = (
        ("collisions", "collisions per episode"),
        ("success", "success rate"),
        ("time_to_ball", "median time to ball [s] (KM; censored at the time limit)"),
    )
    for metric, label in bars:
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
            arrays = _values(recs)
            if arrays["time_to_ball"].size:
                t, sf = km_curve(arrays["time_to_ball"], arrays["reached"])
                ax.step(t, 1.0 - sf, where="post", label=c)
        ax.set_title(s, fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("P(reached ball)")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    paths.append(_save_grid(plt, fig, axes, len(scens), out / f"{prefix}_time_to_ball_km.png"))
    return paths


def _save_grid(plt: Any, fig: Any, axes: Any, used: int, path: Path) -> Path:
    """Blank the panels of a grid figure past the first ``used``, save it to ``path``, close it."""
    for ax in list(axes.flat)[used:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def pareto_front(points: Sequence[tuple[float, float]]) -> list[bool]:
    """Which points are on the Pareto front when both coordinates are minimised: no other point
    is at least as good on both and better on one. NaN points are never on it; ``inf`` (a
    median time that is beyond the limit) compares as larger than any finite value."""
    pts = [(float(x), float(y)) for x, y in points]
    out = []
    for i, (x, y) in enumerate(pts):
        if math.isnan(x) or math.isnan(y):
            out.append(False)
            continue
        dominated = any(
            j != i and xj <= x and yj <= y and (xj < x or yj < y)
            for j, (xj, yj) in enumerate(pts)
            if not (math.isnan(xj) or math.isnan(yj))
        )
        out.append(not dominated)
    return out


def _err(e: Estimate, v: float) -> tuple[float, float]:
    # A percentile CI need not contain the point estimate; clamp for errorbar.
    lo = max(0.0, v - e.low) if math.isfinite(e.low) else 0.0
    hi = max(0.0, e.high - v) if math.isfinite(e.high) else 0.0
    return lo, hi


def _pareto_panel(
    ax: Any, rows: Sequence[SummaryRow], title: str, cap: float, colors: dict[str, Any]
) -> None:
    """One panel: a point per controller (KM median time to ball x mean collisions, 95% CI
    whiskers), the front drawn as a line and its points filled. Medians beyond the limit are
    drawn at ``cap`` with a ``>T`` label; labels of coinciding points are stacked."""
    pts = [(r["time_to_ball"].value, r["collisions"].value) for r in rows]
    front = pareto_front(pts)
    drawn: list[tuple[float, float]] = []  # front points
    seen: dict[tuple[float, float], int] = {}  # labels drawn at each (rounded) spot
    for r, on, (x, y) in zip(rows, front, pts, strict=True):
        if math.isnan(x) or math.isnan(y):
            continue
        beyond = math.isinf(x)
        xd = cap if beyond else x
        xe = (0.0, 0.0) if beyond else _err(r["time_to_ball"], x)
        color = colors.get(r["controller"])
        ax.errorbar(
            [xd],
            [y],
            xerr=[[xe[0]], [xe[1]]],
            yerr=[[v] for v in _err(r["collisions"], y)],
            fmt=">" if beyond else "o",
            color=color,
            mfc=color if on else "white",
            ms=7,
            capsize=2,
            lw=1,
        )
        spot = (round(xd, 6), round(y, 6))
        k = seen[spot] = seen.get(spot, -1) + 1
        label = f"{r['controller']}{' (>T)' if beyond else ''}"
        ax.annotate(label, (xd, y), textcoords="offset points", xytext=(5, 4 + 9 * k), fontsize=7)
        if on:
            drawn.append((xd, y))
    if len(set(drawn)) > 1:
        fx, fy = zip(*sorted(set(drawn)), strict=True)
        ax.step(fx, fy, where="post", color="0.4", ls="--", lw=1, label="Pareto front")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("median time to ball [s] (KM)")
    ax.set_ylabel("collisions per episode")
    ax.grid(alpha=0.3)


def plot_pareto(result: EvaluationResult, out_dir: str | Path, prefix: str = "eval") -> list[Path]:
    """One PNG per suite, ``<prefix>_pareto_<suite>.png``: a Pareto panel per scenario (family
    or scene) and a pooled panel (``ALL``) when the suite has several. Lower-left is better;
    filled points are on the front, hollow ones are dominated."""
    plt = _pyplot()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    suites = list(dict.fromkeys(r.get("suite", DEFAULT_SUITE) for r in result.summary))
    cmap = plt.get_cmap("tab10")
    colors = {c: cmap(i % 10) for i, c in enumerate(result.controllers)}
    paths = []
    for suite in suites:
        rows = [r for r in result.summary if r.get("suite", DEFAULT_SUITE) == suite]
        panels = list(dict.fromkeys(r["scenario"] for r in rows if r["scenario"] != ALL))
        if any(r["scenario"] == ALL for r in rows):
            panels.append(ALL)
        limits = [
            float(r["time_limit"])
            for r in result.records
            if suite_of(r) == suite and r.get("time_limit")
        ]
        finite = [r["time_to_ball"].value for r in rows if math.isfinite(r["time_to_ball"].value)]
        cap = max(limits, default=1.1 * max(finite, default=1.0))
        ncol = min(3, len(panels))
        nrow = math.ceil(len(panels) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.4 * ncol, 3.6 * nrow), squeeze=False)
        for ax, scen in zip(axes.flat, panels, strict=False):
            cell = [r for r in rows if r["scenario"] == scen]
            title = f"{suite}: pooled over {len(panels) - 1}" if scen == ALL else scen
            _pareto_panel(ax, cell, title, cap, colors)
        paths.append(_save_grid(plt, fig, axes, len(panels), out / f"{prefix}_pareto_{suite}.png"))
    return paths


def plot_aggregates(
    aggregates: Sequence[dict[str, Any]], out_dir: str | Path, prefix: str = "eval"
) -> list[Path]:
    """One PNG per suite, ``<prefix>_iqm_<suite>.png``: the time-score IQM and the success and
    collision-free rates with their 95% CIs (``rliable.plot_utils.plot_interval_estimates``),
    in the Pareto plots' colours."""
    plt = _pyplot()
    from rliable import plot_utils

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for agg in aggregates:
        if not agg["mean"]:
            continue
        cols = [("iqm", "time_score"), ("mean", "success"), ("mean", "collision_free")]
        ctrls = agg["controllers"]
        points = {c: np.array([agg[a][k][c]["value"] for a, k in cols]) for c in ctrls}
        cis = {
            c: np.array([[agg[a][k][c][b] for a, k in cols] for b in ("low", "high")])
            for c in ctrls
        }
        fig, _ = plot_utils.plot_interval_estimates(
            points,
            cis,
            metric_names=["IQM time score", "success rate", "collision-free rate"],
            algorithms=ctrls,
            colors={c: plt.get_cmap("tab10")(i % 10) for i, c in enumerate(ctrls)},
            xlabel=f"{agg['suite']}: score (95% stratified-bootstrap CI)",
            subfigure_width=3.6,
            row_height=0.6,
            xlabel_y_coordinate=-0.45 / max(1, len(ctrls)) - 0.2,
        )
        for ax in np.atleast_1d(fig.axes):
            ax.set_xlim(-0.03, 1.03)
        p = out / f"{prefix}_iqm_{agg['suite']}.png"
        fig.savefig(p, dpi=110, bbox_inches="tight")
        plt.close(fig)
        paths.append(p)
    return paths


def report_plots(
    result: EvaluationResult,
    out_dir: str | Path,
    prefix: str = "eval",
    aggregates: Sequence[dict[str, Any]] | None = None,
) -> list[Path]:
    """Every plot of the report: :func:`plot`, :func:`plot_pareto` and, with ``aggregates``
    (from :func:`agents.evaluation.aggregate.suite_aggregates`), :func:`plot_aggregates`."""
    paths = plot(result, out_dir, prefix) + plot_pareto(result, out_dir, prefix)
    if aggregates:
        paths += plot_aggregates(aggregates, out_dir, prefix)
    return paths
