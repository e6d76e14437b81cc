"""Policies with memory (issue 13): frame stacking (``frame_stack``) and RecurrentPPO.

Both train, export, reload as controllers and evaluate; the controller reproduces the training
wrapper stack (DummyVecEnv + VecNormalize + VecFrameStack) and the LSTM state exactly, step by
step, and ``reset`` clears that memory.
"""

from __future__ import annotations

import json
import pickle
import shutil

import numpy as np
import pytest
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import (
    VecFrameStack,
    VecNormalize,
    sync_envs_normalization,
    unwrap_vec_normalize,
)

import agents
from agents.rl.config import TrainConfig, parse_config
from agents.rl.envs import make_vec_env, observation_signature, stacks_raw_frames
from agents.rl.policy import SB3Controller, load_sb3_controller
from agents.rl.train import export_best, last_checkpoint, train

STATS = "vecnormalize.pkl"
TINY = dict(
    scenario="rl_interceptor",
    perception=None,
    time_limit=3.0,
    n_envs=2,
    n_steps=64,
    batch_size=64,
    n_epochs=1,
    net_arch=(16,),
    lstm_hidden_size=8,
    eval_freq=128,
    n_eval_episodes=1,
    checkpoint_freq=128,
    total_timesteps=256,
    progress_bar=False,
)


def tiny(tmp_path, name: str, **kw) -> TrainConfig:
    return TrainConfig(
        **{**TINY, **kw}, out_dir=str(tmp_path / name), log_dir=str(tmp_path / f"{name}_log")
    )


@pytest.fixture(scope="module")
def stack_run(tmp_path_factory):
    cfg = tiny(tmp_path_factory.mktemp("stack"), "ppo3", frame_stack=3)
    return cfg, train(cfg)


@pytest.fixture(scope="module")
def lstm_run(tmp_path_factory):
    cfg = tiny(tmp_path_factory.mktemp("lstm"), "rppo", algo="recurrent_ppo")
    return cfg, train(cfg)


def eval_stack(cfg: TrainConfig, stats_path) -> VecFrameStack | VecNormalize:
    """The training wrapper stack (the eval env's) with a model folder's saved statistics."""
    venv = make_vec_env(cfg, eval_env=True)
    norm = unwrap_vec_normalize(venv)
    with open(stats_path, "rb") as fh:
        norm.obs_rms = pickle.load(fh).obs_rms
    assert not norm.training
    return venv


def reference_episodes(model, venv, n_episodes: int) -> list[tuple[list, list]]:
    """(raw observations, actions) per episode: ``model.predict`` on the wrapper stack's obs,
    the LSTM state carried and ``episode_start`` set as SB3's evaluate_policy does."""
    norm = unwrap_vec_normalize(venv)
    recurrent = isinstance(model, RecurrentPPO)
    obs = venv.reset()
    state, start = None, np.ones(1, dtype=bool)
    episodes: list[tuple[list, list]] = [([], [])]
    while len(episodes) <= n_episodes:
        if recurrent:
            act, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        else:
            act, _ = model.predict(obs, deterministic=True)
        # What the robot sees: the newest raw frame (VecNormalize's input is a stack for sac).
        episodes[-1][0].append(norm.get_original_obs()[0, -51:].copy())
        episodes[-1][1].append(act[0].copy())
        obs, _, done, _ = venv.step(act)
        start = done
        if done[0]:
            episodes.append(([], []))
    return episodes[:n_episodes]


def controller_actions(ctrl, raw_obs, reset: bool = True) -> np.ndarray:
    if reset:
        ctrl.reset(0, {})
    return np.stack([ctrl.act(o, {}) for o in raw_obs])


def assert_reproduces_wrappers_and_resets(make_ctrl, model, venv) -> None:
    """``make_ctrl()`` builds a fresh controller for ``model``; ``venv`` is its wrapper stack."""
    (obs_a, act_a), (obs_b, act_b) = reference_episodes(model, venv, 2)
    assert len(obs_a) > 5 and len(obs_b) > 5
    # One controller over two episodes (reset between them) = the vec env stack, step by step.
    ctrl = make_ctrl()
    np.testing.assert_array_equal(controller_actions(ctrl, obs_a), np.stack(act_a))
    np.testing.assert_array_equal(controller_actions(ctrl, obs_b), np.stack(act_b))
    # ... = a fresh controller on the second episode.
    np.testing.assert_array_equal(controller_actions(make_ctrl(), obs_b), np.stack(act_b))
    # Without the reset, the first episode's memory changes the second's first action: the
    # memory is real, and reset() is what clears it.
    controller_actions(ctrl, obs_a)
    stale = controller_actions(ctrl, obs_b, reset=False)
    assert not np.array_equal(stale[0], act_b[0])


def test_config_and_cli_accept_the_memory_options():
    cfg = parse_config(
        ["--algo", "recurrent_ppo", "--frame-stack", "4", "--lstm-hidden-size", "32",
         "--n-lstm-layers", "2"]
    )  # fmt: skip
    assert (cfg.algo, cfg.frame_stack, cfg.lstm_hidden_size, cfg.n_lstm_layers) == (
        "recurrent_ppo", 4, 32, 2
    )  # fmt: skip
    assert TrainConfig().frame_stack == 1
    for kw, msg in (
        ({"frame_stack": 0}, "frame_stack must be an int >= 1"),
        ({"lstm_hidden_size": 0}, "lstm_hidden_size must be an int >= 1"),
        ({"n_lstm_layers": 0}, "n_lstm_layers must be an int >= 1"),
        ({"frame_stack": 2.0}, "frame_stack must be an int"),
    ):
        with pytest.raises(ValueError, match=msg):
            TrainConfig(**kw)


def test_frame_stack_sits_above_normalisation_and_eval_stats_sync():
    cfg = TrainConfig(**{**TINY, "n_envs": 1, "frame_stack": 3})
    train_env, eval_env = make_vec_env(cfg), make_vec_env(cfg, eval_env=True)
    for venv in (train_env, eval_env):
        assert isinstance(venv, VecFrameStack) and isinstance(venv.venv, VecNormalize)
        assert venv.observation_space.shape == (153,)
    first = train_env.reset()
    norm = unwrap_vec_normalize(train_env)
    # SB3's stacking: zeros at the episode start, the newest normalised frame last.
    np.testing.assert_array_equal(first[0, :102], 0.0)
    np.testing.assert_array_equal(first[0, 102:], norm.normalize_obs(norm.get_original_obs())[0])
    prev = first[0, 102:].copy()
    obs, *_ = train_env.step(np.zeros((1, 4), np.float32))
    np.testing.assert_array_equal(obs[0, 51:102], prev)
    np.testing.assert_array_equal(obs[0, 102:], norm.normalize_obs(norm.get_original_obs())[0])
    for _ in range(5):
        train_env.step(np.full((1, 4), 0.5, np.float32))
    sync_envs_normalization(train_env, eval_env)  # EvalCallback's call walks both stacks
    np.testing.assert_array_equal(unwrap_vec_normalize(eval_env).obs_rms.mean, norm.obs_rms.mean)
    assert norm.obs_rms.mean.shape == (51,) and norm.obs_rms.count > 1


def test_sac_stacks_raw_frames_below_the_normaliser():
    """SB3's off-policy replay buffer stores VecNormalize's original observations, so for sac
    the stack goes below it (SB3 issue #693); the statistics then cover the whole stack."""
    cfg = TrainConfig(**{**TINY, "algo": "sac", "n_envs": 1, "frame_stack": 2})
    assert stacks_raw_frames("sac") and not stacks_raw_frames("ppo")
    assert not stacks_raw_frames("recurrent_ppo")
    for venv in (make_vec_env(cfg), make_vec_env(cfg, eval_env=True)):
        assert isinstance(venv, VecNormalize) and isinstance(venv.venv, VecFrameStack)
        assert venv.obs_rms.mean.shape == (102,)
        obs = venv.reset()
        raw = venv.get_original_obs()
        np.testing.assert_array_equal(raw[0, :51], 0.0)  # raw zero padding, then normalised
        np.testing.assert_array_equal(obs, venv.normalize_obs(raw))


def test_frame_stacked_ppo_trains_exports_and_acts_like_the_wrappers(stack_run):
    cfg, result = stack_run
    out = result.out_dir
    saved = json.loads((out / "config.json").read_text())
    assert saved["train"]["frame_stack"] == 3 and saved["algo"] == "ppo"
    assert saved["observation"] == observation_signature()  # one frame's layout
    with open(out / "vecnormalize.pkl", "rb") as fh:
        assert pickle.load(fh).obs_rms.mean.shape == (51,)
    ctrl = agents.make(f"sb3:{out}")
    assert isinstance(ctrl, SB3Controller) and ctrl.frame_stack == 3 and not ctrl.recurrent
    assert not ctrl.stack_raw
    assert ctrl.shape == (51,) and ctrl.input_shape == (153,)
    assert_reproduces_wrappers_and_resets(
        lambda: load_sb3_controller(out), ctrl.model, eval_stack(cfg, out / STATS)
    )
    assert list(np.load(out / "eval_metrics.npz")["timesteps"]) == [128.0, 256.0]


def test_frame_stacked_sac_trains_and_acts_like_the_wrappers(tmp_path):
    cfg = tiny(tmp_path, "sac2", algo="sac", frame_stack=2, learning_starts=64, buffer_size=1000)
    result = train(cfg)
    ctrl = load_sb3_controller(result.out_dir)
    assert type(ctrl.model).__name__ == "SAC" and ctrl.input_shape == (102,) and ctrl.stack_raw
    with open(result.out_dir / STATS, "rb") as fh:
        assert pickle.load(fh).obs_rms.mean.shape == (102,)
    assert ctrl.model.replay_buffer.observations.shape[-1] == 102
    assert_reproduces_wrappers_and_resets(
        lambda: load_sb3_controller(result.out_dir),
        ctrl.model,
        eval_stack(cfg, result.out_dir / STATS),
    )


def test_recurrent_ppo_trains_exports_and_carries_its_state(lstm_run):
    cfg, result = lstm_run
    out = result.out_dir
    saved = json.loads((out / "config.json").read_text())
    assert saved["algo"] == "recurrent_ppo" and saved["train"]["lstm_hidden_size"] == 8
    ctrl = agents.make(f"sb3:{out}")
    assert isinstance(ctrl.model, RecurrentPPO) and ctrl.recurrent and ctrl.frame_stack == 1
    assert ctrl.model.policy.lstm_actor.hidden_size == 8
    assert_reproduces_wrappers_and_resets(
        lambda: load_sb3_controller(out), ctrl.model, eval_stack(cfg, out / STATS)
    )
    # Without config.json the algorithm is still recognised from the zip.
    bare = out.parent / "bare"
    bare.mkdir()
    for name in ("model.zip", STATS):
        shutil.copy(out / name, bare / name)
    assert isinstance(load_sb3_controller(bare).model, RecurrentPPO)


def test_recurrent_ppo_resumes_and_exports_best(tmp_path):
    """With a frame stack too, so the normaliser to restore sits below the VecFrameStack."""
    cfg = tiny(tmp_path, "r", algo="recurrent_ppo", frame_stack=2, total_timesteps=128)
    first = train(cfg)
    assert first.num_timesteps == 128 and last_checkpoint(cfg.log_dir)[1] == 128
    result = train(cfg.replace(resume=True, total_timesteps=256))
    assert (result.start_timesteps, result.num_timesteps) == (128, 256)
    with open(result.out_dir / STATS, "rb") as fh:  # the statistics continued, not restarted
        assert pickle.load(fh).obs_rms.count > 200  # ~130 per 128-step run
    assert list(np.load(result.out_dir / "eval_metrics.npz")["timesteps"]) == [128.0, 256.0]
    steps = export_best(cfg.log_dir, cfg.out_dir)
    assert steps in (128, 256)
    ctrl = load_sb3_controller(cfg.out_dir)
    assert ctrl.recurrent and ctrl.act(np.zeros(51, np.float32), {}).shape == (4,)


def test_recurrent_with_frame_stack_matches_the_wrappers(tmp_path):
    """The combination, on an untrained model with non-trivial statistics (built in the test)."""
    cfg = TrainConfig(**{**TINY, "algo": "recurrent_ppo", "frame_stack": 2})
    venv = make_vec_env(cfg, eval_env=True)
    model = RecurrentPPO(
        "MlpLstmPolicy",
        venv,
        n_steps=64,
        batch_size=64,
        seed=1,
        device="cpu",
        policy_kwargs={"net_arch": [16], "lstm_hidden_size": 8},
    )
    rng = np.random.default_rng(2)
    norm = unwrap_vec_normalize(venv)
    norm.obs_rms.mean = rng.uniform(-0.5, 0.5, 51)
    norm.obs_rms.var = rng.uniform(0.01, 0.5, 51)

    def make_ctrl() -> SB3Controller:
        return SB3Controller(
            model, norm.obs_rms.mean, norm.obs_rms.var, config={"train": cfg.to_dict()}
        )

    assert make_ctrl().frame_stack == 2 and make_ctrl().recurrent
    assert_reproduces_wrappers_and_resets(make_ctrl, model, venv)


def test_load_checks_the_stacked_input_shape(stack_run, tmp_path):
    _, result = stack_run
    folder = tmp_path / "m"
    shutil.copytree(result.out_dir, folder)
    path = folder / "config.json"
    data = json.loads(path.read_text())
    data["train"]["frame_stack"] = 2
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"model \[153\], env \[51\] x frame_stack 2 = \[102\]"):
        load_sb3_controller(folder)
    path.unlink()  # without its config a stacked model cannot be read as one frame
    with pytest.raises(ValueError, match=r"shape: model \[153\], env \[51\] \(a frame-stacked"):
        load_sb3_controller(folder)
    # The target env's layout is checked per frame: K = 4 gives 39-entry frames.
    with pytest.raises(ValueError, match="n_obs_bodies: model 6, env 4"):
        load_sb3_controller(result.out_dir, env_kwargs={"n_obs_bodies": 4})


def test_old_models_default_to_one_frame(tmp_path):
    """A config.json without ``train.frame_stack`` (models trained before it) loads as k = 1."""
    cfg = TrainConfig(scenario="gotoball_default", perception=None, norm_obs=False)
    venv = make_vec_env(cfg, eval_env=True)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, device="cpu", seed=0)
    folder = tmp_path / "old"
    folder.mkdir()
    model.save(folder / "model.zip")
    train_dict = cfg.to_dict()
    del train_dict["frame_stack"], train_dict["lstm_hidden_size"], train_dict["n_lstm_layers"]
    (folder / "config.json").write_text(
        json.dumps({"train": train_dict, "algo": "ppo", "observation": observation_signature()})
    )
    ctrl = load_sb3_controller(folder)
    assert ctrl.frame_stack == 1 and ctrl.shape == ctrl.input_shape == (51,)
    obs = np.random.default_rng(0).uniform(-1, 1, (4, 51)).astype(np.float32)
    ref = np.stack([model.predict(o, deterministic=True)[0] for o in obs])
    np.testing.assert_array_equal(np.stack([ctrl.act(o, {}) for o in obs]), np.clip(ref, -1, 1))
