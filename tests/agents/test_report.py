"""The report: table columns, the Pareto front, the protocol header and the per-suite sections."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

from agents.evaluation.plots import pareto_front, plot_pareto
from agents.evaluation.report import format_table, markdown_table, write_markdown
from agents.evaluation.summary import summarize


def rec(controller, scenario, episode, ttb, suite="generalisation", collisions=0, sight=0.5):
    return {
        "type": "episode",
        "suite": suite,
        "controller": controller,
        "scenario": scenario,
        "episode": episode,
        "status": "ok",
        "time_limit": 10.0,
        "metrics": {
            "collisions": collisions,
            "collisions_by_type": {"human": collisions},
            "success": ttb is not None,
            "time_to_ball": ttb,
            "time_to_first_sight": sight,
            "time_to_ball_lower_bound": 1.0,
            "path_length": 2.0,
            "min_clearance": 0.2,
        },
    }


def _records():
    out = []
    for c, t, k in (("planner", 4.0, 0), ("chaser", 2.0, 2)):
        for fam in ("crowd", "sudden"):
            out += [rec(c, fam, e, t + 0.1 * e, collisions=k) for e in range(3)]
        out += [rec(c, "paper_fig10", e, t, suite=None, collisions=k) for e in range(2)]
    return out


def test_pareto_front_minimises_both_coordinates():
    pts = [(1, 5), (2, 2), (3, 1), (3, 3), (math.inf, 0), (math.nan, 0), (2, 2), (1, 6)]
    # (3, 3) is dominated by (2, 2); (1, 6) by (1, 5); ties do not dominate each other; a median
    # beyond the limit with no collision is still on the front; NaN never is.
    assert pareto_front(pts) == [True, True, True, False, True, False, True, False]
    assert pareto_front([]) == []


def test_tables_show_sight_and_approach_times_and_a_suite_column_across_suites():
    rows = summarize(_records())
    one = [r for r in rows if r["suite"] == "generalisation"]
    text = format_table(one)
    head = text.splitlines()[0].split()
    assert head[0] == "controller" and "t_sight" in head and "t_appr" in head
    assert "suite" in markdown_table(rows).splitlines()[0]
    # t_appr of the planner's crowd episodes: 4.0, 4.1, 4.2 less 0.5 -> KM median 3.6.
    line = next(ln for ln in markdown_table(one).splitlines() if "| planner | crowd |" in ln)
    assert "| 0.5 [0.5, 0.5] | 3.6 [" in line
    old = [{k: v for k, v in one[0].items() if k not in ("time_to_first_sight", "approach_time")}]
    assert "| - | - |" in markdown_table(old)  # rows summarised before the metrics


@dataclass(frozen=True)
class OldSettings:  # RunSettings before split / ball_known existed
    base_seed: int = 0
    perception: object = "default"
    time_limit: float | None = None


def _result(settings, suites=True):
    recs = _records()
    return SimpleNamespace(
        records=recs,
        summary=summarize(recs),
        controllers=["planner", "chaser"],
        scenarios=["crowd", "sudden", "paper_fig10"],
        settings=settings,
        suites={"generalisation": ["crowd", "sudden"], "library": ["paper_fig10"]}
        if suites
        else {},
        resumed=0,
    )


def _agg(suite):
    est = {"value": 0.5, "low": 0.4, "high": 0.6}
    return {
        "suite": suite,
        "controllers": ["planner", "chaser"],
        "tasks": ["t"],
        "runs_per_task": 3,
        "normalisation": "lower_bound",
        "notes": [f"note of {suite}"],
        "confidence": 0.95,
        "reps": 10,
        "poi_reps": 10,
        "iqm": {"time_score": {"planner": est, "chaser": est}},
        "mean": {
            k: {"planner": est, "chaser": est}
            for k in ("time_score", "success", "collision_free", "collisions")
        },
        "probability_of_improvement": {
            "time_score": [{"x": "planner", "y": "chaser", **est}],
            "collision_free": [{"x": "planner", "y": "chaser", **est}],
        },
    }


def test_markdown_header_states_the_protocol_and_sections_follow_the_suites(tmp_path):
    settings = SimpleNamespace(
        base_seed=3, perception=None, time_limit=None, split="test", ball_known=True
    )
    res = _result(settings)
    plots = [
        tmp_path / "p" / f"eval_{n}.png"
        for n in ("collisions", "pareto_generalisation", "iqm_generalisation", "pareto_library")
    ]
    aggs = [_agg("generalisation"), _agg("library")]
    out = write_markdown(
        res, tmp_path / "r.md", "python -m scripts.evaluate --x", plots, 12.0, aggregates=aggs
    )
    text = out.read_text()
    for needle in (
        "python -m scripts.evaluate --x",
        "3 instances per family from split `test`",
        "reporting only",
        "2 episodes per scene",
        "base seed 3",
        "Perception ground truth; ball_known `True`",
        "wall time 12 s",
        "note of generalisation",
        "| planner | chaser | 0.50 [0.40, 0.60] | 0.50 [0.40, 0.60] |",
    ):
        assert needle in text, needle
    gen = text.index("## Generalisation families (split `test`)")
    lib = text.index("## Library scenes")
    assert gen < text.index("(p/eval_pareto_generalisation.png)") < lib
    assert gen < text.index("(p/eval_iqm_generalisation.png)") < lib
    assert lib < text.index("note of library") < text.index("(p/eval_pareto_library.png)")
    assert text.index("## Plots") < text.index("(p/eval_collisions.png)")
    # The generalisation table holds the families only, the library one its scene.
    gen_part, lib_part = text[gen:lib], text[lib:]
    assert "| planner | crowd |" in gen_part and "paper_fig10" not in gen_part
    assert "| planner | paper_fig10 |" in lib_part and "crowd |" not in lib_part


def test_markdown_works_with_settings_and_results_from_before_the_suites(tmp_path):
    res = _result(OldSettings(), suites=False)
    aggs = [_agg("generalisation"), _agg("library")]
    text = write_markdown(res, tmp_path / "r.md", "cmd", aggregates=aggs).read_text()
    assert "ball_known not recorded" in text and "Perception `default`" in text
    assert "from split `validation`" in text and "## Library scenes" in text


def test_plot_pareto_writes_one_png_per_suite(tmp_path):
    paths = plot_pareto(_result(OldSettings()), tmp_path, prefix="x")
    assert sorted(p.name for p in paths) == ["x_pareto_generalisation.png", "x_pareto_library.png"]
    assert all(p.stat().st_size > 5000 for p in paths)
