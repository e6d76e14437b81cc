"""Evaluation: run controllers with paired seeds on the scenario library, the procedural
generalisation families and scenario files (the suites), record every episode, summarise per
suite with 95% bootstrap CIs, report as tables, markdown and plots.

Usage::

    from agents.evaluation import EvalConfig, evaluate, format_table
    res = evaluate(EvalConfig(controllers=("davg_lmpc", "straight_chaser"),
                              scenarios=("paper_fig10", "crowd"), episodes=10, instances=5,
                              split="validation", workers=2,
                              records_path="results/records.jsonl"))
    print(format_table([r for r in res.summary if r["suite"] == "generalisation"]))

``EvalConfig`` holds every option (the evaluation CLI is generated from its fields);
``EpisodeRecord`` and ``SummaryRow`` (:mod:`.schema`) are the typed shapes of the records and
summary rows.
"""

from agents.evaluation.config import EvalConfig
from agents.evaluation.episode import (
    ControllerSpec,
    EpisodeRunner,
    EpisodeTask,
    RunSettings,
    comparable,
    controller_seed,
    env_seed,
)
from agents.evaluation.plots import plot
from agents.evaluation.records import RecordWriter, read_records
from agents.evaluation.report import format_table, markdown_table, write_markdown
from agents.evaluation.runner import EvaluationResult, evaluate
from agents.evaluation.schema import EpisodeRecord, RunHeader, SummaryRow
from agents.evaluation.stats import Estimate, km_median, km_median_ci, mean_ci
from agents.evaluation.suites import SUITES, with_ball_known
from agents.evaluation.summary import rows_as_dicts, summarize

__all__ = [
    "SUITES",
    "ControllerSpec",
    "EpisodeRecord",
    "EpisodeRunner",
    "EpisodeTask",
    "Estimate",
    "EvalConfig",
    "EvaluationResult",
    "RecordWriter",
    "RunHeader",
    "RunSettings",
    "SummaryRow",
    "comparable",
    "controller_seed",
    "env_seed",
    "evaluate",
    "format_table",
    "km_median",
    "km_median_ci",
    "markdown_table",
    "mean_ci",
    "plot",
    "read_records",
    "rows_as_dicts",
    "summarize",
    "with_ball_known",
    "write_markdown",
]
