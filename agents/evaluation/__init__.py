"""Evaluation: run controllers on the scenario library with paired seeds, record every episode,
summarise with 95% bootstrap CIs, report as a table, markdown and plots.

Usage::

    from agents.evaluation import evaluate, format_table
    res = evaluate(["davg_lmpc", "straight_chaser"], ["paper_fig10"], 10, workers=2,
                   records_path="results/records.jsonl")
    print(format_table(res.summary))
"""

from agents.evaluation.episode import (
    ControllerSpec,
    EpisodeRunner,
    EpisodeTask,
    RunSettings,
    comparable,
    controller_seed,
    env_seed,
)
from agents.evaluation.records import RecordWriter, read_records
from agents.evaluation.report import format_table, markdown_table, plot, write_markdown
from agents.evaluation.runner import EvaluationResult, evaluate
from agents.evaluation.stats import Estimate, km_median, km_median_ci, mean_ci
from agents.evaluation.summary import rows_as_dicts, summarize

__all__ = [
    "ControllerSpec",
    "EpisodeRunner",
    "EpisodeTask",
    "Estimate",
    "EvaluationResult",
    "RecordWriter",
    "RunSettings",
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
    "write_markdown",
]
