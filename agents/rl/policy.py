"""Trained SB3 models behind the :class:`~agents.base.Controller` interface.

``load_sb3_controller(path)`` takes a model folder written by :func:`agents.rl.train.train`
(``model.zip``, ``vecnormalize.pkl``, ``config.json``) or a ``model.zip`` path, and returns a
controller that normalises observations with the saved statistics and acts deterministically.

Everything that can be checked is checked at load time, with an error naming the problem: a
missing path, a file that is not an SB3 model, and a model trained on another observation layout
(the signature saved in ``config.json`` against the current env's, see
:func:`agents.rl.envs.observation_signature`) - rather than a shape crash mid-episode.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Controller
from agents.rl.envs import observation_signature, signature_mismatch

MODEL_FILE, STATS_FILE, CONFIG_FILE = "model.zip", "vecnormalize.pkl", "config.json"


class SB3Controller(Controller):
    """A trained policy: observation -> (normalised) -> deterministic action.

    :param model: a loaded SB3 algorithm (PPO or SAC).
    :param obs_mean, obs_var: running observation statistics (None: no normalisation).
    :param clip_obs: normalised observations are clipped to +-clip_obs (as in training).
    :param epsilon: added to the variance (as SB3's VecNormalize).
    :param config: the saved ``config.json`` content (for provenance), or {}.
    """

    name = "sb3"

    def __init__(
        self,
        model: Any,
        obs_mean: np.ndarray | None = None,
        obs_var: np.ndarray | None = None,
        clip_obs: float = 10.0,
        epsilon: float = 1e-8,
        config: dict[str, Any] | None = None,
        deterministic: bool = True,
    ) -> None:
        self.model = model
        self.shape = tuple(model.observation_space.shape)
        self.config = dict(config or {})
        self.deterministic = deterministic
        self._mean = None if obs_mean is None else np.asarray(obs_mean, dtype=np.float64)
        self._std = None if obs_var is None else np.sqrt(np.asarray(obs_var) + epsilon)
        self._clip = float(clip_obs)

    def normalise(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float64)
        if self._mean is not None:
            obs = np.clip((obs - self._mean) / self._std, -self._clip, self._clip)
        return obs.astype(np.float32)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        obs = np.asarray(observation)
        if obs.shape != self.shape:
            k = self.config.get("observation", {}).get("n_obs_bodies")
            raise ValueError(
                f"observation shape {obs.shape} does not match the model's {self.shape} "
                f"(trained with n_obs_bodies={k})"
            )
        action, _ = self.model.predict(self.normalise(obs), deterministic=self.deterministic)
        return np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)


def _resolve(path: str | Path) -> tuple[Path, Path]:
    """(model zip, folder holding its companions)."""
    p = Path(path)
    if p.is_dir():
        zip_path = p / MODEL_FILE
        if not zip_path.exists():
            raise FileNotFoundError(f"sb3 model folder {p} has no {MODEL_FILE}")
        return zip_path, p
    if not p.exists() and p.with_suffix(".zip").exists():
        p = p.with_suffix(".zip")
    if not p.exists():
        raise FileNotFoundError(f"sb3 model path {str(path)!r} does not exist")
    return p, p.parent


def _algo_of(zip_path: Path, config: dict[str, Any]) -> type:
    from stable_baselines3 import PPO, SAC

    table = {"ppo": PPO, "sac": SAC}
    if config.get("algo") in table:
        return table[config["algo"]]
    with zipfile.ZipFile(zip_path) as zf:
        data = zf.read("data").decode("utf-8", "replace")
    if "stable_baselines3.sac." in data:
        return SAC
    if "ActorCriticPolicy" in data:  # PPO's (and A2C's, which PPO.load reads) policy class
        return PPO
    raise ValueError(f"{zip_path}: cannot tell the algorithm (supported: {sorted(table)})")


def load_sb3_controller(
    path: str | Path,
    *,
    expected: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    deterministic: bool = True,
) -> SB3Controller:
    """Load a trained model as a controller.

    :param path: a model folder (``model.zip`` + optional ``vecnormalize.pkl`` and
        ``config.json``) or a ``.zip`` file (companions looked up beside it).
    :param expected: the observation signature of the env it will drive; by default the current
        env's for the model's env id with ``env_kwargs`` (default: the env defaults, K = 6).
    :param env_kwargs: ``n_obs_bodies`` (and other env config keywords) of the target env, used
        when ``expected`` is not given.
    :raises FileNotFoundError: the path (or the folder's ``model.zip``) does not exist.
    :raises ValueError: not an SB3 model, or trained on another observation layout (the message
        names each differing field of the signature).
    """
    zip_path, folder = _resolve(path)
    if not zipfile.is_zipfile(zip_path):
        raise ValueError(f"{zip_path} is not a Stable-Baselines3 model (not a zip archive)")
    with zipfile.ZipFile(zip_path) as zf:
        if "data" not in zf.namelist():
            raise ValueError(f"{zip_path} is not a Stable-Baselines3 model (no 'data' entry)")
    config: dict[str, Any] = {}
    if (folder / CONFIG_FILE).exists():
        config = json.loads((folder / CONFIG_FILE).read_text())

    env_id = config.get("env_id", "soccer_env/GoToBall-v0")
    if expected is None:
        expected = observation_signature(env_id, **dict(env_kwargs or {}))
    saved = config.get("observation")
    if saved is not None:
        diffs = signature_mismatch(saved, expected)
        if diffs:
            raise ValueError(
                f"{zip_path}: trained on another observation layout than the target env: "
                + "; ".join(diffs)
            )

    import torch

    # Single-sample inference on a small MLP: extra intra-op threads only add overhead and
    # oversubscribe parallel evaluation workers.
    torch.set_num_threads(1)
    algo = _algo_of(zip_path, config)
    custom = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
    model = algo.load(zip_path, device="cpu", custom_objects=custom)
    shape = tuple(model.observation_space.shape)
    if list(shape) != list(expected["shape"]):  # no config, or a config that does not match
        raise ValueError(
            f"{zip_path}: trained on another observation layout than the target env: "
            f"shape: model {list(shape)}, env {expected['shape']}"
        )

    mean = var = None
    clip, eps = 10.0, 1e-8
    stats = folder / STATS_FILE
    if stats.exists():
        with open(stats, "rb") as fh:
            vn = pickle.load(fh)
        if getattr(vn, "norm_obs", True):
            mean, var = vn.obs_rms.mean, vn.obs_rms.var
            clip, eps = float(vn.clip_obs), float(vn.epsilon)
            if tuple(np.shape(mean)) != shape:
                raise ValueError(
                    f"{stats}: statistics of shape {np.shape(mean)} for a model of shape {shape}"
                )
    elif config.get("train", {}).get("norm_obs"):
        raise FileNotFoundError(f"{folder} has no {STATS_FILE} but the model was trained with it")
    ctrl = SB3Controller(model, mean, var, clip, eps, config, deterministic)
    ctrl.name = f"sb3:{path}"
    return ctrl
