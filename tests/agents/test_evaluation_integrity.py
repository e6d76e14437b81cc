"""Evaluation integrity: what a resume accepts, options checked before any episode (and before the
records file is touched), failed episodes run again, malformed records lines, no orphaned
workers, and safe video names for any controller label."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import agents
from agents import Controller
from agents.evaluation import read_records
from agents.evaluation.checks import parse_record_pattern, safe_name
from agents.evaluation.cli import main
from tests.agents.eval_helpers import run_eval

REPO = Path(__file__).resolve().parents[2]


def _record(controller="random", scenario="gotoball_default", episode=0):
    return {
        "type": "episode",
        "controller": controller,
        "scenario": scenario,
        "episode": episode,
        "status": "ok",
        "metrics": None,
    }


@pytest.mark.parametrize(
    "first", ["", "not json at all\n", '{"type": "run"}\n', '{"type": "run", "settings": 3}\n']
)
def test_resume_refuses_a_records_file_without_a_valid_header(tmp_path, first):
    path = tmp_path / "r.jsonl"
    path.write_text(first + json.dumps(_record()) + "\n")
    before = path.read_text()
    with pytest.raises(ValueError, match="not a run header"):
        run_eval(records_path=path, resume=True)
    assert path.read_text() == before


def test_resume_compares_controller_kwargs_and_accepts_new_controllers(tmp_path):
    path = tmp_path / "r.jsonl"
    chaser = ("straight_chaser", {"heading_gain": 2.0})
    run_eval(controllers=[chaser], records_path=path)
    with pytest.raises(ValueError, match=r"controller 'straight_chaser' was run as .*2\.0"):
        run_eval(
            controllers=[("straight_chaser", {"heading_gain": 3.0})], records_path=path, resume=True
        )
    res = run_eval(controllers=[chaser, "random"], records_path=path, resume=True)
    assert res.resumed == 1 and len(res.records) == 2
    header, _ = read_records(path)
    assert header["controllers"] == {
        "straight_chaser": {"name": "straight_chaser", "kwargs": {"heading_gain": 2.0}},
        "random": {"name": "random", "kwargs": {}},
    }


def test_controller_kwargs_are_checked_before_any_episode_runs(tmp_path):
    path = tmp_path / "r.jsonl"
    bad = [
        (("straight_chaser", {"heading_gian": 2.0}), "Did you mean 'heading_gain'"),
        (("davg_lmpc", {"margn": 0.1}), "Did you mean 'margin'"),
        (("straight_chaser", {"speed_fraction": 5.0}), "speed_fraction"),
    ]
    for spec, message in bad:
        with pytest.raises(ValueError, match=message):
            run_eval(controllers=[spec], records_path=path)
    assert not path.exists()


def test_cli_rejects_kwargs_for_a_controller_not_evaluated(tmp_path, capsys):
    path = tmp_path / "r.jsonl"
    argv = ["--controllers", "straight_chaser", "--records", str(path), "--no-progress"]
    assert main([*argv, "--controller-kwargs", '{"straight_chasr": {"heading_gain": 2}}']) == 2
    assert "Did you mean 'straight_chaser'" in capsys.readouterr().err
    assert main([*argv, "--controller-kwargs", '{"straight_chaser": {"heading_gian": 2}}']) == 2
    assert "Did you mean 'heading_gain'" in capsys.readouterr().err
    assert not path.exists()


@pytest.mark.parametrize(
    ("flag", "value", "message"),
    [
        ("--perception", "defualt", "Did you mean 'default'"),
        ("--time-limit", "0", "> 0"),
        ("--time-limit", "-1", "> 0"),
        ("--time-limit", "nan", "finite"),
        ("--time-limit", "inf", "finite"),
        ("--seed", "-1", ">= 0"),
        ("--workers", "0", ">= 1"),
    ],
)
def test_bad_options_exit_2_without_touching_the_records_file(
    tmp_path, capsys, flag, value, message
):
    kept = tmp_path / "kept.jsonl"
    kept.write_text("precious\n")
    new = tmp_path / "new.jsonl"
    for records in (kept, new):
        argv = ["--controllers", "random", "--scenarios", "gotoball_default", "--episodes", "1"]
        argv += ["--records", str(records), "--overwrite", "--no-progress", flag, value]
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert flag in err and message in err
    assert kept.read_text() == "precious\n"
    assert not new.exists()


def test_bad_options_are_rejected_by_eval_config(tmp_path):
    path = tmp_path / "r.jsonl"
    for kw, message in [
        ({"time_limit": float("nan")}, "time_limit"),
        ({"time_limit": -2.0}, "time_limit"),
        ({"base_seed": -1}, "base_seed"),
        ({"workers": 0}, "workers"),
        ({"perception": "hihg"}, "Did you mean 'high'"),
        ({"split": "tets"}, "Did you mean 'test'"),
    ]:
        with pytest.raises(ValueError, match=message):
            run_eval(records_path=path, **kw)
    assert not path.exists()


FLAKY = {"fail": True}


class Flaky(Controller):
    def reset(self, seed, info):
        if FLAKY["fail"]:
            raise RuntimeError("flaky failure")

    def act(self, observation, info):
        return np.zeros(4, np.float32)


def test_failed_episodes_are_run_again_on_resume(tmp_path, monkeypatch):
    agents.register("test_flaky", Flaky, overwrite=True)
    path = tmp_path / "r.jsonl"
    first = run_eval(controllers=["test_flaky"], episodes=2, records_path=path)
    assert [r["status"] for r in first.records] == ["failed", "failed"]
    monkeypatch.setitem(FLAKY, "fail", False)
    again = run_eval(controllers=["test_flaky"], episodes=2, records_path=path, resume=True)
    assert again.resumed == 0
    assert [(r["episode"], r["status"]) for r in again.records] == [(0, "ok"), (1, "ok")]
    assert again.summary[0]["failed"] == 0
    _, recs = read_records(path)
    assert [r["status"] for r in recs] == ["failed", "failed", "ok", "ok"]
    third = run_eval(controllers=["test_flaky"], episodes=2, records_path=path, resume=True)
    assert third.resumed == 2 and [r["status"] for r in third.records] == ["ok", "ok"]
    assert len(read_records(path)[1]) == 4


def test_json_lines_that_are_not_records_are_skipped_with_a_warning(tmp_path):
    path = tmp_path / "r.jsonl"
    run_eval(records_path=path)
    with path.open("a") as fh:
        fh.write("[1, 2]\n")
        fh.write('{"type": "episode"}\n')
        fh.write("7\n")
        fh.write('{"type": "episode", "controller": "random", "scenario": "x", "episode": "0"}\n')
    with pytest.warns(UserWarning) as caught:
        header, recs = read_records(path)
    lines = sorted(int(m.group(1)) for w in caught if (m := re.search(r":(\d+): ", str(w.message))))
    assert lines == [3, 4, 5, 6]
    assert header is not None and len(recs) == 1
    with pytest.warns(UserWarning, match="not an episode record"):
        res = run_eval(episodes=2, records_path=path, resume=True)
    assert res.resumed == 1 and len(res.records) == 2


def test_record_patterns_split_from_the_right_and_video_names_are_safe(tmp_path):
    assert parse_record_pattern("sb3:models/x.zip:paper_fig10:0") == (
        "sb3:models/x.zip",
        "paper_fig10",
        "0",
    )
    with pytest.raises(ValueError, match="CONTROLLER:SCENARIO:EPISODE"):
        parse_record_pattern("paper_fig10:0")
    assert safe_name("random") == "random" and safe_name("a-b.c_1") == "a-b.c_1"
    names = {safe_name(s) for s in ("a/b", "a:b", "a_b", "a b", "..")}
    assert len(names) == 5 and all(re.fullmatch(r"[A-Za-z0-9._-]+", n) for n in names)
    label = "sb3:models/x:v1"
    videos = tmp_path / "v"
    res = run_eval(
        controllers=[(label, "random", {})],
        episodes=2,
        record=[f"{label}:gotoball_default:1"],
        video_dir=videos,
    )
    [filmed] = [r for r in res.records if "video" in r]
    assert filmed["episode"] == 1
    files = [p for p in videos.rglob("*") if p.is_file()]
    assert files == [Path(filmed["video"])] and files[0].parent == videos
    assert re.fullmatch(r"[A-Za-z0-9._-]+", files[0].name) and files[0].stat().st_size > 100


SLEEPY = """
import os
import time
from pathlib import Path

import numpy as np

import agents
from agents import Controller


class Sleepy(Controller):
    def reset(self, seed, info):
        Path(os.environ["SLEEPY_DIR"], f"{os.getpid()}.pid").write_text("worker")

    def act(self, observation, info):
        time.sleep(0.05)
        return np.zeros(4, np.float32)


agents.register("sleepy", Sleepy, overwrite=True)
"""


def _alive(pid: int) -> bool:
    if not Path("/proc").is_dir():  # no procfs: signal 0 tells whether the pid exists
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"  # a zombie has exited


def test_killing_the_parent_leaves_no_worker_processes(tmp_path):
    (tmp_path / "sleepy_ctrl.py").write_text(SLEEPY)
    pids_dir = tmp_path / "pids"
    pids_dir.mkdir()
    script = textwrap.dedent(
        """
        from agents.evaluation import EvalConfig, evaluate
        evaluate(EvalConfig(controllers=["sleepy"], scenarios=["gotoball_default"], episodes=4,
                            workers=2, imports=["sleepy_ctrl"], time_limit=60.0, progress=False))
        """
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(tmp_path), str(REPO)]),
        "SLEEPY_DIR": str(pids_dir),
    }
    parent = subprocess.Popen([sys.executable, "-c", script], cwd=REPO, env=env)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while len(workers) < 2 and time.monotonic() < deadline and parent.poll() is None:
            time.sleep(0.1)
            workers = [int(p.stem) for p in pids_dir.glob("*.pid")]
        assert len(workers) == 2, "the workers did not start their episodes"
        assert all(_alive(pid) for pid in workers)
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 5
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [pid for pid in workers if _alive(pid)], "workers outlived their parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
        for pid in workers:  # only the processes this test started
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)


def test_dict_valued_controller_kwargs_run(tmp_path):
    # Specs are cached by value: a dict in the kwargs (unhashable) must not fail the episode.
    spec = ("shield:straight_chaser", {"shield": {"margin": 0.15}})
    res = run_eval(controllers=[spec], episodes=2)
    assert [r["status"] for r in res.records] == ["ok", "ok"]
