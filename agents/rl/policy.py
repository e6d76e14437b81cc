"""Trained SB3 models behind the :class:`~agents.base.Controller` interface.

``load_sb3_controller(path)`` takes a model folder written by :func:`agents.rl.train.train`
(``model.zip``, ``vecnormalize.pkl``, ``config.json``) or a ``model.zip`` path, and returns a
controller that normalises observations with the saved statistics and acts deterministically.
Models with memory are run as in training: a frame-stacked model (``train.frame_stack = k`` in
``config.json``) gets the last k observations, built as SB3's ``VecFrameStack`` does in
training (normalised frames stacked; for SAC raw frames stacked, then normalised, see
:func:`agents.rl.envs.stacks_raw_frames`); a RecurrentPPO model (sb3-contrib) keeps its LSTM
state across ``act`` calls. :meth:`SB3Controller.reset` clears both memories, so call it at
every episode start.

Everything that can be checked is checked at load time, with an error naming the problem: a
missing path, a file that is not an SB3 model, and a model trained on another observation layout
(the signature saved in ``config.json`` against the current env's, see
:func:`agents.rl.envs.observation_signature`) or for another env id - rather than a shape crash
mid-episode. Every load error names the file it is about.

Load only models you trust: ``model.zip`` and ``vecnormalize.pkl`` are pickles, and loading one
runs the code it holds.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agents.base import Controller
from agents.rl.envs import observation_signature, signature_mismatch, stacks_raw_frames
from agents.rl.search_memory import SIZE as SEARCH_SIZE
from agents.rl.search_memory import SearchMemory

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

MODEL_FILE, STATS_FILE, CONFIG_FILE = "model.zip", "vecnormalize.pkl", "config.json"


class SB3Controller(Controller):
    """A trained policy: observation -> (normalised) -> (stacked) -> deterministic action.

    :param model: a loaded SB3 algorithm (PPO, SAC or sb3-contrib's RecurrentPPO).
    :param obs_mean, obs_var: running observation statistics (None: no normalisation), of one
        frame, or of the whole stack with ``stack_raw``.
    :param clip_obs: normalised observations are clipped to +-clip_obs (as in training).
    :param epsilon: added to the variance (as SB3's VecNormalize).
    :param config: the saved ``config.json`` content (for provenance), or {}.
    :param frame_stack: frames the model's input stacks (None: ``config["train"]["frame_stack"]``,
        1 when absent, as for models trained before frame stacking existed).
    :param stack_raw: stack raw frames, then normalise the stack (VecFrameStack below
        VecNormalize, as for SAC) instead of stacking normalised frames (None: from the
        config's algorithm, :func:`~agents.rl.envs.stacks_raw_frames`).

    ``shape`` is one observation's (what :meth:`act` takes); the model's input is
    ``frame_stack`` times as long. Memory (the frame stack, the LSTM state) lives from one
    :meth:`reset` to the next.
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
        frame_stack: int | None = None,
        stack_raw: bool | None = None,
    ) -> None:
        self.model = model
        self.config = dict(config or {})
        self.deterministic = deterministic
        if frame_stack is None:
            frame_stack = frame_stack_of(self.config)
        self.input_shape = tuple(model.observation_space.shape)
        if len(self.input_shape) != 1 or self.input_shape[0] % frame_stack:
            raise ValueError(
                f"model input shape {list(self.input_shape)} is not frame_stack={frame_stack} "
                "flat frames"
            )
        self.frame_stack = int(frame_stack)
        self.shape = (self.input_shape[0] // self.frame_stack,)
        if stack_raw is None:
            algo = self.config.get("train", {}).get("algo", self.config.get("algo", ""))
            stack_raw = stacks_raw_frames(algo)
        self.stack_raw = bool(stack_raw) and self.frame_stack > 1
        #: RecurrentPPO's policy carries an LSTM state between steps
        self.recurrent = hasattr(model.policy, "lstm_hidden_state_shape")
        self._mean = None if obs_mean is None else np.asarray(obs_mean, dtype=np.float64)
        self._std = None if obs_var is None else np.sqrt(np.asarray(obs_var) + epsilon)
        self._clip = float(clip_obs)
        #: search-memory features appended to the env's observation (``train.search_memory``)
        self.search_memory = search_memory_of(self.config)
        self._clear_memory()

    def _clear_memory(self) -> None:
        # VecFrameStack at an episode start: all slots zero (the newest is then filled in).
        dtype = self.model.observation_space.dtype or np.float32
        self._stack = np.zeros(self.input_shape, dtype=dtype)
        self._lstm_state: tuple[np.ndarray, ...] | None = None  # None: zeros (sb3-contrib)
        self._episode_start = True
        if self.search_memory is not None:
            self.search_memory.reset()

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """Start an episode: forget the stacked frames and the LSTM state."""
        self._clear_memory()

    def normalise(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float64)
        if self._mean is not None:
            assert self._std is not None  # obs_var is given with obs_mean
            obs = np.clip((obs - self._mean) / self._std, -self._clip, self._clip)
        return obs.astype(np.float32)

    def _push(self, frame: np.ndarray) -> np.ndarray:
        """VecFrameStack's update: shift out the oldest frame, the newest goes last."""
        n = self.shape[0]
        self._stack[:-n] = self._stack[n:].copy()
        self._stack[-n:] = frame
        return self._stack.copy()

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        obs = np.asarray(observation)
        if self.search_memory is not None and obs.shape == (self.shape[0] - SEARCH_SIZE,):
            obs = np.concatenate([obs, self.search_memory.update(obs)]).astype(obs.dtype)
        if obs.shape != self.shape:
            k = self.config.get("observation", {}).get("n_obs_bodies")
            raise ValueError(
                f"observation shape {obs.shape} does not match the model's {self.shape} "
                f"(trained with n_obs_bodies={k})"
            )
        if self.stack_raw:
            x = self.normalise(self._push(obs))
        else:
            x = self.normalise(obs)
            if self.frame_stack > 1:
                x = self._push(x)
        if self.recurrent:
            action, self._lstm_state = self.model.predict(
                x,
                state=self._lstm_state,
                episode_start=np.array([self._episode_start]),
                deterministic=self.deterministic,
            )
        else:
            action, _ = self.model.predict(x, deterministic=self.deterministic)
        self._episode_start = False
        return np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1.0, 1.0)


def search_memory_of(config: dict[str, Any]) -> SearchMemory | None:
    """The :class:`~agents.rl.search_memory.SearchMemory` a saved model was trained with (its
    ``train.search_memory``, perception preset and K), or None."""
    train = config.get("train", {})
    if not train.get("search_memory", False):
        return None
    return SearchMemory.for_training(train.get("perception"), int(train.get("n_obs_bodies", 6)))


def frame_stack_of(config: dict[str, Any], source: str | Path = CONFIG_FILE) -> int:
    """The frames a saved model stacks (``config.json``'s ``train.frame_stack``; default 1)."""
    k = config.get("train", {}).get("frame_stack", 1)
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ValueError(f"{source}: train.frame_stack must be an int >= 1, got {k!r}")
    return k


def _read_config(path: Path) -> dict[str, Any]:
    """``config.json`` as a dict ({} when absent); ``ValueError`` naming the file otherwise."""
    if not path.exists():
        return {}
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: not a valid JSON model config: {exc}") from None
    if not isinstance(config, dict):
        raise ValueError(
            f"{path}: a model config must be a JSON object, got {type(config).__name__}"
        )
    for key in ("train", "observation"):
        if not isinstance(config.get(key, {}), dict):
            raise ValueError(f"{path}: {key!r} must be a JSON object, got {config[key]!r}")
    if not isinstance(config.get("env_id", ""), str):
        raise ValueError(f"{path}: 'env_id' must be a string, got {config['env_id']!r}")
    return config


def _load_stats(stats: Path) -> Any:
    """The saved VecNormalize (a pickle: load only files you trust)."""
    try:
        with open(stats, "rb") as fh:
            vn = pickle.load(fh)
        norm = getattr(vn, "norm_obs", True)
        if norm:
            vn.obs_rms.mean, vn.obs_rms.var, float(vn.clip_obs), float(vn.epsilon)
    except Exception as exc:  # unpickling runs arbitrary code: any failure is a bad file
        raise ValueError(
            f"{stats}: not a readable VecNormalize file ({type(exc).__name__}: {exc})"
        ) from None
    return vn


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


def _recurrent_ppo() -> type[BaseAlgorithm]:
    try:
        from sb3_contrib import RecurrentPPO
    except ImportError as exc:  # an optional dependency (the ``rl`` extra)
        raise ImportError("recurrent_ppo models need sb3-contrib (the 'rl' extra)") from exc
    return RecurrentPPO


def _algo_of(zip_path: Path, config: dict[str, Any]) -> type[BaseAlgorithm]:
    from stable_baselines3 import PPO, SAC

    table: dict[str, Callable[[], type[BaseAlgorithm]]] = {
        "ppo": lambda: PPO,
        "sac": lambda: SAC,
        "recurrent_ppo": _recurrent_ppo,
    }
    if config.get("algo") in table:
        return table[config["algo"]]()
    with zipfile.ZipFile(zip_path) as zf:
        data = zf.read("data").decode("utf-8", "replace")
    if "stable_baselines3.sac." in data:
        return SAC
    if "sb3_contrib.common.recurrent." in data:  # before PPO: RecurrentActorCriticPolicy
        return _recurrent_ppo()
    if "ActorCriticPolicy" in data:  # PPO's (and A2C's, which PPO.load reads) policy class
        return PPO
    raise ValueError(f"{zip_path}: cannot tell the algorithm (supported: {sorted(table)})")


def load_sb3_controller(
    path: str | Path,
    *,
    expected: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    deterministic: bool = True,
    env_id: str | None = None,
) -> SB3Controller:
    """Load a trained model as a controller.

    :param path: a model folder (``model.zip`` + optional ``vecnormalize.pkl`` and
        ``config.json``) or a ``.zip`` file (companions looked up beside it).
    :param expected: the observation signature of the env it will drive; by default the current
        env's for the model's env id with ``env_kwargs`` (default: the env defaults, K = 6).
    :param env_kwargs: ``n_obs_bodies`` (and other env config keywords) of the target env, used
        when ``expected`` is not given.
    :param env_id: the env the model will drive (None: the one its ``config.json`` names); a
        model whose config names another env id is refused.
    :raises FileNotFoundError: the path (or the folder's ``model.zip``) does not exist.
    :raises ValueError: not an SB3 model, a corrupt ``config.json`` or ``vecnormalize.pkl``, a
        model for another env id, or trained on another observation layout (the message
        names each differing field of the signature), or a model input that is not
        ``train.frame_stack`` frames of the target env's observation. Each names the file.

    Load only models you trust: the zip and ``vecnormalize.pkl`` are pickles.
    """
    zip_path, folder = _resolve(path)
    if not zipfile.is_zipfile(zip_path):
        raise ValueError(f"{zip_path} is not a Stable-Baselines3 model (not a zip archive)")
    with zipfile.ZipFile(zip_path) as zf:
        if "data" not in zf.namelist():
            raise ValueError(f"{zip_path} is not a Stable-Baselines3 model (no 'data' entry)")
    config_path = folder / CONFIG_FILE
    config = _read_config(config_path)
    saved_id = config.get("env_id")
    if env_id is not None and saved_id is not None and saved_id != env_id:
        raise ValueError(
            f"{config_path}: the model was trained for env {saved_id!r}, not for {env_id!r} "
            "that it is loaded for"
        )
    env_id = env_id or saved_id or "soccer_env/GoToBall-v0"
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
    try:
        model = algo.load(zip_path, device="cpu", custom_objects=custom)
    except Exception as exc:  # unpickling runs arbitrary code: any failure is a bad file
        raise ValueError(
            f"{zip_path}: cannot load as a {algo.__name__} model ({type(exc).__name__}: {exc})"
        ) from None
    # The signature describes one frame; a frame-stacked model's input is k frames long.
    k = frame_stack_of(config, config_path)
    env_shape = list(expected["shape"])
    if config.get("train", {}).get("search_memory", False) and env_shape:
        env_shape = [env_shape[0] + SEARCH_SIZE]  # the features are part of every frame
    want = [env_shape[0] * k, *env_shape[1:]] if env_shape else env_shape
    model_shape = model.observation_space.shape
    assert model_shape is not None  # SB3 models of this env have a Box observation space
    shape = tuple(model_shape)
    if list(shape) != want:  # no config, or a config that does not match
        stacked = f" x frame_stack {k} = {want}" if k > 1 else ""
        hint = ""
        if k == 1 and len(shape) == 1 and env_shape and shape[0] % env_shape[0] == 0:
            hint = " (a frame-stacked model? its config.json must give train.frame_stack)"
        raise ValueError(
            f"{zip_path}: trained on another observation layout than the target env: "
            f"shape: model {list(shape)}, env {env_shape}{stacked}{hint}"
        )
    algo_name = config.get("train", {}).get("algo", config.get("algo", ""))
    stack_raw = k > 1 and stacks_raw_frames(algo_name)
    norm_shape = shape if stack_raw else tuple(env_shape)  # what VecNormalize saw

    mean = var = None
    clip, eps = 10.0, 1e-8
    stats = folder / STATS_FILE
    if stats.exists():
        vn = _load_stats(stats)
        if getattr(vn, "norm_obs", True):
            mean, var = vn.obs_rms.mean, vn.obs_rms.var
            clip, eps = float(vn.clip_obs), float(vn.epsilon)
            if tuple(np.shape(mean)) != norm_shape:
                raise ValueError(
                    f"{stats}: statistics of shape {np.shape(mean)} for observations of shape "
                    f"{norm_shape}"
                )
    elif config.get("train", {}).get("norm_obs"):
        raise FileNotFoundError(f"{folder} has no {STATS_FILE} but the model was trained with it")
    ctrl = SB3Controller(
        model, mean, var, clip, eps, config, deterministic, frame_stack=k, stack_raw=stack_raw
    )
    ctrl.name = f"sb3:{path}"
    return ctrl
