"""Across-seed aggregates of RL recipes on the evaluation's records (issue 13).

A *recipe* is one training configuration run with several seeds; each seed's exported model is
one controller of an evaluation (``sb3:models/gotoball_ppo_gen_s0``, ``..._s1``, ...), all run on
the same paired episodes. Following Agarwal et al. (2021), the *runs* are the seeds and the
*tasks* are the suite's families (or library scenes): a recipe's score matrix has shape
``(seeds, tasks)``, entry ``[i, j]`` = seed ``i``'s mean score over its episodes of task ``j``.
Its IQM (25 % trimmed mean over all seeds x tasks) and mean come with 95 % stratified-bootstrap
percentile CIs (``rliable.library.get_interval_estimates``: seeds resampled within each task).
With three seeds the CI is wide, as it should be: it is the variance a reader cares about.

The per-episode scores are those of :mod:`agents.evaluation.aggregate` (``time_score``,
``success``, ``collision_free`` and the raw ``collisions``), computed on the episodes present for
every controller of every recipe, so recipes are compared on the same scenes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from agents.evaluation.aggregate import INTERVAL_REPS, SCORES, _interval, _rliable, score_table
from agents.evaluation.schema import EpisodeRecord

SCORES_ALL = (*SCORES, "collisions")


def seed_matrices(
    records: Sequence[EpisodeRecord],
    suite: str,
    recipes: Mapping[str, Sequence[str]],
) -> tuple[dict[str, dict[str, np.ndarray]], list[str], list[str]]:
    """``({score: {recipe: (seeds, tasks) matrix}}, tasks, notes)`` from the records.

    :raises ValueError: an empty recipe, a controller in two recipes, or one without records.
    """
    names: list[str] = []
    for label, ctrls in recipes.items():
        if not ctrls:
            raise ValueError(f"recipe {label!r} names no controller")
        for c in ctrls:
            if c in names:
                raise ValueError(f"controller {c!r} appears in more than one recipe")
            names.append(c)
    present = {r["controller"] for r in records}
    missing = [c for c in names if c not in present]
    if missing:
        raise ValueError(
            f"no records for controller(s) {missing}; the records hold {sorted(present)}"
        )
    table = score_table(records, suite, names)
    if table.n_runs == 0:
        raise ValueError(f"no paired {suite!r} episodes for {names}")
    out: dict[str, dict[str, np.ndarray]] = {k: {} for k in SCORES_ALL}
    for k in SCORES_ALL:
        for label, ctrls in recipes.items():
            out[k][label] = np.stack([table.scores[k][c].mean(axis=0) for c in ctrls])
    return out, table.tasks, list(table.notes)


def seed_aggregate(
    records: Sequence[EpisodeRecord],
    suite: str,
    recipes: Mapping[str, Sequence[str]],
    reps: int = INTERVAL_REPS,
) -> dict[str, Any]:
    """JSON-ready ``{"iqm": {score: {recipe: {value, low, high}}}, "mean": ..., "per_seed":
    {recipe: {controller: {score: value}}}, "tasks", "seeds", "notes"}`` (see the module
    docstring). ``iqm`` has the three scores (higher is better), ``mean`` also ``collisions``."""
    _, metrics = _rliable()
    mats, tasks, notes = seed_matrices(records, suite, recipes)
    out: dict[str, Any] = {
        "suite": suite,
        "tasks": tasks,
        "seeds": {label: list(c) for label, c in recipes.items()},
        "reps": reps,
        "notes": notes,
        "iqm": {},
        "mean": {},
        "per_seed": {},
    }

    def iqm_and_mean(s: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)])

    for k in SCORES_ALL:
        for label in recipes:
            iqm, avg = _interval(mats[k][label], iqm_and_mean, reps, "seeds", suite, k, label)
            if k != "collisions":
                out["iqm"].setdefault(k, {})[label] = iqm
            out["mean"].setdefault(k, {})[label] = avg
    for label, ctrls in recipes.items():
        out["per_seed"][label] = {
            c: {k: float(mats[k][label][i].mean()) for k in SCORES_ALL}
            | {f"min_task_{k}": float(mats[k][label][i].min()) for k in ("success",)}
            for i, c in enumerate(ctrls)
        }
    return out


def _ci(e: Mapping[str, float]) -> str:
    return f"{e['value']:.2f} [{e['low']:.2f}, {e['high']:.2f}]"


def seed_aggregate_markdown(agg: Mapping[str, Any]) -> str:
    """Two tables: the recipes' aggregates with CIs, then every seed's pooled figures."""
    lines = [
        f"Suite `{agg['suite']}`, tasks: {', '.join(agg['tasks'])}; runs = seeds, 95 % "
        f"stratified-bootstrap CIs ({agg['reps']} replicates).",
        "",
        "| recipe | seeds | IQM time score | mean success | mean collision-free | "
        "collisions/episode |",
        "|---|---|---|---|---|---|",
    ]
    for label, ctrls in agg["seeds"].items():
        lines.append(
            f"| {label} | {len(ctrls)} | {_ci(agg['iqm']['time_score'][label])} | "
            f"{_ci(agg['mean']['success'][label])} | "
            f"{_ci(agg['mean']['collision_free'][label])} | "
            f"{_ci(agg['mean']['collisions'][label])} |"
        )
    lines += [
        "",
        "| recipe | model | success | worst task's success | time score | collisions/episode |",
        "|---|---|---|---|---|---|",
    ]
    for label, seeds in agg["per_seed"].items():
        for c, v in seeds.items():
            lines.append(
                f"| {label} | `{c}` | {v['success']:.2f} | {v['min_task_success']:.2f} | "
                f"{v['time_score']:.2f} | {v['collisions']:.2f} |"
            )
    for n in agg["notes"]:
        lines.append(f"\nNote: {n}")
    return "\n".join(lines) + "\n"
