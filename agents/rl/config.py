"""The training configuration: one frozen dataclass, one help line per field, parsed into a CLI.

``TrainConfig`` is saved as ``config.json`` beside every trained model (together with the
observation-layout signature, see :mod:`agents.rl.envs`), so a model folder says how it was made.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: recurrent_ppo is sb3-contrib's RecurrentPPO ("MlpLstmPolicy"); it shares the ppo fields
ALGOS = ("ppo", "sac", "recurrent_ppo")
ENV_IDS = ("soccer_env/GoToBall-v0", "soccer_env/Match-v0")
VEC_ENVS = ("dummy", "subproc")
TIERS = ("easy", "medium", "hard")


def _f(default: Any, help: str) -> Any:
    """A dataclass field with its one-line help (shown by ``--help``)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata={"help": help})
    return field(default=default, metadata={"help": help})


@dataclass(frozen=True)
class TrainConfig:
    """How to train one SB3 agent on a soccer_env task."""

    algo: str = _f("ppo", "algorithm: ppo | sac | recurrent_ppo (PPO with an LSTM policy)")
    env_id: str = _f("soccer_env/GoToBall-v0", "Gymnasium id: soccer_env/GoToBall-v0 | Match-v0")
    scenario: str = _f(
        "rl_mix",
        "training scenario: an agents.rl.envs preset, generalisation[:families], a library name, "
        "or generalisation[:families]+PRESET[@share] (share of PRESET episodes, default 0.25)",
    )
    opponent: str = _f("interceptor", "behaviour of the scripted red robot(s) in the rl_* presets")
    opponent_tier: str = _f("medium", "skill tier of scripted opponents: easy | medium | hard")
    perception: str | None = _f("default", "perception preset (none|low|default|high) or None")
    time_limit: float | None = _f(None, "s, episode time limit (None: the scenario's, else 30)")
    collision_penalty: float | None = _f(
        None, "reward lost per collision (None: the env's TaskConfig default, 1.0)"
    )
    n_obs_bodies: int = _f(6, "K, nearest perceived bodies in the observation (env default 6)")
    total_timesteps: int = _f(200_000, "env steps to train for (summed over the vector envs)")
    time_budget: float = _f(0.0, "s of wall time after which training stops early (0: none)")
    n_envs: int = _f(8, "parallel env copies (ppo: rollout width; sac: transitions per step)")
    vec_env: str = _f("dummy", "dummy (one process) | subproc (one process per env)")
    seed: int = _f(0, "seed of the model, the training envs (seed + rank) and the eval seeds")
    norm_obs: bool = _f(True, "normalise observations with running statistics (VecNormalize)")
    norm_reward: bool = _f(False, "normalise rewards by a running return std (ppo, recurrent_ppo)")
    frame_stack: int = _f(1, "policy input: the last k observations (VecFrameStack; 1: none)")
    search_memory: bool = _f(
        False, "policy input: + where the robot has looked and how long the ball is unseen"
    )
    search_bonus: float = _f(
        0.0,
        "training reward per share of the pitch first brought into view before the ball is "
        "first seen (needs search_memory; the eval env and the metrics never get it; 0: off)",
    )
    learning_rate: float = _f(3e-4, "optimiser step size")
    gamma: float = _f(0.99, "discount factor per control step (0.05 s)")
    net_arch: tuple[int, ...] = _f((128, 128), "hidden layer widths of actor and critic")
    n_steps: int = _f(256, "ppo, recurrent_ppo: rollout length per env before an update")
    batch_size: int = _f(256, "minibatch size (ppo, recurrent_ppo, sac)")
    n_epochs: int = _f(10, "ppo, recurrent_ppo: passes over each rollout")
    gae_lambda: float = _f(0.95, "ppo, recurrent_ppo: GAE lambda")
    clip_range: float = _f(0.2, "ppo, recurrent_ppo: policy ratio clip")
    ent_coef: float = _f(0.0, "ppo, recurrent_ppo: entropy bonus (sac tunes its own: 'auto')")
    lstm_hidden_size: int = _f(64, "recurrent_ppo: hidden units of each LSTM layer")
    n_lstm_layers: int = _f(1, "recurrent_ppo: stacked LSTM layers (actor and critic each)")
    buffer_size: int = _f(200_000, "sac: replay buffer transitions")
    learning_starts: int = _f(5_000, "sac: random-action steps before the first update")
    train_freq: int = _f(1, "sac: env steps (per env) between updates")
    gradient_steps: int = _f(1, "sac: gradient steps per update (-1: as many as env steps)")
    tau: float = _f(0.005, "sac: target network soft-update rate")
    eval_freq: int = _f(20_000, "env steps between evaluations (summed over the vector envs)")
    n_eval_episodes: int = _f(20, "episodes per evaluation, on a separate env with fixed seeds")
    eval_seed: int = _f(10_000, "first seed of the evaluation env (disjoint from training)")
    checkpoint_freq: int = _f(50_000, "env steps between checkpoints (summed over the envs)")
    checkpoint_replay_buffer: bool = _f(False, "sac: also checkpoint the replay buffer (big)")
    curriculum: str | None = _f(None, "curriculum preset (tiers | noise | full) or None")
    multiagent: bool = _f(False, "parameter sharing over the parallel env (several blue robots)")
    n_agents: int = _f(2, "multiagent: blue robots sharing the policy")
    out_dir: str = _f(
        "runs/gotoball_ppo/model",
        "where the final model, stats and config go (a folder under models/ to commit it; a "
        "curated headline model's folder is refused)",
    )
    log_dir: str = _f("runs/gotoball_ppo", "checkpoints, TensorBoard logs, eval logs")
    resume: bool = _f(False, "continue from the last checkpoint in log_dir (keeps the step count)")
    progress_bar: bool = _f(True, "show a progress bar (tqdm/rich)")
    verbose: int = _f(0, "SB3 verbosity: 0 | 1 | 2")

    def __post_init__(self) -> None:
        _choice("algo", self.algo, ALGOS)
        _choice("env_id", self.env_id, ENV_IDS)
        _choice("vec_env", self.vec_env, VEC_ENVS)
        _choice("opponent_tier", self.opponent_tier, TIERS)
        if not isinstance(self.net_arch, tuple):
            object.__setattr__(self, "net_arch", tuple(self.net_arch))
        for name, lo in (
            ("total_timesteps", 1),
            ("n_envs", 1),
            ("n_steps", 2),
            ("batch_size", 2),
            ("n_epochs", 1),
            ("buffer_size", 1),
            ("learning_starts", 0),
            ("train_freq", 1),
            ("eval_freq", 0),
            ("n_eval_episodes", 1),
            ("checkpoint_freq", 0),
            ("n_agents", 1),
            ("n_obs_bodies", 0),
            ("frame_stack", 1),
            ("lstm_hidden_size", 1),
            ("n_lstm_layers", 1),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < lo:
                raise ValueError(f"{name} must be an int >= {lo}, got {v!r}")
        if self.gradient_steps == 0 or self.gradient_steps < -1:
            raise ValueError(f"gradient_steps must be >= 1 or -1, got {self.gradient_steps!r}")
        for name, low, high in (
            ("learning_rate", 0.0, 1.0),
            ("gamma", 0.0, 1.0),
            ("gae_lambda", 0.0, 1.0),
            ("clip_range", 0.0, 10.0),
            ("ent_coef", 0.0, 10.0),
            ("tau", 0.0, 1.0),
            ("time_budget", 0.0, 1e7),
            ("search_bonus", 0.0, 1e3),
        ):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not low <= v <= high or v != v:
                raise ValueError(f"{name} must be in [{low}, {high}], got {v!r}")
        if not self.net_arch or any(not isinstance(w, int) or w < 1 for w in self.net_arch):
            raise ValueError(f"net_arch must be positive ints, got {self.net_arch!r}")
        if self.time_limit is not None and not (
            isinstance(self.time_limit, (int, float)) and 0 < self.time_limit <= 1e4
        ):
            raise ValueError(f"time_limit must be in (0, 1e4] s or None, got {self.time_limit!r}")
        if self.collision_penalty is not None and not (
            isinstance(self.collision_penalty, (int, float)) and 0 <= self.collision_penalty <= 1e3
        ):
            raise ValueError(
                f"collision_penalty must be in [0, 1e3] or None, got {self.collision_penalty!r}"
            )
        if self.search_bonus and not self.search_memory:
            raise ValueError("search_bonus needs search_memory (the bonus is its new view)")
        if self.search_memory and self.multiagent:
            raise ValueError("search_memory is for the single-agent envs, not with multiagent")
        if self.multiagent and self.vec_env != "dummy":
            raise ValueError("vec_env must be 'dummy' with multiagent (one vector env per process)")

    def task_overrides(self) -> dict[str, Any]:
        """The env ``task`` entries this config sets (time limit, collision penalty)."""
        out: dict[str, Any] = {}
        if self.time_limit is not None:
            out["time_limit"] = float(self.time_limit)
        if self.collision_penalty is not None:
            out["collision_penalty"] = float(self.collision_penalty)
        return out

    # -- (de)serialisation ---------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["net_arch"] = list(self.net_arch)
        return d

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """Build from a dict, rejecting unknown keys with the closest valid name."""
        names = [f.name for f in dataclasses.fields(cls)]
        for key in data:
            if key not in names:
                close = difflib.get_close_matches(key, names, n=1)
                hint = f" Did you mean {close[0]!r}?" if close else ""
                raise ValueError(f"unknown TrainConfig field {key!r}.{hint} Valid: {names}")
        return cls(**data)

    def replace(self, **changes: Any) -> TrainConfig:
        return dataclasses.replace(self, **changes)


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {list(allowed)}, got {value!r}")


# -- CLI ---------------------------------------------------------------------------------------


def _base_type(tp: Any) -> tuple[Any, bool]:
    """(the non-None type, whether None is allowed) of an annotation."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], True
    return tp, False


def _none_or(conv: Any) -> Any:
    def parse(text: str) -> Any:
        return None if text.lower() in ("none", "null", "") else conv(text)

    parse.__name__ = getattr(conv, "__name__", "value")
    return parse


def build_parser(description: str | None = None) -> argparse.ArgumentParser:
    """An argparse parser with one ``--kebab-case`` option per :class:`TrainConfig` field."""
    parser = argparse.ArgumentParser(
        description=description or TrainConfig.__doc__,
    )
    parser.add_argument(
        "--config", type=Path, default=None, help="JSON file of TrainConfig values (CLI wins)"
    )
    hints = typing.get_type_hints(TrainConfig)
    for f in dataclasses.fields(TrainConfig):
        flag = "--" + f.name.replace("_", "-")
        tp, optional = _base_type(hints[f.name])
        help_ = f"{f.metadata.get('help', '')} (default: {f.default!r})"
        if tp is bool:
            parser.add_argument(
                flag, action=argparse.BooleanOptionalAction, default=argparse.SUPPRESS, help=help_
            )
        elif typing.get_origin(tp) is tuple:
            parser.add_argument(flag, type=int, nargs="+", default=argparse.SUPPRESS, help=help_)
        else:
            conv = {int: int, float: float, str: str}[tp]
            parser.add_argument(
                flag,
                type=_none_or(conv) if optional else conv,
                default=argparse.SUPPRESS,
                help=help_,
            )
    return parser


def parse_config(argv: list[str] | None = None) -> TrainConfig:
    """Parse command-line arguments (and an optional ``--config`` JSON) into a TrainConfig."""
    args = vars(build_parser().parse_args(argv))
    path = args.pop("config")
    base: dict[str, Any] = {}
    if path is not None:
        base = json.loads(Path(path).read_text())
        base = base.get("train", base)  # accept a model's saved config.json
    base.update(args)  # options not given on the command line are absent (SUPPRESS)
    if "net_arch" in base:
        base["net_arch"] = tuple(base["net_arch"])
    return TrainConfig.from_dict(base)
