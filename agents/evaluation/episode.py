"""One evaluation episode: paired seeds, env + controller set-up (cached per worker), the rollout,
and its JSON record (``suite``: library / generalisation / files, see :mod:`.suites`). Pure
function of its task: the same task gives the same record (apart from the ``timing`` entry)
whatever the process, worker count or backend.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import json
import time
import traceback
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.schema import EpisodeRecord
from agents.evaluation.suites import (
    GENERALISATION,
    LIBRARY,
    ScenarioSource,
    apply_overrides,
    with_ball_known,
)

#: Record keys that depend on the machine, not the episode (excluded from comparisons).
NONDETERMINISTIC = ("timing",)


@dataclass(frozen=True)
class ControllerSpec:
    """What to evaluate: ``label`` in tables, registry ``name`` and factory ``kwargs``."""

    label: str
    name: str
    kwargs: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def parse(cls, value: Any) -> ControllerSpec:
        """From a registry name, ``(label, name, kwargs)``, ``(name, kwargs)`` or a spec."""
        if isinstance(value, ControllerSpec):
            return value
        if isinstance(value, str):
            return cls(value, value)
        if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], dict):
            return cls(value[0], value[0], tuple(sorted(value[1].items())))
        if isinstance(value, tuple) and len(value) == 3:
            return cls(value[0], value[1], tuple(sorted(dict(value[2]).items())))
        raise ValueError(
            "controllers must be registry names, (name, kwargs), (label, name, kwargs) or "
            f"ControllerSpec, got {value!r}"
        )

    def as_dict(self) -> dict[str, Any]:
        return {"label": self.label, "name": self.name, "kwargs": dict(self.kwargs)}


@dataclass(frozen=True)
class RunSettings:
    """Everything besides (controller, scenario, episode) that changes an episode's outcome."""

    base_seed: int = 0
    perception: Any = "default"  # passed to the env (None: ground truth)
    time_limit: float | None = None  # s; None: the scenario's own
    env_kwargs: tuple[tuple[str, Any], ...] = ()  # further gymnasium.make keywords
    imports: tuple[str, ...] = ()  # modules imported in every worker (user registrations)
    split: str = "validation"  # generalisation families: the split instances are drawn from
    ball_known: bool = False  # merge ``ball_known: True`` into the perception config
    scenario_files: tuple[str, ...] = ()  # TOML files of the ``files`` suite (loaded by workers)

    def as_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["env_kwargs"] = dict(self.env_kwargs)
        d["imports"] = list(self.imports)
        d["scenario_files"] = list(self.scenario_files)
        return d

    @property
    def env_perception(self) -> Any:
        """The env's perception config (``ball_known`` merged in when set)."""
        return with_ball_known(self.perception) if self.ball_known else self.perception


@dataclass(frozen=True)
class EpisodeTask:
    controller: ControllerSpec
    scenario: str
    episode: int
    record_path: str | None = None  # write a video of this episode here (.mp4 / .gif)
    suite: str = LIBRARY  # library | generalisation (scenario = family) | files

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.controller.label, self.scenario, self.episode)

    def split(self, settings: RunSettings) -> str | None:
        """The split this task's seeds depend on (generalisation only: library seeds are the
        same whatever the split)."""
        return settings.split if self.suite == GENERALISATION else None


def _name_key(name: str) -> int:
    return zlib.crc32(name.encode("utf-8"))  # stable across processes (hash() is salted)


def _split_words(split: str | None) -> list[int]:
    # Library/file seeds (split None) keep their original entropy words exactly.
    return [] if split is None else [_name_key(split), 2]


def env_seed(base_seed: int, scenario: str, episode: int, split: str | None = None) -> int:
    """The env's reset seed for episode ``episode`` of ``scenario``: the same for every
    controller (paired), independent of worker count and backend. ``split`` (generalisation
    families) gives each split its own noise streams."""
    words = [int(base_seed), _name_key(scenario), int(episode), *_split_words(split)]
    return int(np.random.SeedSequence(words).generate_state(1, dtype=np.uint32)[0])


def controller_seed(
    base_seed: int, scenario: str, episode: int, controller: str, split: str | None = None
) -> int:
    """The controller's reset seed (its own stream, also paired across runs)."""
    words = [int(base_seed), _name_key(scenario), int(episode), _name_key(controller), 1]
    words += _split_words(split)
    return int(np.random.SeedSequence(words).generate_state(1, dtype=np.uint32)[0])


@dataclass
class EpisodeRunner:
    """Runs tasks, keeping one env per (scenario, render) and one controller per spec. A
    generalisation instance is a new layout per episode: only the last one's env is kept."""

    settings: RunSettings
    _envs: dict[tuple[Any, bool], Any] = field(default_factory=dict)
    _controllers: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    _source: ScenarioSource | None = None

    def __post_init__(self) -> None:
        for module in self.settings.imports:
            importlib.import_module(module)
        self._source = ScenarioSource(self.settings.split, self.settings.scenario_files)

    @staticmethod
    def _env_key(task: EpisodeTask, render: bool) -> tuple[Any, bool]:
        # (name, render); a generalisation instance: ((family, index), render).
        if task.suite == GENERALISATION:
            return ((task.scenario, task.episode), render)
        return (task.scenario, render)

    def scenario(self, task: EpisodeTask) -> Any:
        """The task's scenario with the run's overrides (time limit, ``ball_known``)."""
        assert self._source is not None
        sc = self._source.scenario(task.suite, task.scenario, task.episode)
        return apply_overrides(sc, self.settings.time_limit, self.settings.ball_known)

    def env(self, task_or_scenario: EpisodeTask | str, render: bool) -> Any:
        """The (cached) env of a task (a library scenario name is accepted too)."""
        task = task_or_scenario
        if isinstance(task, str):
            task = EpisodeTask(ControllerSpec("", ""), task, 0)
        key = self._env_key(task, render)
        if key not in self._envs:
            if task.suite == GENERALISATION:
                for k in [k for k in self._envs if isinstance(k[0], tuple)]:
                    self._close(self._envs.pop(k))
            self._envs[key] = make_env(self.settings, self.scenario(task), render)
        return self._envs[key]

    @staticmethod
    def _controller_key(spec: ControllerSpec) -> tuple[str, str, str]:
        # By value, not the spec itself: kwargs may hold dicts or lists (unhashable).
        return (spec.label, spec.name, json.dumps(dict(spec.kwargs), sort_keys=True, default=repr))

    def controller(self, spec: ControllerSpec) -> Any:
        key = self._controller_key(spec)
        if key not in self._controllers:
            import agents

            self._controllers[key] = agents.make(spec.name, **dict(spec.kwargs))
        return self._controllers[key]

    @staticmethod
    def _close(env: Any) -> None:
        # Release its renderer (pygame surfaces); a failing close() must not hide the error that
        # led here.
        with contextlib.suppress(Exception):
            env.close()

    def close(self) -> None:
        for env in self._envs.values():
            env.close()
        self._envs.clear()

    def run(self, task: EpisodeTask) -> EpisodeRecord:
        """The record of one episode; never raises (a failure is recorded with the error)."""
        s = self.settings
        split = task.split(s)
        rec: EpisodeRecord = {
            "type": "episode",
            "suite": task.suite,
            "controller": task.controller.label,
            "scenario": task.scenario,
            "episode": task.episode,
            "env_seed": env_seed(s.base_seed, task.scenario, task.episode, split),
            "controller_seed": controller_seed(
                s.base_seed, task.scenario, task.episode, task.controller.label, split
            ),
            "status": "ok",
            "error": None,
            "steps": 0,
            "metrics": None,
            "controller_stats": None,
        }
        if task.suite == GENERALISATION:
            rec["instance"] = f"{task.scenario}-{split}-{task.episode}"
        t0 = time.perf_counter()
        act_time = 0.0
        frames: list[np.ndarray] = []
        render = task.record_path is not None
        try:
            env = self.env(task, render)
            ctrl = self.controller(task.controller)
            obs, info = env.reset(seed=rec["env_seed"])
            rec["time_limit"] = float(env.unwrapped.par.time_limit)
            ctrl.reset(rec["controller_seed"], info)
            while True:
                ta = time.perf_counter()
                action = ctrl.act(obs, info)
                act_time += time.perf_counter() - ta
                if render:
                    frames.append(_frame(env, ctrl))
                obs, _, terminated, truncated, info = env.step(action)
                rec["steps"] += 1
                if terminated or truncated:
                    break
            rec["metrics"] = env.unwrapped.episode_metrics()
            stats = getattr(ctrl, "episode_stats", None)
            if callable(stats):
                rec["controller_stats"] = stats().get("counts")
            shield = getattr(ctrl, "shield_metrics", None)  # agents.shield.SafetyShield
            if callable(shield):
                rec["shield"] = shield()
            if task.record_path is not None:
                frames.append(_frame(env, ctrl))
                from agents.evaluation.recording import write_video

                write_video(frames, task.record_path, fps=env.metadata.get("render_fps", 20))
                rec["video"] = str(Path(task.record_path))
        except Exception as exc:
            rec["status"] = "failed"
            rec["error"] = f"{type(exc).__name__}: {exc}"
            rec["traceback"] = traceback.format_exc(limit=6)
            # The env and controller may be in a broken state: rebuild them next time.
            broken = self._envs.pop(self._env_key(task, render), None)
            self._controllers.pop(self._controller_key(task.controller), None)
            if broken is not None:
                self._close(broken)
        rec["timing"] = {
            "wall_s": time.perf_counter() - t0,
            "act_ms_mean": 1e3 * act_time / max(1, rec["steps"]),
        }
        return rec


def make_env(settings: RunSettings, scenario: Any, render: bool) -> Any:
    """The single-agent GoToBall env for ``scenario`` (a :class:`Scenario` with the run's
    overrides applied, or a library name: then the time limit is overridden here)."""
    import gymnasium

    import soccer_env  # noqa: F401  (registers the Gymnasium ids)

    if isinstance(scenario, str):
        from soccer_env.scenarios import get_scenario

        scenario = apply_overrides(get_scenario(scenario), settings.time_limit, settings.ball_known)
    # The controllers read the structured info (info_mode="full"); env_kwargs may override it.
    return gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=scenario,
        perception=settings.env_perception,
        render_mode="rgb_array" if render else None,
        disable_env_checker=True,
        **{"info_mode": "full", **dict(settings.env_kwargs)},
    )


def _frame(env: Any, ctrl: Any) -> np.ndarray:
    overlay = env.unwrapped.overlay
    overlay.clear()
    ctrl.draw(overlay)
    return np.asarray(env.render())


def comparable(record: EpisodeRecord) -> dict[str, Any]:
    """``record`` without its machine-dependent entries."""
    return {k: v for k, v in record.items() if k not in NONDETERMINISTIC}
