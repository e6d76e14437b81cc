"""Every model folder committed under ``models/`` loads through the registry, drives an episode
in the evaluation runner without failing, and is refused by an env of another observation layout
(issue 13: "every committed model loads and runs an episode")."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

from agents.evaluation import EvalConfig, evaluate
from agents.rl.policy import load_sb3_controller

MODELS = Path(__file__).resolve().parents[2] / "models"
COMMITTED = sorted(p for p in MODELS.iterdir() if (p / "config.json").is_file())
HEADLINE = ("gotoball_ppo", "gotoball_sac")


def test_the_headline_models_and_three_seeds_per_algorithm_are_committed():
    names = {p.name for p in COMMITTED}
    assert set(HEADLINE) <= names
    for algo in ("ppo", "sac"):
        seeds = {n for n in names if n.startswith(f"gotoball_{algo}_gen_s")}
        assert len(seeds) >= 3, f"{algo}: seeds committed {sorted(seeds)}"


@pytest.mark.parametrize("model", COMMITTED, ids=lambda p: p.name)
def test_committed_model_is_small_and_names_its_files(model):
    size = sum(f.stat().st_size for f in model.rglob("*") if f.is_file())
    assert size < 5_000_000, f"{model.name}: {size / 1e6:.1f} MB"
    saved = json.loads((model / "config.json").read_text())
    assert saved["env_id"] == "soccer_env/GoToBall-v0"
    assert (model / "model.zip").is_file() and (model / "vecnormalize.pkl").is_file()


def test_every_committed_model_runs_an_episode_in_the_evaluation():
    labels = [f"sb3:{p}" for p in COMMITTED]
    result = evaluate(
        EvalConfig(
            controllers=tuple(labels), scenarios=("gotoball_default",), episodes=1,
            time_limit=4.0, records_path=None, progress=False,
        )
    )  # fmt: skip
    assert sorted(r["controller"] for r in result.records) == sorted(labels)
    for rec in result.records:
        assert rec["status"] == "ok", (rec["controller"], rec["error"])
        assert rec["steps"] > 0 and math.isfinite(rec["metrics"]["path_length"])
        assert rec["metrics"]["path_length"] > 0.05, f"{rec['controller']} did not move"


@pytest.mark.parametrize("model", COMMITTED, ids=lambda p: p.name)
def test_committed_model_is_refused_by_another_observation_layout(model):
    with pytest.raises(ValueError, match="n_obs_bodies"):
        load_sb3_controller(model, env_kwargs={"n_obs_bodies": 4})


@pytest.mark.parametrize("name", HEADLINE)
def test_the_headline_model_is_its_algorithms_selected_seed(name):
    saved = json.loads((MODELS / name / "config.json").read_text())
    seed = MODELS.parent / saved["selected"]["copy_of"]
    assert re.fullmatch(rf"{name}_(sb_)?gen_s\d", seed.name), seed.name  # a trained seed
    for f in ("model.zip", "vecnormalize.pkl"):
        assert (MODELS / name / f).read_bytes() == (seed / f).read_bytes()
