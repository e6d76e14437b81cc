"""The evaluation pipeline: paired seeds, identical results across backends and worker counts,
resume, failures recorded without stopping the run, bad names, and the baseline-vs-chaser claim."""

from __future__ import annotations

import functools
import json

import numpy as np
import pytest

import agents
from agents import Controller
from agents.evaluation import comparable, controller_seed, env_seed, format_table, read_records
from agents.evaluation.summary import rows_as_dicts
from tests.agents import eval_helpers

run_eval = functools.partial(eval_helpers.run_eval, time_limit=2.0)


def test_env_seed_is_paired_across_controllers_and_distinct_across_episodes_and_scenarios():
    seeds = {env_seed(0, s, e) for s in ("paper_fig10", "crowded_ball") for e in range(50)}
    assert len(seeds) == 100
    assert env_seed(0, "paper_fig10", 3) == env_seed(0, "paper_fig10", 3)
    assert env_seed(1, "paper_fig10", 3) != env_seed(0, "paper_fig10", 3)
    assert controller_seed(0, "paper_fig10", 3, "a") != controller_seed(0, "paper_fig10", 3, "b")


def test_every_controller_sees_the_same_scenario_instance():
    res = run_eval(controllers=["random", "straight_chaser"], episodes=3)
    by_ctrl = {}
    for r in res.records:
        by_ctrl.setdefault(r["controller"], []).append((r["episode"], r["env_seed"]))
    assert by_ctrl["random"] == by_ctrl["straight_chaser"]
    assert len({s for _, s in by_ctrl["random"]}) == 3


def _run(**kw):
    return run_eval(
        controllers=["davg_lmpc", "random"],
        scenarios=["sudden_obstacle", "gotoball_default"],
        episodes=2,
        base_seed=7,
        **kw,
    )


def _same(a, b):
    assert [comparable(r) for r in a.records] == [comparable(r) for r in b.records]
    assert rows_as_dicts(a.summary) == rows_as_dicts(b.summary)


def test_identical_results_for_one_worker_two_workers_and_ray():
    one = _run(workers=1)
    assert all(r["status"] == "ok" for r in one.records), [r["error"] for r in one.records]
    two = _run(workers=2)
    _same(one, two)
    pytest.importorskip("ray")
    ray_res = _run(backend="ray", workers=2)
    _same(one, ray_res)


def test_resumed_run_gives_the_same_summary_as_an_uninterrupted_one(tmp_path):
    full = run_eval(controllers=["straight_chaser", "random"], episodes=4)
    path = tmp_path / "records.jsonl"
    run_eval(controllers=["straight_chaser", "random"], episodes=[0, 2], records_path=path)
    with path.open("a") as fh:  # the process died mid-write
        fh.write('{"type": "episode", "controller": "random", "scen')
    resumed = run_eval(
        controllers=["straight_chaser", "random"], episodes=4, records_path=path, resume=True
    )
    _same(full, resumed)
    assert resumed.resumed == 4 and full.resumed == 0
    header, recs = read_records(path)
    assert header["settings"]["time_limit"] == 2.0
    assert len(recs) == 8  # 4 from the first run, 4 new, the torn line dropped
    with pytest.raises(ValueError, match="resume"):
        run_eval(records_path=path)
    with pytest.raises(ValueError, match="settings"):
        run_eval(records_path=path, resume=True, time_limit=3.0)


class Exploding(Controller):
    def reset(self, seed, info):
        self.t = 0

    def act(self, observation, info):
        self.t += 1
        if self.t == 10:
            raise RuntimeError("boom at step 10")
        return np.zeros(4, np.float32)


def test_a_controller_raising_mid_episode_is_recorded_as_failed_and_the_run_continues(tmp_path):
    agents.register("test_exploding", Exploding, overwrite=True)
    path = tmp_path / "r.jsonl"
    res = run_eval(controllers=["test_exploding", "straight_chaser"], episodes=2, records_path=path)
    failed = [r for r in res.records if r["status"] == "failed"]
    assert len(failed) == 2 and all("boom at step 10" in r["error"] for r in failed)
    assert all(r["status"] == "ok" for r in res.records if r["controller"] == "straight_chaser")
    _, recs = read_records(path)
    assert len(recs) == 4
    row = next(r for r in res.summary if r["controller"] == "test_exploding")
    assert row["failed"] == 2 and row["collisions"].n == 0
    assert "test_exploding" in format_table(res.summary)


def _declared(typed_dict):
    return typed_dict.__required_keys__, typed_dict.__required_keys__ | typed_dict.__optional_keys__


def test_records_and_summary_rows_have_the_keys_their_types_declare(tmp_path):
    from agents.evaluation import EpisodeRecord, SummaryRow
    from agents.evaluation.summary import METRICS, SHIELD_KEYS

    agents.register("test_exploding", Exploding, overwrite=True)
    path = tmp_path / "r.jsonl"
    controllers = ["test_exploding", "shield:straight_chaser"]
    res = run_eval(controllers=controllers, scenarios=["gotoball_default", "crowd"], instances=1,
                   time_limit=1.0, records_path=path)  # fmt: skip
    required, allowed = _declared(EpisodeRecord)
    _, on_file = read_records(path)
    assert sorted(on_file, key=lambda r: (r["controller"], r["scenario"])) == res.records
    for r in res.records:
        assert required <= r.keys() <= allowed, r.keys() ^ allowed
        assert "timing" in r and ("instance" in r) == (r["suite"] == "generalisation")
        assert ("traceback" in r) == (r["status"] == "failed") == (r["metrics"] is None)
        assert ("shield" in r) == (r["controller"] == "shield:straight_chaser")
    required, allowed = _declared(SummaryRow)
    assert set(allowed) == {"suite", "controller", "scenario", "episodes", "failed", *METRICS,
                            *SHIELD_KEYS}  # fmt: skip
    for row in res.summary:
        shielded = row["controller"] == "shield:straight_chaser"
        assert row.keys() == (required | set(SHIELD_KEYS) if shielded else required)


def test_a_failed_episode_closes_the_env_it_drops_from_the_cache():
    from agents.evaluation.episode import ControllerSpec, EpisodeRunner, EpisodeTask, RunSettings

    agents.register("test_exploding", Exploding, overwrite=True)
    runner = EpisodeRunner(RunSettings(time_limit=2.0))
    task = EpisodeTask(ControllerSpec.parse("test_exploding"), "gotoball_default", 0)
    env = runner.env(task.scenario, False)
    closed = []
    original = env.close
    env.close = lambda: (closed.append(True), original())[1]
    assert runner.run(task)["status"] == "failed"
    assert closed == [True] and (task.scenario, False) not in runner._envs
    runner.close()


def test_unknown_controller_and_scenario_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="davg_lmpc"):
        run_eval(controllers=["davg_lmcp"], scenarios=["paper_fig10"])
    with pytest.raises(ValueError, match="paper_fig10"):
        run_eval(scenarios=["paper_fig11"])
    with pytest.raises(ValueError, match=r"no_model|not installed"):
        run_eval(controllers=["sb3:/nonexistent/no_model.zip"], scenarios=["paper_fig10"])


OBSTACLE_SCENARIOS = ["paper_fig10", "start_inside_obstacle", "sudden_obstacle", "crowded_ball"]


def test_baseline_has_fewer_collisions_than_the_straight_chaser_on_obstacle_scenarios():
    res = run_eval(
        controllers=["davg_lmpc", "straight_chaser"],
        scenarios=OBSTACLE_SCENARIOS,
        episodes=2,
        base_seed=0,
        time_limit=15.0,
    )
    assert all(r["status"] == "ok" for r in res.records)
    total = {
        c: sum(r["metrics"]["collisions"] for r in res.records if r["controller"] == c)
        for c in ("davg_lmpc", "straight_chaser")
    }
    assert total["davg_lmpc"] < total["straight_chaser"], total


def test_cli_writes_records_table_markdown_and_plots(tmp_path, capsys):
    from agents.evaluation.cli import main

    out = tmp_path / "results.md"
    reading = tmp_path / "reading.md"
    reading.write_text("## Reading\n\nThe planner wins on collisions.\n")
    code = main(
        [
            "--controllers",
            "straight_chaser,random",
            "--scenarios",
            "gotoball_default",
            "--episodes",
            "2",
            "--time-limit",
            "2",
            "--records",
            str(tmp_path / "r.jsonl"),
            "--out",
            str(out),
            "--summary-json",
            str(tmp_path / "s.json"),
            "--no-progress",
            "--record",
            "random:gotoball_default:0",
            "--video-dir",
            str(tmp_path / "v"),
            "--append",
            str(reading),
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "straight_chaser" in printed and "t_ball med" in printed
    text = out.read_text()
    assert "python -m scripts.evaluate" in text and "| straight_chaser |" in text
    assert text.rstrip().endswith("The planner wins on collisions.")  # --append goes last
    pngs = sorted(p.name for p in (tmp_path / "results_plots").glob("*.png"))
    assert pngs == [
        "eval_collisions.png",
        "eval_iqm_library.png",
        "eval_pareto_library.png",
        "eval_success.png",
        "eval_time_to_ball.png",
        "eval_time_to_ball_km.png",
    ]
    aggs = json.loads((tmp_path / "results_plots" / "aggregates.json").read_text())
    assert aggs[0]["suite"] == "library" and "straight_chaser" in aggs[0]["iqm"]["time_score"]
    assert "## " in text and "P(X > Y)" in text  # the aggregate section made it into the report
    assert (tmp_path / "v" / "random_gotoball_default_0.gif").stat().st_size > 1000
    assert json.loads((tmp_path / "s.json").read_text())[0]["controller"] == "straight_chaser"
    assert main(["--controllers", "nope", "--no-progress"]) == 2
    assert "unknown controller 'nope'" in capsys.readouterr().err
    assert main(["--append", str(tmp_path / "missing.md"), "--no-progress"]) == 2
    assert "--append: no such markdown file" in capsys.readouterr().err
