"""Summary per suite x controller x scenario: collisions (total and by type), success rate,
time-to-ball (KM median, timeouts censored), time to first sight of the ball and approach time
(first sight to contact; both KM medians), path length, minimum clearance; each with a 95%
bootstrap CI.

``time_to_first_sight`` is censored at the time limit when the ball was never seen.
``approach_time`` = time_to_ball - time_to_first_sight over the episodes in which the ball was
seen, censored at time_limit - time_to_first_sight when the ball was not reached (clipped at 0
when contact came before the perception first reported the ball). Records written before these
metrics existed lack ``time_to_first_sight``: they are left out of both (``n`` says how many
episodes each estimate rests on). Records without a ``"suite"`` belong to ``"library"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, get_args

import numpy as np

from agents.evaluation.schema import CellSummary, EpisodeRecord, MetricKey, ShieldKey, SummaryRow
from agents.evaluation.stats import Estimate, km_median_ci, mean_ci

METRICS: tuple[MetricKey, ...] = get_args(MetricKey)  # in summary and table order
#: Right-censored metrics: (times key, event-flag key) in :func:`_values`.
KM_METRICS: dict[MetricKey, tuple[str, str]] = {
    "time_to_ball": ("time_to_ball", "reached"),
    "time_to_first_sight": ("time_to_first_sight", "seen"),
    "approach_time": ("approach_time", "approach_reached"),
}
ALL = "ALL"
DEFAULT_SUITE = "library"
#: Per-episode metrics of a shielded controller (record key ``"shield"``, agents.shield), as
#: summary keys ``shield_<name>``: mean and 95% CI over the cell's shielded episodes.
SHIELD_KEYS: dict[ShieldKey, str] = {k: k.removeprefix("shield_") for k in get_args(ShieldKey)}
SHIELD_METRICS = tuple(SHIELD_KEYS.values())


def suite_of(record: EpisodeRecord) -> str:
    """The record's suite (``"library"`` for records written before suites existed)."""
    return str(record.get("suite") or DEFAULT_SUITE)


def _values(records: Sequence[EpisodeRecord]) -> dict[str, np.ndarray]:
    """Per-episode arrays of the ``ok`` records. ``time_to_first_sight``/``seen`` cover the
    records that have the metric; ``approach_time``/``approach_reached`` those where the ball
    was seen, so their lengths may differ from the others'."""
    ok = [r for r in records if r.get("status") == "ok" and r.get("metrics")]
    keys = (*METRICS, "time_limit", "reached", "seen", "approach_reached")
    out: dict[str, list[float]] = {k: [] for k in keys}
    for r in ok:
        m = r["metrics"]
        assert m is not None
        by = m.get("collisions_by_type", {})
        out["collisions"].append(float(m["collisions"]))
        for k in ("robot", "human", "wall"):
            out[f"collisions_{k}"].append(float(by.get(k, 0)))
        out["success"].append(1.0 if m["success"] else 0.0)
        t = m.get("time_to_ball")
        limit = float(r.get("time_limit") or math.nan)
        out["time_limit"].append(limit)
        out["reached"].append(0.0 if t is None else 1.0)
        out["time_to_ball"].append(limit if t is None else float(t))
        out["path_length"].append(float(m["path_length"]))
        c = m.get("min_clearance")
        out["min_clearance"].append(math.nan if c is None else float(c))
        if "time_to_first_sight" not in m:
            continue  # an old record: no sight metrics
        sight = m["time_to_first_sight"]
        out["seen"].append(0.0 if sight is None else 1.0)
        out["time_to_first_sight"].append(limit if sight is None else float(sight))
        if sight is not None:
            end = limit if t is None else float(t)
            out["approach_time"].append(max(0.0, end - float(sight)))
            out["approach_reached"].append(0.0 if t is None else 1.0)
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def summarize_cell(records: Sequence[EpisodeRecord]) -> CellSummary:
    """Estimates for one group of episode records (failed episodes counted, not measured)."""
    v = _values(records)
    estimates: dict[MetricKey, Estimate] = {}
    for k in METRICS:
        if k in KM_METRICS:
            times, events = KM_METRICS[k]
            estimates[k] = km_median_ci(v[times], v[events])
        else:
            estimates[k] = mean_ci(v[k])
    row = CellSummary(
        episodes=len(records),
        failed=sum(1 for r in records if r.get("status") != "ok"),
        **estimates,  # type: ignore[typeddict-item]  # every MetricKey, in METRICS order
    )
    shielded = [r["shield"] for r in records if r.get("status") == "ok" and r.get("shield")]
    for key, name in SHIELD_KEYS.items() if shielded else ():
        row[key] = mean_ci(np.array([float(s[name]) for s in shielded]))
    return row


def _row(suite: str, controller: str, scenario: str, cell: CellSummary) -> SummaryRow:
    return {"suite": suite, "controller": controller, "scenario": scenario, **cell}


def summarize(
    records: Sequence[EpisodeRecord],
    controllers: Sequence[str] | None = None,
    scenarios: Sequence[str] | None = None,
    *,
    pooled: bool = True,
    suites: Sequence[str] | None = None,
) -> list[SummaryRow]:
    """Rows ``{"suite", "controller", "scenario", "episodes", "failed", <metric>: Estimate}``,
    suite-major, then in the given controller and scenario orders (default: first appearance),
    with an ``ALL`` scenario row per suite and controller pooling its episodes when ``pooled``
    and the suite has more than one scenario. ``scenarios`` filters (pass every suite's names);
    ``suites`` orders and filters the suites. Depends only on the set of records, not their
    order."""
    recs = sorted(
        records, key=lambda r: (suite_of(r), r["controller"], r["scenario"], r["episode"])
    )
    ctrls = list(controllers) if controllers else list(dict.fromkeys(r["controller"] for r in recs))
    scens = list(scenarios) if scenarios else list(dict.fromkeys(r["scenario"] for r in recs))
    present = list(dict.fromkeys(suite_of(r) for r in records))
    order = [s for s in suites if s in present] if suites else present
    rows: list[SummaryRow] = []
    for suite in order:
        in_suite = [r for r in recs if suite_of(r) == suite and r["scenario"] in scens]
        suite_scens = [s for s in scens if any(r["scenario"] == s for r in in_suite)]
        for c in ctrls:
            mine = [r for r in in_suite if r["controller"] == c]
            for s in suite_scens:
                cell = [r for r in mine if r["scenario"] == s]
                if cell:
                    rows.append(_row(suite, c, s, summarize_cell(cell)))
            if pooled and len(suite_scens) > 1 and mine:
                rows.append(_row(suite, c, ALL, summarize_cell(mine)))
    return rows


def rows_as_dicts(rows: Sequence[SummaryRow]) -> list[dict[str, Any]]:
    """JSON-friendly copy of :func:`summarize` rows."""
    return [
        {k: (v.as_dict() if isinstance(v, Estimate) else v) for k, v in row.items()} for row in rows
    ]
