"""Training logic: PPO (default), SAC or RecurrentPPO (sb3-contrib, an LSTM policy) on a
soccer_env task, optionally on stacked observations (``frame_stack``), with evaluation,
checkpoints, TensorBoard logs, resumption, and a model folder that
:func:`agents.rl.policy.load_sb3_controller` loads.

Layout written by :func:`train`::

    out_dir/   model.zip, vecnormalize.pkl (if norm_obs), config.json, evaluations.npz,
               eval_metrics.npz                          <- what gets committed / loaded
    log_dir/   checkpoints/ckpt_<N>_steps.zip (+ vecnormalize, replay buffer), tb/ (TensorBoard),
               eval/evaluations.npz, eval/eval_metrics.npz, best/ (best eval model + stats)
"""

from __future__ import annotations

import json
import pickle
import re
import shutil
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import sb3_contrib
import stable_baselines3
import torch
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv, unwrap_vec_normalize

from agents.rl.callbacks import (
    METRICS_FILE,
    MetricsEvalCallback,
    SaveBestWithStats,
    StopAfterWallTime,
)
from agents.rl.config import TrainConfig
from agents.rl.curriculum import CurriculumCallback, curriculum_stages
from agents.rl.envs import make_vec_env, observation_signature

ALGORITHMS: dict[str, type[BaseAlgorithm]] = {
    "ppo": PPO,
    "sac": SAC,
    "recurrent_ppo": RecurrentPPO,
}
CONFIG_FILE = "config.json"
MODEL_FILE = "model.zip"
STATS_FILE = "vecnormalize.pkl"
_CKPT = re.compile(r"ckpt_(\d+)_steps\.zip$")


@dataclass(frozen=True)
class TrainResult:
    """What a :func:`train` call did."""

    out_dir: Path
    start_timesteps: int  # model.num_timesteps when this call started (> 0 when resumed)
    num_timesteps: int  # model.num_timesteps at the end
    wall_time: float  # s spent in model.learn
    steps_per_second: float  # env steps per wall second inside SB3 (this call)
    last_eval: dict[str, float]  # the last evaluation's metrics (empty if none ran)
    resumed_from: Path | None


def config_signature(cfg: TrainConfig) -> dict[str, Any]:
    return observation_signature(cfg.env_id, cfg.n_obs_bodies)


def _build_model(cfg: TrainConfig, venv: VecEnv, tb: Path) -> BaseAlgorithm:
    common: dict[str, Any] = dict(
        env=venv,
        learning_rate=cfg.learning_rate,
        gamma=cfg.gamma,
        batch_size=cfg.batch_size,
        policy_kwargs={"net_arch": list(cfg.net_arch)},
        tensorboard_log=str(tb),
        seed=cfg.seed,
        device="cpu",
        verbose=cfg.verbose,
    )
    ppo: dict[str, Any] = dict(
        n_steps=cfg.n_steps,
        n_epochs=cfg.n_epochs,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
    )
    if cfg.algo == "ppo":
        return PPO("MlpPolicy", **ppo, **common)
    if cfg.algo == "recurrent_ppo":
        # The LSTM reads the features (actor and critic each have one, sb3-contrib's default);
        # net_arch is the MLP after it.
        common["policy_kwargs"] = {
            **common["policy_kwargs"],
            "lstm_hidden_size": cfg.lstm_hidden_size,
            "n_lstm_layers": cfg.n_lstm_layers,
        }
        return RecurrentPPO("MlpLstmPolicy", **ppo, **common)
    return SAC(
        "MlpPolicy",
        buffer_size=cfg.buffer_size,
        learning_starts=cfg.learning_starts,
        train_freq=cfg.train_freq,
        gradient_steps=cfg.gradient_steps,
        tau=cfg.tau,
        **common,
    )


def last_checkpoint(log_dir: str | Path) -> tuple[Path, int] | None:
    """The newest ``ckpt_<N>_steps.zip`` under ``log_dir/checkpoints`` and its N, or None."""
    found = []
    for p in (Path(log_dir) / "checkpoints").glob("ckpt_*_steps.zip"):
        m = _CKPT.search(p.name)
        if m:
            found.append((int(m.group(1)), p))
    if not found:
        return None
    n, p = max(found)
    return p, n


def _restore_stats(venv: VecEnv, path: Path) -> None:
    norm = unwrap_vec_normalize(venv)  # below a VecFrameStack when frame_stack > 1
    if norm is not None and path.exists():
        with open(path, "rb") as fh:
            saved = pickle.load(fh)
        norm.obs_rms = saved.obs_rms
        norm.ret_rms = saved.ret_rms


def write_config(path: Path, cfg: TrainConfig, **extra: Any) -> None:
    """The model folder's ``config.json``: the TrainConfig, the observation signature, versions."""
    data = {
        "train": cfg.to_dict(),
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "observation": config_signature(cfg),
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "sb3_contrib": sb3_contrib.__version__,
            "torch": torch.__version__,
        },
        **extra,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, default=float) + "\n")


def refuse_curated(out_dir: Path) -> None:
    """Refuse to write into a curated model folder (its ``config.json`` has a ``selected`` entry:
    a headline model chosen on validation and committed as a copy of one seed)."""
    cfg_path = out_dir / CONFIG_FILE
    if not cfg_path.is_file():
        return
    try:
        selected = json.loads(cfg_path.read_text()).get("selected")
    except (json.JSONDecodeError, AttributeError):
        return
    if selected is not None:
        raise ValueError(
            f"out_dir {out_dir} holds a curated model ({cfg_path} has a 'selected' entry: a copy "
            f"of {selected.get('copy_of', '?') if isinstance(selected, dict) else selected}); "
            "training or exporting there would overwrite it: pass another --out-dir"
        )


def train(cfg: TrainConfig, extra_callbacks: list[BaseCallback] | None = None) -> TrainResult:
    """Train (or resume) an agent as configured and export it to ``cfg.out_dir``."""
    torch.set_num_threads(1)  # the machine is shared; one core per training process
    out, log = Path(cfg.out_dir), Path(cfg.log_dir)
    refuse_curated(out)
    for d in (out, log / "checkpoints", log / "eval", log / "tb"):
        d.mkdir(parents=True, exist_ok=True)
    write_config(log / CONFIG_FILE, cfg, status="training")

    venv = make_vec_env(cfg)
    eval_venv = make_vec_env(cfg, eval_env=True)
    resumed = last_checkpoint(log) if cfg.resume else None
    if resumed is not None:
        ckpt, n = resumed
        _restore_stats(venv, ckpt.with_name(f"ckpt_vecnormalize_{n}_steps.pkl"))
        model = ALGORITHMS[cfg.algo].load(
            ckpt, env=venv, device="cpu", tensorboard_log=str(log / "tb")
        )
        buf = ckpt.with_name(f"ckpt_replay_buffer_{n}_steps.pkl")
        if isinstance(model, OffPolicyAlgorithm) and buf.exists():  # SAC
            model.load_replay_buffer(buf)
        elif cfg.algo == "sac":
            warnings.warn(
                f"resuming SAC from {ckpt.name} without its replay buffer ({buf.name} not found; "
                "train with --checkpoint-replay-buffer and copy that file along): the run "
                "continues with an empty buffer, which is not the same as not stopping",
                stacklevel=2,
            )
    else:
        model = _build_model(cfg, venv, log / "tb")
    start = int(model.num_timesteps)

    per_call = venv.num_envs
    callbacks: list[BaseCallback] = [
        CheckpointCallback(
            save_freq=max(cfg.checkpoint_freq // per_call, 1) if cfg.checkpoint_freq else 10**12,
            save_path=str(log / "checkpoints"),
            name_prefix="ckpt",
            save_vecnormalize=True,
            save_replay_buffer=cfg.checkpoint_replay_buffer,
        )
    ]
    eval_cb = MetricsEvalCallback(
        eval_venv,
        eval_seed=cfg.eval_seed,
        resume=resumed is not None,
        n_eval_episodes=cfg.n_eval_episodes,
        eval_freq=max(cfg.eval_freq // per_call, 1) if cfg.eval_freq else 0,
        log_path=str(log / "eval"),
        best_model_save_path=None,
        deterministic=True,
        callback_on_new_best=SaveBestWithStats(log / "best"),
        warn=False,
        verbose=cfg.verbose,
    )
    callbacks.append(eval_cb)
    if cfg.curriculum is not None:
        callbacks.append(CurriculumCallback(curriculum_stages(cfg), cfg.total_timesteps))
    if cfg.time_budget > 0:
        callbacks.append(StopAfterWallTime(cfg.time_budget))
    callbacks += extra_callbacks or []

    remaining = cfg.total_timesteps - start
    t0 = time.perf_counter()
    if remaining > 0:
        model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=resumed is None,
            tb_log_name=cfg.algo,
            progress_bar=cfg.progress_bar,
        )
    wall = time.perf_counter() - t0
    done = int(model.num_timesteps)
    # Final checkpoint: a later --resume with a larger budget continues from here.
    model.save(log / "checkpoints" / f"ckpt_{done}_steps.zip")
    norm = unwrap_vec_normalize(venv)
    if norm is not None:
        norm.save(str(log / "checkpoints" / f"ckpt_vecnormalize_{done}_steps.pkl"))
    if cfg.checkpoint_replay_buffer and isinstance(model, OffPolicyAlgorithm):  # SAC
        model.save_replay_buffer(log / "checkpoints" / f"ckpt_replay_buffer_{done}_steps.pkl")

    last_eval = {k: float(v[-1]) for k, v in eval_cb.metric_log.items() if v}
    rate = (done - start) / wall if wall > 0 else 0.0
    _export(cfg, model, venv, out, log)
    write_config(
        out / CONFIG_FILE,
        cfg,
        status="done",
        num_timesteps=done,
        run={"wall_time_s": round(wall, 1), "steps_per_s": round(rate, 1), "resumed_at": start},
        last_eval=last_eval,
    )
    shutil.copy(out / CONFIG_FILE, log / CONFIG_FILE)
    venv.close()
    eval_venv.close()
    return TrainResult(out, start, done, wall, rate, last_eval, resumed[0] if resumed else None)


def _export(cfg: TrainConfig, model: BaseAlgorithm, venv: VecEnv, out: Path, log: Path) -> None:
    """Write the final model (and its one-frame observation statistics) and the eval logs to
    ``out``."""
    model.save(out / MODEL_FILE)
    norm = unwrap_vec_normalize(venv)
    if norm is not None:
        norm.save(str(out / STATS_FILE))
    else:
        (out / STATS_FILE).unlink(missing_ok=True)
    for name in ("evaluations.npz", METRICS_FILE):
        if (log / "eval" / name).exists():
            shutil.copy(log / "eval" / name, out / name)


def export_best(log_dir: str | Path, out_dir: str | Path) -> int:
    """Replace ``out_dir``'s model and stats by the best evaluation's (saved together by
    :class:`SaveBestWithStats`); returns that model's timesteps."""
    best, out = Path(log_dir) / "best", Path(out_dir)
    refuse_curated(out)
    if not (best / MODEL_FILE).exists():
        raise FileNotFoundError(f"no best model under {best}")
    shutil.copy(best / MODEL_FILE, out / MODEL_FILE)
    if (best / STATS_FILE).exists():
        shutil.copy(best / STATS_FILE, out / STATS_FILE)
    steps = int((best / "timesteps.txt").read_text())
    cfg_path = out / CONFIG_FILE
    data = json.loads(cfg_path.read_text())
    data["exported"] = {"from": "best", "num_timesteps": steps}
    cfg_path.write_text(json.dumps(data, indent=2) + "\n")
    return steps


def summarise(result: TrainResult) -> str:
    ev = result.last_eval
    parts = [
        f"timesteps {result.start_timesteps} -> {result.num_timesteps}",
        f"wall {result.wall_time:.1f} s",
        f"{result.steps_per_second:.0f} env steps/s",
    ]
    if ev:
        parts.append(
            f"eval return {ev.get('mean_return', np.nan):.2f}, success {ev['success_rate']:.2f}, "
            f"collisions {ev['collisions']:.2f}, time-to-ball {ev['time_to_ball']:.2f} s"
        )
    return "; ".join(parts)
