"""Model loading refuses what it cannot trust to fit: another env id, a corrupt config.json or
statistics file, a model zip that does not unpickle; and every such error names the file."""

from __future__ import annotations

import json
import pickle
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3 import PPO

import agents
from agents.rl.config import TrainConfig
from agents.rl.envs import make_single_env
from agents.rl.policy import load_sb3_controller
from agents.rl.train import write_config

GOTOBALL, MATCH = "soccer_env/GoToBall-v0", "soccer_env/Match-v0"


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """An untrained PPO with its config.json (the GoToBall env; building it is instant)."""
    folder = tmp_path_factory.mktemp("model")
    cfg = TrainConfig(scenario="gotoball_default", perception=None, norm_obs=False)
    model = PPO(
        "MlpPolicy",
        make_single_env(cfg),
        n_steps=64,
        batch_size=64,
        device="cpu",
        seed=0,
        policy_kwargs={"net_arch": [8]},
    )
    model.save(folder / "model.zip")
    write_config(folder / "config.json", cfg)
    return folder


def _copy(saved: Path, dest: Path) -> Path:
    dest.mkdir()
    for f in saved.iterdir():
        (dest / f.name).write_bytes(f.read_bytes())
    return dest


def test_model_for_another_env_id_is_refused_naming_both(saved):
    assert json.loads((saved / "config.json").read_text())["env_id"] == GOTOBALL
    with pytest.raises(ValueError) as err:
        load_sb3_controller(saved, env_id=MATCH)
    message = str(err.value)
    assert GOTOBALL in message and MATCH in message and str(saved / "config.json") in message
    with pytest.raises(ValueError, match="Match-v0"):  # through the registry too
        agents.make(f"sb3:{saved}", env_id=MATCH)
    # The matching id (or none given) loads.
    assert load_sb3_controller(saved, env_id=GOTOBALL).act(np.zeros(51, np.float32), {}).shape == (
        4,
    )


@pytest.mark.parametrize("text", ["{not json", "[1, 2]", '{"train": 3}', '{"env_id": 7}'])
def test_corrupt_config_names_the_file(saved, tmp_path, text):
    folder = _copy(saved, tmp_path / "m")
    (folder / "config.json").write_text(text)
    with pytest.raises(ValueError, match="^" + re.escape(f"{folder / 'config.json'}: ")):
        load_sb3_controller(folder)


def test_bad_frame_stack_names_the_file(saved, tmp_path):
    folder = _copy(saved, tmp_path / "m")
    data = json.loads((folder / "config.json").read_text())
    data["train"]["frame_stack"] = 0
    (folder / "config.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match=re.escape(f"{folder / 'config.json'}: train.frame_stack")):
        load_sb3_controller(folder)


@pytest.mark.parametrize("payload", [b"garbage", pickle.dumps({"not": "a VecNormalize"})])
def test_corrupt_statistics_name_the_file(saved, tmp_path, payload):
    folder = _copy(saved, tmp_path / "m")
    (folder / "vecnormalize.pkl").write_bytes(payload)
    with pytest.raises(
        ValueError, match="^" + re.escape(f"{folder / 'vecnormalize.pkl'}: not a readable")
    ):
        load_sb3_controller(folder)


def test_zip_that_does_not_unpickle_names_the_file(saved, tmp_path):
    folder = _copy(saved, tmp_path / "m")
    with zipfile.ZipFile(saved / "model.zip") as src:
        entries = {n: src.read(n) for n in src.namelist()}
    entries["policy.pth"] = b"not a torch file"
    with zipfile.ZipFile(folder / "model.zip", "w") as dst:
        for name, data in entries.items():
            dst.writestr(name, data)
    with pytest.raises(
        ValueError, match="^" + re.escape(f"{folder / 'model.zip'}: cannot load as a PPO")
    ):
        load_sb3_controller(folder)
