"""Evaluation suites: generalisation families (instances per episode, split-dependent seeds),
scenario files, ``ball_known``, per-suite summaries and the CLI's suite selection."""

from __future__ import annotations

import json

import pytest

from agents.evaluation import env_seed, read_records, with_ball_known
from agents.evaluation.cli import main
from agents.evaluation.config import DEFAULT_SCENARIOS, build_parser, parse_config
from agents.evaluation.episode import ControllerSpec, EpisodeRunner, EpisodeTask, RunSettings
from agents.evaluation.suites import FILES, GENERALISATION, LIBRARY
from soccer_env.scenarios.families import family_names, make_instance
from tests.agents.eval_helpers import run_eval

CHASER = ControllerSpec.parse("straight_chaser")


def test_family_episodes_are_paired_instances_whose_seeds_depend_on_the_split():
    fams = ["open_field", "crowd"]
    train = run_eval(
        controllers=["straight_chaser", "random"], scenarios=fams, instances=2, split="train"
    )
    assert all(r["status"] == "ok" for r in train.records), [r["error"] for r in train.records]
    assert len(train.records) == 2 * 2 * 2
    for r in train.records:
        assert r["suite"] == GENERALISATION
        assert r["instance"] == f"{r['scenario']}-train-{r['episode']}"
        assert r["env_seed"] == env_seed(0, r["scenario"], r["episode"], "train")
    seeds = {
        c: [
            (r["scenario"], r["episode"], r["env_seed"])
            for r in train.records
            if r["controller"] == c
        ]
        for c in ("straight_chaser", "random")
    }
    assert seeds["straight_chaser"] == seeds["random"]  # paired across controllers
    valid = run_eval(
        controllers=["straight_chaser"], scenarios=fams, instances=2, split="validation"
    )
    train_seeds = {r["env_seed"] for r in train.records}
    assert not train_seeds & {r["env_seed"] for r in valid.records}
    assert {r["instance"] for r in valid.records} == {
        f"{f}-validation-{i}" for f in fams for i in range(2)
    }


def test_library_env_seeds_do_not_depend_on_the_split():
    a = run_eval(episodes=2, split="train")
    b = run_eval(episodes=2, split="test")
    assert [r["env_seed"] for r in a.records] == [r["env_seed"] for r in b.records]
    assert [r["env_seed"] for r in a.records] == [
        env_seed(0, "gotoball_default", e) for e in (0, 1)
    ]
    assert all(r["suite"] == LIBRARY and "instance" not in r for r in a.records)


def test_each_family_episode_builds_its_own_instance_and_only_the_last_env_is_cached():
    runner = EpisodeRunner(RunSettings(time_limit=1.5, split="test"))
    tasks = [EpisodeTask(CHASER, "static_clutter", i, suite=GENERALISATION) for i in (0, 1)]
    scs = [runner.scenario(t) for t in tasks]
    for i, sc in enumerate(scs):
        expected = make_instance("static_clutter", "test", i)
        assert sc.name == expected.name and sc.humans == expected.humans
        assert sc.time_limit == 1.5  # the run's override
    assert scs[0].humans != scs[1].humans
    runner.env(tasks[0], False)
    runner.env(tasks[1], False)
    assert list(runner._envs) == [(("static_clutter", 1), False)]
    runner.env("gotoball_default", False)  # a library env stays cached beside it
    assert len(runner._envs) == 2
    runner.close()


def test_ball_known_merges_into_preset_dict_config_and_the_scenarios_own_perception():
    from soccer_env.perception import PerceptionConfig

    assert with_ball_known("high") == {"preset": "high", "ball_known": True}
    assert with_ball_known({"noise_scale": 0.5}) == {"noise_scale": 0.5, "ball_known": True}
    assert with_ball_known(None) is None  # ground truth sees the ball anyway
    assert with_ball_known(PerceptionConfig()).ball_known is True
    settings = RunSettings(perception="low", ball_known=True, split="validation")
    assert settings.env_perception == {"preset": "low", "ball_known": True}
    assert RunSettings(perception="low").env_perception == "low"
    runner = EpisodeRunner(settings)
    task = EpisodeTask(CHASER, "mixed", 0, suite=GENERALISATION)
    own = make_instance("mixed", "validation", 0).perception
    assert isinstance(own, dict) and "ball_known" not in own
    assert runner.scenario(task).perception == {**own, "ball_known": True}
    env = runner.env(task, False)
    assert env.unwrapped.par._perception.config.ball_known is True
    lib = runner.env("gotoball_default", False)
    assert lib.unwrapped.par._perception.config.ball_known is True
    runner.close()
    plain = EpisodeRunner(RunSettings(perception="low"))
    assert plain.env("gotoball_default", False).unwrapped.par._perception.config.ball_known is False
    plain.close()


def _scenario_toml(path, name):
    robot = '[[robots]]\nteam = "blue"\npose = [-2.0, 0.0, 0.0]\n'
    text = f'name = "{name}"\nball = [2.0, 0.0]\n\n{robot}'
    path.write_text(text)
    return path


def test_scenario_files_run_as_suite_files_in_worker_processes(tmp_path, capsys):
    folder = tmp_path / "scen"
    folder.mkdir()
    _scenario_toml(folder / "a.toml", "my_a")
    _scenario_toml(folder / "b.toml", "my_b")
    summary = tmp_path / "s.json"
    argv = ["--controllers", "straight_chaser,random", "--scenario-file", str(folder)]
    argv += ["--episodes", "2", "--time-limit", "1", "--workers", "2", "--no-progress"]
    argv += ["--records", str(tmp_path / "r.jsonl"), "--summary-json", str(summary)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "== scenario files ==" in out and "library" not in out
    header, recs = read_records(tmp_path / "r.jsonl")
    assert len(recs) == 2 * 2 * 2 and all(r["status"] == "ok" for r in recs)
    assert {(r["suite"], r["scenario"]) for r in recs} == {(FILES, "my_a"), (FILES, "my_b")}
    assert header["settings"]["scenario_files"] == [str(folder / "a.toml"), str(folder / "b.toml")]
    rows = json.loads(summary.read_text())
    assert {(r["suite"], r["controller"], r["scenario"]) for r in rows} == {
        (FILES, c, s) for c in ("straight_chaser", "random") for s in ("my_a", "my_b", "ALL")
    }


def test_files_and_families_give_the_same_records_in_one_process_and_two_workers(tmp_path):
    from agents.evaluation import comparable

    _scenario_toml(tmp_path / "c.toml", "my_c")
    kw = {"instances": [3], "split": "test", "scenario_files": [tmp_path / "c.toml"]}
    one = run_eval(["random", "straight_chaser"], ["inside"], workers=1, **kw)
    two = run_eval(["random", "straight_chaser"], ["inside"], workers=2, **kw)
    assert one.suites == {GENERALISATION: ["inside"], FILES: ["my_c"]}
    assert [r["status"] for r in one.records] == ["ok"] * 4
    assert [comparable(r) for r in one.records] == [comparable(r) for r in two.records]
    assert {r["instance"] for r in one.records if r["suite"] == GENERALISATION} == {"inside-test-3"}


def test_scenario_file_errors_are_clear(tmp_path):
    (tmp_path / "empty").mkdir()
    a = _scenario_toml(tmp_path / "a.toml", "dup")
    b = _scenario_toml(tmp_path / "b.toml", "dup")
    lib = _scenario_toml(tmp_path / "lib.toml", "paper_fig10")
    fam = _scenario_toml(tmp_path / "fam.toml", "crowd")
    cases = [
        ([tmp_path / "missing.toml"], "no such file or folder"),
        ([tmp_path / "empty"], "no \\*.toml files"),
        ([a, b], "'dup' appears in both"),
        ([lib], "is a library scenario"),
        ([fam], "is a generalisation family"),
    ]
    for files, message in cases:
        with pytest.raises(ValueError, match=message):
            run_eval(scenarios=["dup"], scenario_files=files)
    path = tmp_path / "r.jsonl"
    for files, message in cases:
        args = ["--controllers", "random", "--no-progress", "--records", str(path)]
        assert main(args + [a for f in files for a in ("--scenario-file", str(f))]) == 2, message
    assert not path.exists()


def _select(*argv):
    return parse_config(list(argv)).scenario_names()


def test_cli_suite_selection(tmp_path, capsys):
    f = _scenario_toml(tmp_path / "f.toml", "from_file")
    assert _select() == list(DEFAULT_SCENARIOS)
    assert _select("--scenario-file", str(f)) == ["from_file"]
    assert _select("--suite", "library", "--scenario-file", str(f)) == [
        *DEFAULT_SCENARIOS,
        "from_file",
    ]
    assert _select("--suite", "generalisation") == list(family_names())
    assert _select("--families", "crowd,sudden") == ["crowd", "sudden"]
    both = _select("--suite", "library", "--suite", "generalisation", "--scenarios", "paper_fig10")
    assert both == ["paper_fig10", *family_names()]
    assert _select("--suite", "library,generalisation", "--families", "inside") == [
        *DEFAULT_SCENARIOS,
        "inside",
    ]
    for argv, message in [
        (("--suite", "generalisation", "--scenarios", "paper_fig10"), "need the library suite"),
        (("--suite", "library", "--families", "crowd"), "need the generalisation suite"),
    ]:
        with pytest.raises(SystemExit) as exc:
            _select(*argv)
        assert exc.value.code == 2 and message in capsys.readouterr().err
    parser = build_parser()
    assert parser.parse_args([]).split == "validation"
    assert parser.parse_args([]).instances == 10


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--suite", "generalization", "Did you mean 'generalisation'"),
        ("--split", "tset", "Did you mean 'test'"),
        ("--families", "crowed", "Did you mean 'crowd'"),
        ("--instances", "0", "must be an integer >= 1"),
    ],
)
def test_cli_rejects_bad_suite_options(flag, value, message, capsys):
    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args([flag, value])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err


def test_cli_runs_library_and_generalisation_with_a_table_per_suite(tmp_path, capsys):
    summary = tmp_path / "s.json"
    records = tmp_path / "r.jsonl"
    argv = ["--controllers", "straight_chaser,random", "--suite", "library,generalisation"]
    argv += [
        "--scenarios",
        "gotoball_default",
        "--episodes",
        "1",
        "--families",
        "open_field,sudden",
    ]
    argv += ["--instances", "2", "--split", "train", "--time-limit", "1", "--ball-known"]
    argv += ["--no-progress", "--records", str(records), "--summary-json", str(summary)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    lib, gen = (
        out.index("== library scenarios =="),
        out.index("== generalisation families (split train) =="),
    )
    assert lib < gen and "open_field" in out[gen:] and "open_field" not in out[:gen]
    rows = json.loads(summary.read_text())
    keys = [(r["suite"], r["controller"], r["scenario"]) for r in rows]
    expected = [(LIBRARY, c, "gotoball_default") for c in ("straight_chaser", "random")]
    expected += [
        (GENERALISATION, c, s)
        for c in ("straight_chaser", "random")
        for s in ("open_field", "sudden", "ALL")
    ]
    assert keys == expected  # ALL pools per suite; the one-scenario library suite has none
    gen_all = next(r for r in rows if r["suite"] == GENERALISATION and r["scenario"] == "ALL")
    assert gen_all["episodes"] == 4 and "collisions" in gen_all and "time_to_ball" in gen_all
    header, recs = read_records(records)
    assert header["settings"]["split"] == "train" and header["settings"]["ball_known"] is True
    assert header["controllers"]["random"] == {"name": "random", "kwargs": {}}
    assert len(recs) == 2 * (1 + 2 * 2)
    # A resume under another split is another experiment: refused.
    assert main([*argv[:-4], "--split", "validation", "--records", str(records), "--resume"]) == 2
    assert "settings" in capsys.readouterr().err
