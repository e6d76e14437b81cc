"""TrainConfig validation and its CLI (every field has an option and a help line)."""

from __future__ import annotations

import dataclasses
import json

import pytest

from agents.rl.config import TrainConfig, build_parser, parse_config


def test_every_field_has_a_cli_option_with_help():
    parser = build_parser()
    options = {a.dest: a for a in parser._actions}
    for f in dataclasses.fields(TrainConfig):
        assert f.name in options, f.name
        assert f.metadata["help"] and options[f.name].help.startswith(f.metadata["help"])


def test_cli_parses_types_and_overrides_a_json_config(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"train": {"algo": "sac", "n_envs": 3, "seed": 7}}))
    cfg = parse_config(
        ["--config", str(path), "--seed", "9", "--net-arch", "32", "16", "--no-norm-obs",
         "--perception", "none", "--time-limit", "12.5"]
    )  # fmt: skip
    assert cfg.algo == "sac" and cfg.n_envs == 3 and cfg.seed == 9
    assert cfg.net_arch == (32, 16) and cfg.norm_obs is False
    assert cfg.perception is None and cfg.time_limit == 12.5
    assert parse_config([]) == TrainConfig()


def test_round_trip_through_dict():
    cfg = TrainConfig(algo="sac", net_arch=(8, 8), curriculum="tiers")
    data = json.loads(json.dumps(cfg.to_dict()))
    assert TrainConfig.from_dict(data) == cfg


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"algo": "dqn"}, "algo must be one of"),
        ({"n_envs": 0}, "n_envs must be an int >= 1"),
        ({"gamma": 1.5}, r"gamma must be in \[0.0, 1.0\]"),
        ({"opponent_tier": "expert"}, "opponent_tier must be one of"),
        ({"net_arch": ()}, "net_arch must be positive ints"),
        ({"gradient_steps": 0}, "gradient_steps must be >= 1 or -1"),
        ({"time_limit": -1.0}, "time_limit must be in"),
        ({"collision_penalty": -0.5}, r"collision_penalty must be in \[0, 1e3\]"),
        ({"multiagent": True, "vec_env": "subproc"}, "vec_env must be 'dummy' with multiagent"),
    ],
)
def test_bad_values_name_the_field(kw, message):
    with pytest.raises(ValueError, match=message):
        TrainConfig(**kw)


def test_unknown_key_suggests_the_closest():
    with pytest.raises(ValueError, match="Did you mean 'n_envs'"):
        TrainConfig.from_dict({"n_env": 4})


def test_train_script_runs_end_to_end(tmp_path):
    """``scripts/train.py`` with a tiny budget, in a subprocess as a user would run it."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    out, log = tmp_path / "m", tmp_path / "log"
    args = [
        sys.executable, "-m", "scripts.train", "--total-timesteps", "256", "--n-envs", "2",
        "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--net-arch", "16",
        "--eval-freq", "128", "--n-eval-episodes", "1", "--time-limit", "2", "--perception",
        "none", "--scenario", "rl_interceptor", "--no-progress-bar", "--out-dir", str(out),
        "--log-dir", str(log), "--export-best",
    ]  # fmt: skip
    proc = subprocess.run(args, cwd=root, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "timesteps 0 -> 256" in proc.stdout and "exported the best" in proc.stdout
    saved = json.loads((out / "config.json").read_text())
    assert saved["exported"]["from"] == "best" and saved["train"]["time_limit"] == 2.0
    assert (out / "model.zip").exists() and (log / "tb").is_dir()


def test_reward_only_normalisation_keeps_eval_in_sync():
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.rl.envs import make_vec_env

    cfg = TrainConfig(norm_obs=False, norm_reward=True, n_envs=1, perception=None)
    train_env, eval_env = make_vec_env(cfg), make_vec_env(cfg, eval_env=True)
    assert isinstance(train_env, VecNormalize) and train_env.norm_reward
    assert isinstance(eval_env, VecNormalize) and not eval_env.norm_reward
    assert not eval_env.norm_obs and not eval_env.training


def test_task_overrides_reach_every_training_env():
    """collision_penalty / time_limit set the env's TaskConfig in single- and multi-agent envs."""
    from agents.rl.envs import make_single_env
    from agents.rl.multiagent import make_shared_vec_env

    cfg = TrainConfig(collision_penalty=5.0, time_limit=12.0, perception=None)
    mix = make_single_env(cfg)
    for i in range(len(mix.base_scenarios)):
        task = mix._env(i).config.task
        assert (task.collision_penalty, task.time_limit) == (5.0, 12.0)
    venv = make_shared_vec_env(cfg.replace(multiagent=True, n_envs=1))
    task = venv.envs[0].config.task
    assert (task.collision_penalty, task.time_limit) == (5.0, 12.0)
    assert TrainConfig().task_overrides() == {}
