"""Search-memory observation features (issue 13): the view-cone map against a brute-force
oracle, the unseen-time clock, and a trained model whose controller rebuilds the features from
the raw observation exactly as the training wrapper did."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest
from stable_baselines3.common.vec_env import unwrap_vec_normalize

import agents
from agents.rl.config import TrainConfig
from agents.rl.envs import make_single_env, make_vec_env
from agents.rl.policy import load_sb3_controller
from agents.rl.search_memory import FIELDS, SIZE, SearchMemory, SearchMemoryWrapper
from agents.rl.train import train


def _obs(x: float, y: float, heading: float, visible: bool = False) -> np.ndarray:
    o = np.zeros(51, np.float32)
    o[0], o[1] = x / 7.0, y / 4.5
    o[2], o[3] = math.cos(heading), math.sin(heading)
    o[9] = float(visible)
    return o


def test_view_cone_map_matches_a_brute_force_oracle():
    mem = SearchMemory(fov=math.radians(90.0), max_range=5.0)
    poses = [(-2.0, 1.0, 0.3), (-2.0, 1.0, 2.0), (3.0, -2.0, -2.5)]
    for p in poses:
        feats = mem.update(_obs(*p))
    seen = np.zeros(len(mem._cells), bool)
    for x, y, h in poses:
        for i, (cx, cy) in enumerate(mem._cells):
            d = math.hypot(cx - x, cy - y)
            b = math.atan2(cy - y, cx - x) - h
            b = (b + math.pi) % (2 * math.pi) - math.pi
            seen[i] |= d <= 5.0 and abs(b) <= math.radians(45.0)
    np.testing.assert_array_equal(mem._seen, seen)
    # The sector shares, from the last pose, by the same brute force.
    x, y, h = poses[-1]
    share = np.zeros(8)
    for k in range(8):
        members = [
            i
            for i, (cx, cy) in enumerate(mem._cells)
            if round(
                ((math.atan2(cy - y, cx - x) - h + math.pi) % (2 * math.pi) - math.pi)
                / (math.pi / 4)
            )
            % 8
            == k
        ]
        share[k] = np.mean(~seen[members]) if members else 0.0
    np.testing.assert_allclose(feats[:8], share, atol=1e-6)
    assert feats.shape == (SIZE,) == (len(FIELDS),) and feats.dtype == np.float32
    assert np.all((feats >= 0) & (feats <= 1))


def test_unseen_clock_and_reset():
    mem = SearchMemory(dt=0.05)
    for _ in range(20):
        f = mem.update(_obs(0, 0, 0))
    assert f[8] == pytest.approx(20 * 0.05 / 40.0) and f[9] == 0.0
    f = mem.update(_obs(0, 0, 0, visible=True))
    assert f[8] == 0.0 and f[9] == 1.0
    f = mem.update(_obs(0, 0, 0))
    assert f[8] == pytest.approx(0.05 / 40.0) and f[9] == 1.0
    ahead = f[0]
    assert ahead < 0.1 and f[4] == 1.0  # looked ahead, never behind
    mem.reset()
    fresh = SearchMemory().update(_obs(0, 0, 0))
    np.testing.assert_array_equal(mem.update(_obs(0, 0, 0)), fresh)
    with pytest.raises(ValueError, match="max_range"):
        SearchMemory(max_range=0.0)


def test_wrapper_extends_the_space_and_config_refuses_multiagent():
    cfg = TrainConfig(scenario="rl_interceptor", search_memory=True, perception="default")
    env = make_single_env(cfg)
    assert isinstance(env, SearchMemoryWrapper) and env.observation_space.shape == (51 + SIZE,)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert env.memory._half_fov == pytest.approx(math.radians(45.0))  # the default camera
    with pytest.raises(ValueError, match="search_memory"):
        TrainConfig(search_memory=True, multiagent=True)


def test_trained_model_rebuilds_the_features_like_the_wrapper(tmp_path):
    cfg = TrainConfig(
        scenario="rl_interceptor", perception="default", time_limit=3.0, n_envs=2, n_steps=64,
        batch_size=64, n_epochs=1, net_arch=(16,), eval_freq=128, n_eval_episodes=1,
        checkpoint_freq=0, total_timesteps=256, progress_bar=False, search_memory=True,
        out_dir=str(tmp_path / "sm"), log_dir=str(tmp_path / "sm_log"),
    )  # fmt: skip
    out = train(cfg).out_dir
    saved = json.loads((out / "config.json").read_text())
    assert saved["train"]["search_memory"] is True
    ctrl = agents.make(f"sb3:{out}")
    assert ctrl.shape == (51 + SIZE,) and ctrl.search_memory is not None

    venv = make_vec_env(cfg, eval_env=True)
    norm = unwrap_vec_normalize(venv)
    with open(out / "vecnormalize.pkl", "rb") as fh:
        norm.obs_rms = pickle.load(fh).obs_rms
    obs = venv.reset()
    raws, acts = [], []
    for _ in range(40):
        act, _ = ctrl.model.predict(obs, deterministic=True)
        raws.append(norm.get_original_obs()[0, :51].copy())
        acts.append(act[0].copy())
        obs, _, done, _ = venv.step(act)
        if done[0]:
            break
    fresh = load_sb3_controller(out)
    fresh.reset(0, {})
    mine = np.stack([fresh.act(o, {}) for o in raws])
    np.testing.assert_array_equal(mine, np.stack(acts))


def test_search_bonus_pays_new_view_until_first_sight_and_only_in_training():
    cfg = TrainConfig(
        scenario="rl_interceptor", search_memory=True, search_bonus=2.0, perception="default"
    )
    env = make_single_env(cfg)
    assert isinstance(env, SearchMemoryWrapper) and env.bonus == 2.0
    plain = make_single_env(TrainConfig(scenario="rl_interceptor", search_memory=True))
    env.reset(seed=3)
    plain.reset(seed=3)
    total, turning = 0.0, np.array([0.0, 0.0, 1.0, 0.0], np.float32)  # turn on the spot
    for _ in range(200):
        was_searching = not env.memory.ever_seen
        seen_before = int(env.memory._seen.sum())
        _, reward, term, trunc, info = env.step(turning)
        _, base, *_ = plain.step(turning)
        new = (int(env.memory._seen.sum()) - seen_before) / len(env.memory._seen)
        extra = info["rewards"].get("search", 0.0)
        assert reward == pytest.approx(base + extra)  # same env seed: the rest is unchanged
        assert extra == pytest.approx(2.0 * new if was_searching else 0.0)
        total += extra
        if term or trunc:
            break
    assert 0.0 < total <= 2.0
    # the evaluation env (model selection) never gets the bonus
    assert make_single_env(cfg, eval_env=True).bonus == 0.0
    with pytest.raises(ValueError, match="search_bonus needs search_memory"):
        TrainConfig(search_bonus=1.0)
    with pytest.raises(ValueError, match="search_bonus"):
        TrainConfig(search_memory=True, search_bonus=-1.0)
