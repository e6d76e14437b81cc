"""Loading trained models: clear errors at load time for a missing path, a file that is not a
model, and a model trained on another observation layout."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from stable_baselines3 import PPO

import agents
from agents.rl.config import TrainConfig
from agents.rl.envs import make_single_env, observation_signature, signature_mismatch
from agents.rl.policy import load_sb3_controller
from agents.rl.train import write_config


def _save_untrained(folder, n_obs_bodies: int = 6, config: bool = True):
    """An untrained PPO on an env with ``n_obs_bodies`` (building it is instant)."""
    cfg = TrainConfig(
        scenario="gotoball_default", perception=None, n_obs_bodies=n_obs_bodies, norm_obs=False
    )
    env = make_single_env(cfg)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=64,
        device="cpu",
        seed=0,
        policy_kwargs={"net_arch": [8]},
    )
    folder.mkdir(parents=True, exist_ok=True)
    model.save(folder / "model.zip")
    if config:
        write_config(folder / "config.json", cfg)
    return cfg


def test_missing_path_and_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_sb3_controller(tmp_path / "nope")
    with pytest.raises(FileNotFoundError, match=r"has no model\.zip"):
        load_sb3_controller(tmp_path)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        agents.make(f"sb3:{tmp_path / 'nope'}")


def test_not_a_model(tmp_path):
    bad = tmp_path / "model.zip"
    bad.write_text("hello")
    with pytest.raises(ValueError, match="not a Stable-Baselines3 model"):
        load_sb3_controller(bad)
    import zipfile

    with zipfile.ZipFile(tmp_path / "other.zip", "w") as zf:
        zf.writestr("readme.txt", "not a model")
    with pytest.raises(ValueError, match="no 'data' entry"):
        load_sb3_controller(tmp_path / "other.zip")


def test_other_observation_layout_fails_at_load_naming_it(tmp_path):
    _save_untrained(tmp_path / "k4", n_obs_bodies=4)
    with pytest.raises(ValueError, match="n_obs_bodies: model 4, env 6") as err:
        load_sb3_controller(tmp_path / "k4")
    assert "shape: model [39], env [51]" in str(err.value)
    # ... and loads when the target env has the same layout.
    ctrl = load_sb3_controller(tmp_path / "k4", env_kwargs={"n_obs_bodies": 4})
    assert ctrl.act(np.zeros(39, np.float32), {}).shape == (4,)
    with pytest.raises(ValueError, match=r"observation shape \(51,\) does not match"):
        ctrl.act(np.zeros(51, np.float32), {})


def test_changed_env_layout_version_or_scale_is_named(tmp_path):
    _save_untrained(tmp_path / "m")
    path = tmp_path / "m" / "config.json"
    data = json.loads(path.read_text())
    data["observation"]["env_version"] = "soccer_env observation v9"
    data["observation"]["scales"]["range"] = 10.0
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="env_version: model 'soccer_env observation v9'") as err:
        load_sb3_controller(tmp_path / "m")
    assert "scales" in str(err.value)


def test_model_without_config_still_checked_by_shape(tmp_path):
    _save_untrained(tmp_path / "raw", n_obs_bodies=2, config=False)
    with pytest.raises(ValueError, match=r"shape: model \[27\], env \[51\]"):
        load_sb3_controller(tmp_path / "raw")
    shutil.rmtree(tmp_path / "raw")
    _save_untrained(tmp_path / "raw", config=False)
    assert load_sb3_controller(tmp_path / "raw").shape == (51,)


def test_signature_reflects_the_env_layout():
    a, b = observation_signature(), observation_signature(n_obs_bodies=3)
    assert a["shape"] == [51] and len(a["fields"]) == 51 and b["shape"] == [33]
    assert a["fields"][11:17] == [
        f"body0_{n}" for n in ("dx", "dy", "radius", "dvx", "dvy", "mask")
    ]
    assert a["fields"][-4:] == ["target_dx", "target_dy", "team", "time_left"]
    assert signature_mismatch(a, observation_signature()) == []
    longer = observation_signature(field={"length": 20.0})
    assert any(d.startswith("scales") for d in signature_mismatch(a, longer))
