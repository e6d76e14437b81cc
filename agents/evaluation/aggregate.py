"""Aggregates over tasks as the field reports them (Agarwal et al. 2021, "Deep RL at the edge of
the statistical precipice"), computed with ``rliable`` (the ``eval`` extra).

Tasks are the families of the generalisation suite (the scenes of the library); runs are the
instances (episodes). ``score_dict[controller]`` has shape ``(runs, tasks)`` and is paired: run
``i`` of task ``j`` is the same scene for every controller. Only episodes present (and ``ok``)
for every controller are used; when tasks keep unequal run counts, each keeps its first
``min`` runs by episode index. Per-episode scores, higher is better:

- ``time_score`` = clip(time_to_ball_lower_bound / time_to_ball, 0, 1), 0 when the ball was not
  reached. Each instance is normalised by its own straight-line lower bound (edge-to-edge gap
  less the reach distance over the top forward speed), so 1 means as fast as a straight sprint
  and families weigh equally whatever their distances. Contact no later than the bound scores 1
  (a bound of 0 scores 0 unless contact is immediate). Records without the bound (written before
  it existed) fall back, for the whole table, to 1 - time_to_ball / time_limit.
- ``success`` (0/1) and ``collision_free`` (1 if the episode had no collision); the raw
  ``collisions`` per episode (lower is better) are reported as a mean too.

Point estimates with 95% stratified-bootstrap percentile CIs (runs resampled within each task,
tasks fixed: ``rliable.library.get_interval_estimates``): the IQM (``aggregate_iqm``, the 25%
trimmed mean of all runs x tasks) and the mean of ``time_score``, and the means of the 0/1 scores
(the IQM of 0/1 values is the rate of the middle half of the sorted scores, not a rate). The
probability of improvement P(X > Y) (``probability_of_improvement``: the Mann–Whitney
P(score_X > score_Y) + P(=)/2 per task, averaged over tasks) of a reference controller (the
first) against every other one on ``time_score`` and ``collision_free``; its CI resamples each
controller's runs independently.

rliable draws its bootstrap indices from numpy's *global* RNG (``np.random.choice``; the
``random_state`` it passes on to ``arch`` is not used for them). Every interval is therefore
computed inside :func:`_global_seed`, which seeds the global RNG from a seed derived from
(:data:`SEED`, score, controller or pair) and restores the previous global state afterwards: an
aggregate is a pure function of its records and a controller's interval does not depend on
which other controllers are evaluated with it.
"""

from __future__ import annotations

import contextlib
import math
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.evaluation.schema import EpisodeRecord
from agents.evaluation.stats import CONFIDENCE, SEED
from agents.evaluation.summary import suite_of

if TYPE_CHECKING:
    from agents.evaluation.runner import EvaluationResult

SCORES = ("time_score", "success", "collision_free")
POI_SCORES = ("time_score", "collision_free")
INTERVAL_REPS = 2000
POI_REPS = 500  # each replicate runs one Mann–Whitney test per task and pair: the slow part


def _rliable() -> tuple[Any, Any]:
    try:
        from rliable import library, metrics
    except (ImportError, TypeError) as exc:  # TypeError: arch < 8 under pandas >= 3
        raise ImportError(
            "the aggregates need rliable: install the 'eval' extra "
            "(pip install 'humanoid-soccer-planning[eval]', i.e. rliable>=1.2 with pandas<3); "
            f"import failed with: {exc}"
        ) from exc
    return library, metrics


@contextlib.contextmanager
def _global_seed(seed: int) -> Iterator[None]:
    """Seed numpy's global RNG (which rliable draws from), restoring its state on exit."""
    # The only RNG rliable's bootstrap reads is the global one: seeded here, restored below.
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _seed(*names: str) -> int:
    keys = [zlib.crc32(n.encode("utf-8")) for n in names]
    return int(np.random.SeedSequence([SEED, *keys]).generate_state(1, dtype=np.uint32)[0])


def _metrics(record: EpisodeRecord) -> dict[str, Any]:
    # Scores are computed for ``ok`` records only: they always carry their metrics.
    m = record["metrics"]
    assert m is not None, "an ok record has metrics"
    return m


def time_score(record: EpisodeRecord, normalisation: str = "lower_bound") -> float:
    """The episode's ``time_score`` in [0, 1] (see the module docstring); NaN when the lower
    bound it needs is missing."""
    m = _metrics(record)
    t = m.get("time_to_ball")
    if t is None:
        return 0.0
    t = float(t)
    if normalisation == "time_limit":
        limit = float(record.get("time_limit") or math.nan)
        return float(np.clip(1.0 - t / limit, 0.0, 1.0)) if limit > 0 else math.nan
    lb = m.get("time_to_ball_lower_bound")
    if lb is None:
        return math.nan
    lb = max(0.0, float(lb))
    if t <= lb:
        return 1.0
    return float(np.clip(lb / t, 0.0, 1.0))


def episode_scores(record: EpisodeRecord, normalisation: str = "lower_bound") -> dict[str, float]:
    """All per-episode scores of an ``ok`` record, plus its raw ``collisions``."""
    m = _metrics(record)
    return {
        "time_score": time_score(record, normalisation),
        "success": 1.0 if m["success"] else 0.0,
        "collision_free": 1.0 if int(m["collisions"]) == 0 else 0.0,
        "collisions": float(m["collisions"]),
    }


@dataclass(frozen=True)
class ScoreTable:
    """Paired score matrices of one suite: ``scores[name][controller]`` is ``(runs, tasks)``;
    ``runs[j]`` are the episode indices used for task ``tasks[j]`` (the same for everyone)."""

    suite: str
    controllers: list[str]
    tasks: list[str]
    runs: list[list[int]]
    scores: dict[str, dict[str, np.ndarray]]
    normalisation: str
    notes: list[str] = field(default_factory=list)

    @property
    def n_runs(self) -> int:
        return len(self.runs[0]) if self.runs else 0


def score_table(
    records: Sequence[EpisodeRecord],
    suite: str,
    controllers: Sequence[str] | None = None,
    tasks: Sequence[str] | None = None,
) -> ScoreTable:
    """The paired ``(runs, tasks)`` score matrices of ``suite`` (see the module docstring)."""
    recs = sorted(
        (r for r in records if suite_of(r) == suite),
        key=lambda r: (r["controller"], r["scenario"], int(r["episode"])),
    )
    ctrls = list(controllers) if controllers else list(dict.fromkeys(r["controller"] for r in recs))
    wanted = list(tasks) if tasks else list(dict.fromkeys(r["scenario"] for r in recs))
    ok = {
        (r["controller"], r["scenario"], int(r["episode"])): r
        for r in recs
        if r.get("status") == "ok" and r.get("metrics") and r["controller"] in ctrls
    }
    notes: list[str] = []
    common: dict[str, list[int]] = {}
    dropped = 0
    for t in wanted:
        eps = [{e for (c, s, e) in ok if c == ctrl and s == t} for ctrl in ctrls]
        both = sorted(set.intersection(*eps)) if eps else []
        dropped += sum(len(e) for e in eps) - len(both) * len(ctrls)
        if both:
            common[t] = both
        else:
            notes.append(f"task {t}: no episode present for every controller; left out")
    if dropped:
        notes.append(f"{dropped} episode(s) left out: not present (or failed) for every controller")
    task_list = [t for t in wanted if t in common]
    n = min((len(common[t]) for t in task_list), default=0)
    if len({len(common[t]) for t in task_list}) > 1:
        counts = ", ".join(f"{t}: {len(common[t])}" for t in task_list)
        notes.append(
            f"tasks have unequal paired run counts ({counts}); each uses its first {n} "
            "by episode index"
        )
    runs = [common[t][:n] for t in task_list]
    used = [ok[(c, t, e)] for c in ctrls for t, es in zip(task_list, runs, strict=True) for e in es]
    has_bound = all(_metrics(r).get("time_to_ball_lower_bound") is not None for r in used)
    normalisation = "lower_bound" if has_bound else "time_limit"
    if not has_bound and used:
        notes.append(
            "time_to_ball_lower_bound missing in some records: time_score = "
            "1 - time_to_ball / time_limit for every episode instead"
        )
    names = (*SCORES, "collisions")
    scores: dict[str, dict[str, np.ndarray]] = {k: {} for k in names}
    for c in ctrls:
        cols = {k: np.zeros((n, len(task_list))) for k in names}
        for j, (t, es) in enumerate(zip(task_list, runs, strict=True)):
            for i, e in enumerate(es):
                for k, v in episode_scores(ok[(c, t, e)], normalisation).items():
                    cols[k][i, j] = v
        for k in names:
            scores[k][c] = cols[k]
    return ScoreTable(suite, ctrls, task_list, runs, scores, normalisation, notes)


def _interval(data: np.ndarray | list[np.ndarray], func: Any, reps: int, *seed_names: str):
    library, _ = _rliable()
    with _global_seed(_seed(*seed_names)):
        point, ci = library.get_interval_estimates(
            {"x": data}, func, reps=reps, confidence_interval_size=CONFIDENCE
        )
    p, c = np.asarray(point["x"], float).ravel(), np.asarray(ci["x"], float).reshape(2, -1)
    return [
        {"value": float(p[k]), "low": float(c[0, k]), "high": float(c[1, k])} for k in range(p.size)
    ]


def aggregate(
    table: ScoreTable,
    *,
    reps: int = INTERVAL_REPS,
    poi_reps: int = POI_REPS,
    reference: str | None = None,
) -> dict[str, Any]:
    """Plain data (JSON-ready) of the aggregates of ``table``: ``iqm``/``mean``
    ``[score][controller] -> {value, low, high}`` (``mean`` also has ``collisions``) and
    ``probability_of_improvement[score] -> [{x, y, value, low, high}]`` of the ``reference``
    controller (default: the first) against each other one (x = the reference): the
    comparisons a reader looks for, at n - 1 instead of n (n - 1) / 2 costly intervals."""
    _, metrics = _rliable()
    out: dict[str, Any] = {
        "suite": table.suite,
        "controllers": table.controllers,
        "tasks": table.tasks,
        "runs_per_task": table.n_runs,
        "normalisation": table.normalisation,
        "notes": list(table.notes),
        "confidence": CONFIDENCE,
        "reps": reps,
        "poi_reps": poi_reps,
        "seed": SEED,
        "iqm": {},
        "mean": {},
        "probability_of_improvement": {},
    }
    if table.n_runs == 0 or not table.tasks:
        out["notes"].append("no paired episodes: no aggregates")
        return out

    def iqm_and_mean(s: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)])

    def mean(s: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_mean(s)])

    def poi(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.array([metrics.probability_of_improvement(x, y)])

    for k in (*SCORES, "collisions"):
        for c in table.controllers:
            data = table.scores[k][c]
            if k == "time_score":
                iqm, avg = _interval(data, iqm_and_mean, reps, k, c)
                out["iqm"].setdefault(k, {})[c] = iqm
            else:
                (avg,) = _interval(data, mean, reps, k, c)
            out["mean"].setdefault(k, {})[c] = avg
    ref = reference if reference is not None else table.controllers[0]
    if ref not in table.controllers:
        raise ValueError(f"reference {ref!r} is not one of {table.controllers}")
    out["reference"] = ref
    for k in POI_SCORES:
        pairs = []
        for y in table.controllers:
            if y == ref:
                continue
            pair = [table.scores[k][ref], table.scores[k][y]]
            (est,) = _interval(pair, poi, poi_reps, "poi", k, ref, y)
            pairs.append({"x": ref, "y": y, **est})
        out["probability_of_improvement"][k] = pairs
    return out


def suite_aggregates(result: EvaluationResult, **kwargs: Any) -> list[dict[str, Any]]:
    """:func:`aggregate` of every suite of an ``EvaluationResult`` (tasks in the order of
    ``result.suites`` when it has them, else of ``result.scenarios``)."""
    suites = getattr(result, "suites", None) or {}
    names = list(suites) or list(dict.fromkeys(suite_of(r) for r in result.records))
    out = []
    for s in names:
        tasks = suites.get(s) or [
            t
            for t in result.scenarios
            if any(suite_of(r) == s and r["scenario"] == t for r in result.records)
        ]
        table = score_table(result.records, s, result.controllers, tasks)
        out.append(aggregate(table, **kwargs))
    return out


def _ci(e: dict[str, float], digits: int = 2) -> str:
    return f"{e['value']:.{digits}f} [{e['low']:.{digits}f}, {e['high']:.{digits}f}]"


def normalisation_text(agg: dict[str, Any]) -> str:
    if agg["normalisation"] == "lower_bound":
        return (
            "time score = clip(lower bound / time to ball, 0, 1), 0 when the ball was not reached; "
            "the lower bound is the instance's straight-line gap to the ball (less the reach "
            "distance) over the top forward speed, so every task weighs equally and 1 is as "
            "fast as a straight sprint"
        )
    return (
        "time score = clip(1 - time to ball / time limit, 0, 1), 0 when the ball was not "
        "reached (fallback: these records carry no per-instance lower bound)"
    )


def aggregate_markdown(agg: dict[str, Any]) -> str:
    """The IQM/mean table and the probability-of-improvement table of one :func:`aggregate`."""
    tasks = agg["tasks"]
    lines = [
        f"Tasks: {len(tasks)} ({', '.join(tasks)}); runs: {agg['runs_per_task']} paired "
        "episodes per task (run i of a task is the same scene for every controller). "
        f"{normalisation_text(agg)[0].upper()}{normalisation_text(agg)[1:]}. "
        f"{agg['confidence']:.0%} stratified-bootstrap CIs ({agg['reps']} replicates; "
        f"{agg['poi_reps']} for P(X > Y)), runs resampled within each task, tasks fixed. "
        "IQM = mean of the middle 50% of all runs x tasks; the 0/1 scores (success, "
        "collision-free = no collision in the episode) are shown as means, their IQM not being "
        "a rate. P(X > Y) = P(score of X > score of Y) + P(=)/2 per task (Mann–Whitney), "
        "averaged over tasks: 0.5 is no difference.",
        "",
    ]
    lines += [f"- {n}" for n in agg["notes"]]
    if agg["notes"]:
        lines.append("")
    if not agg["mean"]:
        return "\n".join(lines)
    lines += [
        "| controller | time score IQM | time score mean | success | collision-free "
        "| collisions / episode |",
        "|---|---|---|---|---|---|",
    ]
    for c in agg["controllers"]:
        cells = [
            _ci(agg["iqm"]["time_score"][c]),
            _ci(agg["mean"]["time_score"][c]),
            _ci(agg["mean"]["success"][c]),
            _ci(agg["mean"]["collision_free"][c]),
            _ci(agg["mean"]["collisions"][c]),
        ]
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    pois = agg["probability_of_improvement"]
    if pois and pois[POI_SCORES[0]]:
        lines += [
            "",
            "| X | Y | P(X > Y) time score | P(X > Y) collision-free |",
            "|---|---|---|---|",
        ]
        for a, b in zip(*(pois[k] for k in POI_SCORES), strict=True):
            lines.append(f"| {a['x']} | {a['y']} | {_ci(a)} | {_ci(b)} |")
    return "\n".join(lines)
