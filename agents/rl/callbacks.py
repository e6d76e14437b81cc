"""Training callbacks: evaluation with the comparison's metrics, saving the best model with its
normalisation statistics."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.vec_env import VecEnv

METRICS_FILE = "eval_metrics.npz"


class MetricsEvalCallback(EvalCallback):
    """SB3's EvalCallback, plus the comparison's metrics per evaluation.

    Before each evaluation the eval env is reseeded, so every evaluation runs the same episodes
    (a learning curve of paired episodes). From each episode's ``info["episode_metrics"]`` it
    logs ``eval/collisions`` (mean per episode), ``eval/time_to_ball`` (median over successful
    episodes) and ``eval/success_rate``, and writes them to ``eval_metrics.npz`` beside SB3's
    ``evaluations.npz`` (timesteps vs returns). With ``resume=True`` the earlier evaluations in
    both files are kept and appended to.
    """

    def __init__(self, eval_env: VecEnv, *, eval_seed: int, resume: bool = False, **kw: Any):
        super().__init__(eval_env, **kw)
        self.eval_seed = eval_seed
        self.resume = resume
        self._episode_metrics: list[dict[str, Any]] = []
        self.metric_log: dict[str, list[float]] = {
            "timesteps": [],
            "collisions": [],
            "time_to_ball": [],
            "success_rate": [],
            "mean_return": [],
            "wall_time": [],  # s of training wall time at the evaluation, summed over resumes
        }
        self._wall0 = time.perf_counter()
        self._wall_offset = 0.0

    def _init_callback(self) -> None:
        super()._init_callback()
        self._wall0 = time.perf_counter()  # learn() starts now
        if not (self.resume and self.log_path):
            return
        path = Path(self.log_path).with_suffix(".npz")  # np.savez appends the suffix
        if path.exists():  # keep the curve of the interrupted run
            with np.load(path) as old:
                self.evaluations_timesteps = list(old["timesteps"])
                self.evaluations_results = [list(r) for r in old["results"]]
                self.evaluations_length = [list(r) for r in old["ep_lengths"]]
                if "successes" in old:
                    self.evaluations_successes = [list(r) for r in old["successes"]]
        mpath = path.with_name(METRICS_FILE)
        if mpath.exists():
            with np.load(mpath) as old:
                n = len(old["timesteps"])
                # Logs written before wall_time existed have NaN there.
                self.metric_log = {
                    k: [float(v) for v in old[k]] if k in old else [math.nan] * n
                    for k in self.metric_log
                }
            walls = [w for w in self.metric_log["wall_time"] if math.isfinite(w)]
            self._wall_offset = walls[-1] if walls else 0.0

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        if locals_["done"]:
            em = locals_["info"].get("episode_metrics")
            if em is not None:
                self._episode_metrics.append(em)

    def _on_step(self) -> bool:
        due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if due:
            self._episode_metrics = []
            self.eval_env.seed(self.eval_seed)  # the same episodes at every evaluation
        keep_going = super()._on_step()
        if due and self._episode_metrics:
            ems = self._episode_metrics
            coll = float(np.mean([m["collisions"] for m in ems]))
            ttb = [m["time_to_ball"] for m in ems if m.get("time_to_ball") is not None]
            ttb_med = float(np.median(ttb)) if ttb else math.nan
            succ = float(np.mean([bool(m["success"]) for m in ems]))
            for key, value in (
                ("timesteps", float(self.num_timesteps)),
                ("collisions", coll),
                ("time_to_ball", ttb_med),
                ("success_rate", succ),
                ("mean_return", float(self.last_mean_reward)),
                ("wall_time", self._wall_offset + time.perf_counter() - self._wall0),
            ):
                self.metric_log[key].append(value)
            self.logger.record("eval/collisions", coll)
            self.logger.record("eval/time_to_ball", ttb_med)
            if self.log_path is not None:
                arrays: dict[str, Any] = {k: np.asarray(v) for k, v in self.metric_log.items()}
                np.savez(Path(self.log_path).with_name(METRICS_FILE), **arrays)
        return keep_going


class StopAfterWallTime(BaseCallback):
    """Stops training once ``budget`` seconds of wall time have passed (a budgeted run)."""

    def __init__(self, budget: float) -> None:
        super().__init__()
        self.budget = budget
        self.stopped_early = False

    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()

    def _on_step(self) -> bool:
        if time.perf_counter() - self._t0 > self.budget:
            self.stopped_early = True
            return False
        return True


class SaveBestWithStats(BaseCallback):
    """On a new best evaluation (as ``callback_on_new_best``): save the model and the current
    observation statistics together, so the best model can be exported consistently."""

    def __init__(self, path: str | Path) -> None:
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        self.path.mkdir(parents=True, exist_ok=True)
        self.model.save(self.path / "model.zip")
        venv = self.model.get_vec_normalize_env()
        if venv is not None:
            venv.save(str(self.path / "vecnormalize.pkl"))
        (self.path / "timesteps.txt").write_text(str(self.model.num_timesteps))
        return True
