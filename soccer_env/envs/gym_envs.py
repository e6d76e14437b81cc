"""Single-agent Gymnasium envs over the parallel env: one robot controlled, the rest scripted.

Registered on ``import soccer_env`` as ``soccer_env/GoToBall-v0`` and ``soccer_env/Match-v0``. The
controlled robot is ``agent`` (default ``blue_0``); any other robot the scenario marks
``"external"`` is driven by ``others``: a behaviour name for all of them (with ``others_params``),
a dict ``{name: behaviour or (behaviour, params)}``, or None for the env's default (GoToBall: idle;
Match: team-mates idle, opponents ``ball_chaser`` tier easy). Observation and action
spaces, rewards and episode ends are those of
:class:`soccer_env.envs.parallel.SoccerParallelEnv` for that agent. ``info`` is the agent's info
dict: by default (``info_mode="vector"``) fixed-shape numbers that ``gymnasium.make_vec`` and
replay buffers take, with the metrics so far as ``metrics_*``;
with ``info_mode="full"`` the structured view a planner reads (``estimate``, ``truth``, ``robot``,
``target``, ``time``, ``rewards`` per term, and ``episode_metrics`` at the episode's end). However
an episode ended (a wrapper's ``TimeLimit`` too), ``env.unwrapped.episode_metrics()`` returns its
metrics. Draw on renders through ``env.unwrapped.overlay``.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import gymnasium
import numpy as np

from soccer_env.config import EnvConfig, TaskConfig
from soccer_env.envs.parallel import SoccerParallelEnv
from soccer_env.render import Overlay
from soccer_env.scenarios import Scenario, resolve_scenario


class SoccerGymEnv(gymnasium.Env):
    """Base single-agent env; subclasses fix the task kind."""

    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": ["human", "rgb_array"],
        "render_fps": 20,
    }
    TASK = "gotoball"

    def __init__(
        self,
        render_mode: str | None = None,
        agent: str = "blue_0",
        others: str | dict[str, Any] | None = None,
        others_params: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> None:
        task = kwargs.pop("task", None)
        # A dict naming the kind: the env then knows the kind is the caller's (not the scenario's)
        # and which other fields (a time limit) the caller set.
        if task is None or isinstance(task, str):
            if task not in (None, self.TASK):
                raise ValueError(
                    f"task must be {self.TASK!r} for {type(self).__name__}, got {task!r}"
                )
            task = {"kind": self.TASK}
        elif isinstance(task, dict):
            task = {**task, "kind": self.TASK}
        elif isinstance(task, TaskConfig):  # its non-default fields, as the parallel env reads it
            default = TaskConfig()
            changed = {
                f.name: getattr(task, f.name)
                for f in dataclasses.fields(task)
                if getattr(task, f.name) != getattr(default, f.name)
            }
            task = {**changed, "kind": self.TASK}
        else:
            raise ValueError(f"task must be a TaskConfig, dict or None, got {task!r}")
        scenario = resolve_scenario(kwargs.pop("scenario", None), f"{self.TASK}_default")
        external = scenario.external_names()
        if agent not in external:
            raise ValueError(
                f"agent {agent!r} is not an external robot of scenario {scenario.name!r}; "
                f"external robots: {list(external)}"
            )
        scenario = scenario.with_behaviours(
            self._other_behaviours(scenario, agent, others, others_params)
        )
        self.agent = agent
        self.par = SoccerParallelEnv(
            render_mode=render_mode, scenario=scenario, task=task, **kwargs
        )
        self.render_mode = render_mode
        # The parallel env's frame rate follows the configured control rate.
        fps = self.par.metadata["render_fps"]
        self.metadata = {**type(self).metadata, "render_fps": fps}  # type: ignore[misc]
        self.observation_space = self.par.observation_space(agent)
        self.action_space = self.par.action_space(agent)

    def default_other(self, team: str, agent_team: str) -> tuple[str, dict[str, Any]]:
        """Behaviour of an external robot nobody controls (``others=None``): stand still."""
        return ("idle", {})

    def _other_behaviours(
        self,
        scenario: Scenario,
        agent: str,
        others: str | dict[str, Any] | None,
        others_params: dict[str, Any] | None,
    ) -> dict[str, tuple[str, dict[str, Any]]]:
        names = scenario.robot_names()
        teams = dict(zip(names, (r.team for r in scenario.robots), strict=True))
        out: dict[str, tuple[str, dict[str, Any]]] = {}
        for name in scenario.external_names():
            if name == agent:
                continue
            if others is None:
                out[name] = self.default_other(teams[name], teams[agent])
            elif isinstance(others, str):
                out[name] = (others, dict(others_params or {}))
            elif isinstance(others, dict):
                if name not in others:
                    raise ValueError(
                        f"others: no behaviour for external robot {name!r}; give one for each of "
                        f"{[n for n in scenario.external_names() if n != agent]}"
                    )
                spec = others[name]
                out[name] = (spec, {}) if isinstance(spec, str) else (spec[0], dict(spec[1]))
            else:
                raise ValueError(f"others must be a behaviour name, a dict or None, got {others!r}")
        return out

    def episode_metrics(self) -> dict[str, Any]:
        """The controlled robot's episode metrics so far (``info["episode_metrics"]`` at the end
        with ``info_mode="full"``); valid however the episode ended, e.g. by ``TimeLimit``."""
        return self.par.episode_metrics(self.agent)

    @property
    def overlay(self) -> Overlay:
        return self.par.overlay

    @property
    def config(self) -> EnvConfig:
        return self.par.config

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, infos = self.par.reset(seed=seed, options=options)
        return obs[self.agent], infos[self.agent]

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self.agent not in self.par.agents:
            raise RuntimeError("episode is over: call reset()")
        obs, rew, term, trunc, infos = self.par.step({self.agent: action})
        a = self.agent
        return obs[a], rew[a], term[a], trunc[a], infos[a]

    def render(self) -> np.ndarray | None:
        return self.par.render()

    def close(self) -> None:
        self.par.close()


class GoToBallEnv(SoccerGymEnv):
    __doc__ = (
        "Reach the ball: ends when the robot is within reach of it or at the time limit.\n\n"
        + (SoccerParallelEnv.__doc__ or "")
    )
    TASK = "gotoball"


class MatchEnv(SoccerGymEnv):
    __doc__ = (
        "Score in the opponent goal (blue attacks +x); ends on a goal or at the time limit. With "
        "``others=None`` uncontrolled team-mates stand still and opponents chase the ball "
        "(``ball_chaser``, tier easy).\n\n" + (SoccerParallelEnv.__doc__ or "")
    )
    TASK = "match"

    def default_other(self, team: str, agent_team: str) -> tuple[str, dict[str, Any]]:
        if team == agent_team:
            return ("idle", {})
        return ("ball_chaser", {"tier": "easy"})
