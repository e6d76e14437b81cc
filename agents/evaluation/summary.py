"""Summary per controller x scenario: collisions (total and by type), success rate, time-to-ball
(KM median, timeouts censored), path length, minimum clearance; each with a 95% bootstrap CI."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.evaluation.stats import Estimate, km_median_ci, mean_ci

METRICS = (
    "collisions",
    "collisions_robot",
    "collisions_human",
    "collisions_wall",
    "success",
    "time_to_ball",
    "path_length",
    "min_clearance",
)
ALL = "ALL"


def _values(records: Sequence[dict[str, Any]]) -> dict[str, np.ndarray]:
    ok = [r for r in records if r.get("status") == "ok" and r.get("metrics")]
    out: dict[str, list[float]] = {k: [] for k in (*METRICS, "time_limit", "reached")}
    for r in ok:
        m = r["metrics"]
        by = m.get("collisions_by_type", {})
        out["collisions"].append(float(m["collisions"]))
        for k in ("robot", "human", "wall"):
            out[f"collisions_{k}"].append(float(by.get(k, 0)))
        out["success"].append(1.0 if m["success"] else 0.0)
        t = m.get("time_to_ball")
        limit = float(r.get("time_limit") or math.nan)
        out["reached"].append(0.0 if t is None else 1.0)
        out["time_to_ball"].append(limit if t is None else float(t))
        out["path_length"].append(float(m["path_length"]))
        c = m.get("min_clearance")
        out["min_clearance"].append(math.nan if c is None else float(c))
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def summarize_cell(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Estimates for one group of episode records (failed episodes counted, not measured)."""
    v = _values(records)
    row: dict[str, Any] = {
        "episodes": len(records),
        "failed": sum(1 for r in records if r.get("status") != "ok"),
    }
    for k in METRICS:
        if k == "time_to_ball":
            est = km_median_ci(v["time_to_ball"], v["reached"])
        else:
            est = mean_ci(v[k])
        row[k] = est
    return row


def summarize(
    records: Sequence[dict[str, Any]],
    controllers: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    *,
    pooled: bool = True,
) -> list[dict[str, Any]]:
    """Rows ``{"controller", "scenario", "episodes", "failed", <metric>: Estimate}`` in the given
    orders (default: first appearance), with an ``ALL`` scenario row per controller pooling its
    episodes when ``pooled`` and there is more than one scenario. Depends only on the set of
    records, not their order."""
    recs = sorted(records, key=lambda r: (r["controller"], r["scenario"], r["episode"]))
    ctrls = list(controllers) if controllers else list(dict.fromkeys(r["controller"] for r in recs))
    scens = list(scenarios) if scenarios else list(dict.fromkeys(r["scenario"] for r in recs))
    rows = []
    for c in ctrls:
        mine = [r for r in recs if r["controller"] == c and r["scenario"] in scens]
        for s in scens:
            cell = [r for r in mine if r["scenario"] == s]
            if cell:
                rows.append({"controller": c, "scenario": s, **summarize_cell(cell)})
        if pooled and len(scens) > 1 and mine:
            rows.append({"controller": c, "scenario": ALL, **summarize_cell(mine)})
    return rows


def rows_as_dicts(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """JSON-friendly copy of :func:`summarize` rows."""
    return [
        {k: (v.as_dict() if isinstance(v, Estimate) else v) for k, v in row.items()} for row in rows
    ]
