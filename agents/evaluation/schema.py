"""The shapes of what an evaluation produces: one :class:`EpisodeRecord` per episode (a line of
the records file) and one :class:`SummaryRow` per suite x controller x scenario.

Both are ``TypedDict``\\ s, not dataclasses, on purpose:

- A record *is* the JSON object of its line (``records.dumps`` writes it with sorted keys), so
  the file format stays byte-identical by construction: there is no to/from-dict conversion
  that could reorder, rename, add or drop a key. Optional keys stay absent rather than ``None``
  (``instance`` only for generalisation episodes, ``shield`` only for shielded controllers,
  ``time_limit`` only once the env was built, ``traceback`` only on failure), which a
  dataclass could express only with a sentinel and custom serialisation.
- Records read back from files written by older versions (no ``suite``, no sight metrics) and
  records built by hand in tests and notebooks are plain dicts: they type-check against these
  definitions without a conversion step, and ``resume`` compares them as read.
- Summary rows are indexed by metric name (``row["time_to_ball"]``) in the tables, plots and
  callers' code; the key type :data:`RowKey` lets mypy check those lookups.

``metrics`` is the env's ``episode_metrics()`` dict (its keys belong to the task, see
:mod:`soccer_env.tasks`), kept as a mapping so that new task metrics need no change here.
"""

from __future__ import annotations

from typing import Any, Literal, TypedDict

from agents.evaluation.stats import Estimate

Status = Literal["ok", "failed"]


class Timing(TypedDict):
    """Machine-dependent cost of an episode (excluded from comparisons)."""

    wall_s: float  # s, env + controller set-up and rollout
    act_ms_mean: float  # ms per controller ``act`` call


class _EpisodeRecordKeys(TypedDict):
    type: Literal["episode"]
    suite: str  # library | generalisation | files (absent in old files: library)
    controller: str  # the controller's label
    scenario: str  # library scenario, family name (generalisation) or file scenario
    episode: int  # episode index; for a family the instance index
    env_seed: int
    controller_seed: int
    status: Status
    error: str | None  # "ExceptionType: message" when failed
    steps: int
    metrics: dict[str, Any] | None  # env.episode_metrics(); None when failed
    controller_stats: dict[str, Any] | None  # the controller's episode_stats()["counts"]


class EpisodeRecord(_EpisodeRecordKeys, total=False):
    """One episode's record (one line of the records file); the keys below are optional."""

    instance: str  # generalisation: "<family>-<split>-<index>"
    time_limit: float  # s, the env's (after overrides); absent when the env failed to build
    shield: dict[str, float]  # agents.shield.SafetyShield.shield_metrics()
    video: str  # path of the film of this episode
    traceback: str  # failed episodes
    timing: Timing  # always written (set when the episode ends)


#: Summary metrics, each an :class:`Estimate` (mean or KM median with a 95% CI), in the order
#: of the summary rows (``summary.METRICS`` is this tuple).
MetricKey = Literal[
    "collisions",
    "collisions_robot",
    "collisions_human",
    "collisions_wall",
    "success",
    "time_to_ball",
    "time_to_first_sight",
    "approach_time",
    "path_length",
    "min_clearance",
]
ShieldKey = Literal[
    "shield_intervention_rate",
    "shield_command_change_mean",
    "shield_command_change_max",
    "shield_qp_failures",
]
#: Any key of a summary row.
RowKey = Literal["suite", "controller", "scenario", "episodes", "failed"] | MetricKey | ShieldKey


class _CellEstimates(TypedDict):
    episodes: int
    failed: int
    collisions: Estimate
    collisions_robot: Estimate
    collisions_human: Estimate
    collisions_wall: Estimate
    success: Estimate
    time_to_ball: Estimate
    time_to_first_sight: Estimate
    approach_time: Estimate
    path_length: Estimate
    min_clearance: Estimate


class _ShieldSummary(TypedDict, total=False):
    # Present when the cell has shielded episodes (agents.shield).
    shield_intervention_rate: Estimate
    shield_command_change_mean: Estimate
    shield_command_change_max: Estimate
    shield_qp_failures: Estimate


class CellSummary(_CellEstimates, _ShieldSummary):
    """Estimates over one group of episode records (failed episodes counted, not measured)."""


class _RowLabels(TypedDict):
    suite: str
    controller: str
    scenario: str  # or "ALL": the controller's episodes pooled over the suite


class SummaryRow(_RowLabels, CellSummary, _ShieldSummary):
    """One row of the summary: suite, controller, scenario and the cell's estimates."""


class RunHeader(TypedDict):
    """The first line of a records file (and of each resume that adds controllers)."""

    type: Literal["run"]
    settings: dict[str, Any]  # RunSettings.as_dict(), as JSON
    controllers: dict[str, dict[str, Any]]  # label -> {"name", "kwargs"}
