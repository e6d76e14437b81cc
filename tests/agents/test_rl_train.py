"""Smoke tests of the SB3 training pipeline: a few-thousand-step PPO and SAC run each saves,
reloads through the Controller interface and drives the env; resumed training continues the
step count; the saved statistics and config are the ones used at load time."""

from __future__ import annotations

import json
import pickle

import gymnasium
import numpy as np
import pytest
from stable_baselines3.common.callbacks import BaseCallback

import agents
from agents.base import Controller
from agents.rl.config import TrainConfig
from agents.rl.curves import load_curves, plot_learning_curves
from agents.rl.envs import observation_signature
from agents.rl.policy import load_sb3_controller
from agents.rl.train import last_checkpoint, train

TINY = dict(
    scenario="rl_interceptor",
    perception=None,
    time_limit=6.0,
    n_envs=2,
    n_steps=128,
    batch_size=64,
    n_epochs=2,
    net_arch=(32, 32),
    eval_freq=1024,
    n_eval_episodes=2,
    checkpoint_freq=1024,
    learning_starts=256,
    buffer_size=5000,
    progress_bar=False,
    seed=0,
)


def tiny(tmp_path, name: str, **kw) -> TrainConfig:
    return TrainConfig(
        **{**TINY, **kw}, out_dir=str(tmp_path / name), log_dir=str(tmp_path / f"{name}_log")
    )


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ppo")
    cfg = tiny(tmp, "ppo", total_timesteps=2048)
    return cfg, train(cfg)


def run_episode(ctrl: Controller, seed: int, time_limit: float = 6.0) -> tuple[int, dict]:
    env = gymnasium.make(
        "soccer_env/GoToBall-v0", task={"time_limit": time_limit}, info_mode="full"
    )
    obs, info = env.reset(seed=seed)
    ctrl.reset(seed, info)
    steps = 0
    while True:
        a = ctrl.act(obs, info)
        assert a.shape == (4,) and a.dtype == np.float32
        assert np.all(np.abs(a) <= 1.0)
        obs, _, term, trunc, info = env.step(a)
        steps += 1
        if term or trunc:
            return steps, info["episode_metrics"]


def test_ppo_saves_reloads_and_drives(ppo_run):
    cfg, result = ppo_run
    out = result.out_dir
    for name in ("model.zip", "vecnormalize.pkl", "config.json", "evaluations.npz"):
        assert (out / name).exists(), name
    assert result.num_timesteps >= cfg.total_timesteps
    saved = json.loads((out / "config.json").read_text())
    assert TrainConfig.from_dict({**saved["train"], "net_arch": tuple(saved["train"]["net_arch"])})
    assert saved["train"]["algo"] == "ppo" and saved["num_timesteps"] == result.num_timesteps
    assert saved["observation"] == observation_signature()

    ctrl = agents.make(f"sb3:{out}")  # the registry goes through load_sb3_controller
    assert isinstance(ctrl, Controller)
    steps, metrics = run_episode(ctrl, seed=5)
    assert 0 < steps <= 120 and "collisions" in metrics


def test_controller_normalises_like_vecnormalize_and_is_deterministic(ppo_run):
    _, result = ppo_run
    ctrl = load_sb3_controller(result.out_dir)
    with open(result.out_dir / "vecnormalize.pkl", "rb") as fh:
        vn = pickle.load(fh)
    obs = np.random.default_rng(0).uniform(-1, 1, (5, 51)).astype(np.float32)
    ref = vn.normalize_obs(obs)  # SB3's own normalisation is the oracle
    mine = np.stack([ctrl.normalise(o) for o in obs])
    np.testing.assert_allclose(mine, ref, rtol=1e-5, atol=1e-5)
    assert not np.allclose(mine, obs)  # the statistics are really applied
    expected, _ = ctrl.model.predict(ref[0], deterministic=True)
    np.testing.assert_allclose(ctrl.act(obs[0], {}), np.clip(expected, -1, 1), atol=1e-6)
    np.testing.assert_array_equal(ctrl.act(obs[0], {}), ctrl.act(obs[0], {}))


def test_eval_logs_and_curves(ppo_run, tmp_path):
    _, result = ppo_run
    c = load_curves(result.out_dir)
    assert list(c["timesteps"]) == [1024.0, 2048.0]
    assert set(c) >= {"return", "success_rate", "collisions", "time_to_ball", "wall_time"}
    assert np.all((c["success_rate"] >= 0) & (c["success_rate"] <= 1))
    assert 0 < c["wall_time"][0] < c["wall_time"][1]  # training seconds at each evaluation
    paths = plot_learning_curves({"PPO": result.out_dir}, tmp_path / "fig")
    assert len(paths) == 4 and all(p.stat().st_size > 1000 for p in paths)


def test_sac_saves_reloads_and_drives(tmp_path):
    cfg = tiny(tmp_path, "sac", algo="sac", total_timesteps=1024, eval_freq=1024)
    result = train(cfg)
    assert result.num_timesteps >= 1024
    assert json.loads((result.out_dir / "config.json").read_text())["algo"] == "sac"
    ctrl = load_sb3_controller(result.out_dir / "model.zip")  # a zip path works too
    assert type(ctrl.model).__name__ == "SAC"
    steps, _ = run_episode(ctrl, seed=3)
    assert steps > 0


class _Interrupt(BaseCallback):
    """Simulates a killed run: raises once ``at`` steps are done (no final save)."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.at:
            raise KeyboardInterrupt
        return True


def test_resume_continues_step_count(tmp_path):
    cfg = tiny(tmp_path, "res", total_timesteps=2048, eval_freq=512, checkpoint_freq=1024)
    with pytest.raises(KeyboardInterrupt):
        train(cfg, extra_callbacks=[_Interrupt(1300)])
    ckpt = last_checkpoint(cfg.log_dir)
    assert ckpt is not None and ckpt[1] == 1024
    first_evals = load_curves(tmp_path / "res_log" / "eval")["timesteps"]
    assert list(first_evals) == [512.0, 1024.0]

    result = train(cfg.replace(resume=True))
    assert result.resumed_from == ckpt[0]
    assert result.start_timesteps == 1024  # continues from the checkpoint, not from zero
    assert 2048 <= result.num_timesteps < 2048 + 512
    curves = load_curves(result.out_dir)
    evals = curves["timesteps"]
    assert list(evals) == [512.0, 1024.0, 1536.0, 2048.0]  # the earlier curve is kept
    assert np.all(np.diff(curves["wall_time"]) > 0)  # wall-clock continues across the resume
    saved = json.loads((result.out_dir / "config.json").read_text())
    assert saved["run"]["resumed_at"] == 1024

    # Nothing left to do: resuming a finished run only re-exports it.
    again = train(cfg.replace(resume=True))
    assert again.start_timesteps == again.num_timesteps == result.num_timesteps


class _BufferProbe(BaseCallback):
    """Records the replay buffer's fill and first rows when (resumed) training starts."""

    def _on_training_start(self) -> None:
        buf = self.model.replay_buffer
        self.size = buf.size()
        self.first_obs = buf.observations[: self.size].copy()

    def _on_step(self) -> bool:
        return True


def test_sac_resume_restores_the_replay_buffer(tmp_path):
    cfg = tiny(
        tmp_path,
        "sacres",
        algo="sac",
        total_timesteps=1536,
        eval_freq=0,
        checkpoint_freq=1024,
        checkpoint_replay_buffer=True,
    )
    with pytest.raises(KeyboardInterrupt):
        train(cfg, extra_callbacks=[_Interrupt(1300)])
    ckpt, n = last_checkpoint(cfg.log_dir)
    assert n == 1024
    saved_buf = ckpt.with_name("ckpt_replay_buffer_1024_steps.pkl")
    with open(saved_buf, "rb") as fh:
        saved = pickle.load(fh)
    # One buffer row holds one transition per env; SB3 checkpoints inside the step callback,
    # before that step's transitions are stored, so the checkpoint at N holds N / n_envs - 1 rows.
    rows = 1024 // cfg.n_envs - 1

    probe = _BufferProbe()
    result = train(cfg.replace(resume=True), extra_callbacks=[probe])
    assert result.start_timesteps == 1024
    assert probe.size == rows == saved.size()
    np.testing.assert_array_equal(probe.first_obs, saved.observations[:rows])
    # The final checkpoint carries the buffer too, so a later resume continues from it.
    last, m = last_checkpoint(cfg.log_dir)
    assert m == result.num_timesteps
    assert last.with_name(f"ckpt_replay_buffer_{m}_steps.pkl").exists()


def test_sac_resume_without_buffer_warns(tmp_path):
    cfg = tiny(tmp_path, "sacnb", algo="sac", total_timesteps=1024, eval_freq=0)
    train(cfg)
    with pytest.warns(UserWarning, match="without its replay buffer"):
        train(cfg.replace(resume=True, total_timesteps=1280))


def test_a_curated_headline_folder_is_never_overwritten(tmp_path):
    """The headline models are curated copies of a selected seed (``selected`` in config.json):
    training or exporting into such a folder is refused before anything is written."""
    from agents.rl.train import export_best

    out = tmp_path / "headline"
    out.mkdir()
    saved = {"algo": "ppo", "selected": {"copy_of": "models/gotoball_ppo_gen_s0"}}
    (out / "config.json").write_text(json.dumps(saved))
    (out / "model.zip").write_bytes(b"curated")
    cfg = TrainConfig(
        **{**TINY, "total_timesteps": 256}, out_dir=str(out), log_dir=str(tmp_path / "log")
    )
    with pytest.raises(ValueError, match=r"headline.*curated.*gotoball_ppo_gen_s0.*--out-dir"):
        train(cfg)
    with pytest.raises(ValueError, match="curated"):
        export_best(tmp_path / "log", out)
    assert (out / "model.zip").read_bytes() == b"curated"
    assert json.loads((out / "config.json").read_text()) == saved
    assert not (tmp_path / "log").exists()  # refused before the log folder was made


def test_the_default_out_dir_is_outside_the_committed_models():
    assert not TrainConfig().out_dir.startswith("models/")
