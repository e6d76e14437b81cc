"""The PettingZoo ParallelEnv: the control loop around the world, the perception and the task."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from soccer_env.behaviours import make_human_behaviour, make_robot_behaviour
from soccer_env.config import EnvConfig, make_config
from soccer_env.envs.actions import ACTION_DIM, stacked_commands
from soccer_env.envs.commands import agent_commands, apply_robot_behaviours, human_commands
from soccer_env.envs.datasheet import DATASHEET
from soccer_env.envs.env_args import (
    check_info_mode,
    check_max_cycles,
    check_max_obstacles,
    given_task_fields,
    time_limit,
    with_scenario_kind,
)
from soccer_env.envs.info_full import FullInfo, robot_info
from soccer_env.envs.info_vector import GHOST_SLOTS, VectorInfo
from soccer_env.envs.observation import ObservationBuilder, clip_unit
from soccer_env.envs.safety_cost import set_costs
from soccer_env.perception import make_perception
from soccer_env.render import Overlay
from soccer_env.scenarios import Scenario, resolve_scenario, sample_start
from soccer_env.scenarios.spec import check_scenario_fits, check_start_overlaps
from soccer_env.sim.world import World
from soccer_env.state import Percept, WorldState
from soccer_env.tasks import StepContext, Task, make_task

# Stream keys for the per-consumer generators: adding a consumer must not shift the others.
_START, _PERCEPTION, _ROBOT, _HUMAN = 0, 1, 2, 3
STATE_BOUND = 1e3  # |entry| of state() (m, m/s, rad)


class SoccerParallelEnv(ParallelEnv):
    __doc__ = DATASHEET

    metadata: ClassVar[dict[str, Any]] = {
        "name": "soccer_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 20,
        "is_parallelizable": True,
    }

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self.info_mode = check_info_mode(kwargs.pop("info_mode", "vector"))
        max_cycles = check_max_cycles(kwargs.pop("max_cycles", None))
        max_obstacles = kwargs.pop("info_max_obstacles", None)
        given = given_task_fields(kwargs.get("task"), kwargs.get("config"))
        cfg = make_config(kwargs.pop("config", None), **kwargs)
        # Frames come once per control step: the class-level value is the default config's.
        hz = cfg.physics.control_hz
        fps = int(hz) if hz == int(hz) else hz
        self.metadata = {**type(self).metadata, "render_fps": fps}  # type: ignore[misc]
        self.scenario: Scenario = resolve_scenario(cfg.scenario, f"{cfg.task.kind}_default")
        sc = self.scenario
        self.config: EnvConfig = with_scenario_kind(cfg, sc.task, given)
        cfg = self.config
        check_scenario_fits(sc, cfg.field)
        check_start_overlaps(sc, cfg.robot.radius, cfg.physics.ball_radius)
        self.robot_names = sc.robot_names()
        self.robot_teams = tuple(r.team for r in sc.robots)
        self.possible_agents = list(sc.external_names())
        self.agents: list[str] = []
        self._index = {name: i for i, name in enumerate(self.robot_names)}
        self.control_dt = cfg.physics.control_dt
        self.time_limit = time_limit(cfg, sc.time_limit, given, max_cycles)
        self.max_steps = int(np.ceil(self.time_limit / self.control_dt - 1e-9))
        self._obs = ObservationBuilder(cfg)
        # Distinct space objects per agent, so seeding one leaves the others alone.
        self._observation_spaces = {
            a: spaces.Box(-1.0, 1.0, (self._obs.size,), np.float32) for a in self.possible_agents
        }
        self._action_spaces = {
            a: spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32) for a in self.possible_agents
        }
        perception_cfg = sc.perception if sc.perception is not None else cfg.perception
        self._perception = make_perception(perception_cfg, dt=self.control_dt)
        self._robot_behaviours = {
            i: make_robot_behaviour(r.behaviour, **r.params)
            for i, r in enumerate(sc.robots)
            if not r.external
        }
        self._human_behaviours = [make_human_behaviour(h.behaviour, **h.params) for h in sc.humans]
        self._team_sign = [1.0 if t == "blue" else -1.0 for t in self.robot_teams]
        n_bodies = len(sc.robots) + len(sc.humans)
        # A finite bound (m, m/s, rad) far outside what the walled pitch allows: PettingZoo's
        # state_test flags infinite bounds.
        self._state_space = spaces.Box(
            -STATE_BOUND, STATE_BOUND, (6 * len(sc.robots) + 4 * len(sc.humans) + 4,), np.float32
        )
        self._task: Task = make_task(cfg, self.robot_teams)
        self._vector_info = VectorInfo(
            n_bodies,
            check_max_obstacles(max_obstacles, n_bodies - 1 + GHOST_SLOTS),
            self._task.reward_terms,
        )
        camera = self._perception.camera
        self._full_info = FullInfo(
            {
                a: robot_info(cfg.robot, self.robot_teams[self._index[a]], camera)
                for a in self.possible_agents
            },
            self._task.targets,
        )
        self.overlay = Overlay()
        self._renderer: Any = None
        self._seed_seq: np.random.SeedSequence | None = None
        self._episode = 0
        self.world: World | None = None
        self._state: WorldState | None = None
        self._percepts: list[Percept] = []

    # -- spaces ---------------------------------------------------------------------------------

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Box:
        return self._action_spaces[self._check_agent(agent)]

    def _check_agent(self, agent: str) -> str:
        if agent not in self._action_spaces:
            raise ValueError(f"unknown agent {agent!r}; agents: {self.possible_agents}")
        return agent

    # -- randomness -----------------------------------------------------------------------------

    def _rng(self, *key: int) -> np.random.Generator:
        """An independent generator for one consumer in this episode."""
        ss = self._seed_seq
        assert ss is not None
        child = np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, self._episode, *key))
        return np.random.default_rng(child)

    # -- episode --------------------------------------------------------------------------------

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start an episode. ``options`` is accepted for API compatibility and unused."""
        if seed is not None:
            self._seed_seq = np.random.SeedSequence(seed)
            self._episode = 0
        elif self._seed_seq is None:
            self._seed_seq = np.random.SeedSequence()
        else:
            self._episode += 1
        cfg, sc = self.config, self.scenario
        poses, humans, ball = sample_start(
            sc, self._rng(_START), cfg.robot.radius, cfg.physics.ball_radius
        )
        human_radius = np.array([h.radius for h in sc.humans], dtype=float)
        if self.world is None:
            self.world = World(
                cfg.field, cfg.robot, cfg.physics, self.robot_names, self.robot_teams, human_radius
            )
        world = self.world
        world.reset(poses, humans, ball, np.array([h.active for h in sc.humans], dtype=bool))
        state = world.state()
        self._perception.reset(state, self._rng(_PERCEPTION))
        for i, beh in self._robot_behaviours.items():
            beh.reset(i, state, self._rng(_ROBOT, i))
        for j, human in enumerate(self._human_behaviours):
            human.reset(j, state, self._rng(_HUMAN, j))
        self.agents = list(self.possible_agents)
        self._steps = 0
        state = self._observe_world()
        self._task.reset(state, world.collisions, self._percepts)
        self.overlay.clear()
        idx = [self._index[a] for a in self.agents]
        ctx = StepContext(self.agents, idx, state, self._percepts, world.collisions)
        observations = self._observe(ctx)
        infos = self._infos(ctx, [self._task.zero_terms() for _ in idx])
        if self.render_mode == "human":
            self.render()
        return observations, infos

    def step(
        self, actions: dict[str, np.ndarray]
    ) -> tuple[
        dict[str, np.ndarray],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        live = self.agents
        index = self._index
        idx = [index[a] for a in live]
        world, state, cfg, task = self.world, self._state, self.config, self._task
        assert state is not None  # set by reset()
        rows = stacked_commands(actions, live, cfg.robot)
        dt = self.control_dt
        n = len(self.robot_names)
        cmd = agent_commands(rows, idx, n)
        apply_robot_behaviours(cmd, self._robot_behaviours, state, self._percepts, dt)
        if self._human_behaviours:
            velocity, active, teleport = human_commands(self._human_behaviours, state, dt)
            world.command_humans(velocity, active, teleport)  # type: ignore[arg-type]
        for i in range(n):
            if cmd[i][3] > 0.5:
                world.kick(i)
        world.command_robots(cmd)
        world.step()
        call = task.referee(world)
        state = self._observe_world()
        ctx = StepContext(live, idx, state, self._percepts, world.collisions, call)
        outcome = task.step(ctx)
        self._steps += 1
        truncated_all = self._steps >= self.max_steps
        terminated = outcome.terminated
        truncated = {a: truncated_all and not t for a, t in terminated.items()}
        observations = self._observe(ctx)
        infos = self._infos(ctx, outcome.reward_terms)
        set_costs(infos, ctx, outcome.new_collisions, task.metrics.last_clearance)
        if self.info_mode == "full":
            for agent, i in zip(live, idx, strict=True):
                if terminated[agent] or truncated_all:
                    infos[agent]["episode_metrics"] = task.episode_metrics(i)
        self.agents = [a for a in live if not (terminated[a] or truncated[a])]
        if self.render_mode == "human":
            self.render()
        return observations, outcome.rewards, terminated, truncated, infos

    # -- observation and info -------------------------------------------------------------------

    def _observe_world(self) -> WorldState:
        """Snapshot the world and run perception (the once-per-step ground truth -> percepts)."""
        assert self.world is not None
        state = self._state = self.world.state()
        self._percepts = self._perception.perceive(state)
        return state

    def _observe(self, ctx: StepContext) -> dict[str, np.ndarray]:
        """Every live agent's observation, stacked into one array and clipped at once
        (each agent gets its own row: new every step, disjoint from the others)."""
        if not ctx.agents:
            return {}
        time_left = max(0.0, 1.0 - self._steps / self.max_steps)
        extend, percepts, team = self._obs.extend, ctx.percepts, self._team_sign
        goals = self._task.target_xy
        flat: list[float] = []  # every agent's entries in one list: one conversion
        for i in ctx.robots:
            extend(flat, percepts[i], None if goals is None else goals[i], team[i], time_left)
        obs = np.fromiter(flat, np.float32, len(flat)).reshape(len(ctx.robots), self._obs.size)
        return dict(zip(ctx.agents, clip_unit(obs), strict=True))

    def _infos(
        self, ctx: StepContext, reward_terms: list[dict[str, float]]
    ) -> dict[str, dict[str, Any]]:
        if self.info_mode == "vector":
            return self._vector_info.build(ctx, reward_terms, self._task)
        return self._full_info.build(ctx, reward_terms)

    # -- accessors ------------------------------------------------------------------------------

    @property
    def world_state(self) -> WorldState | None:
        """The latest ground truth (for evaluation and rendering)."""
        return self._state

    @property
    def percepts(self) -> list[Percept]:
        """The latest percepts, one per robot in ``robot_names`` order."""
        return self._percepts

    def episode_metrics(self, agent: str | None = None) -> dict[str, Any]:
        """The episode's metrics so far for ``agent`` (default: the first possible agent), as
        ``info["episode_metrics"]`` has them at the episode's end (``info_mode="full"``); valid
        after any step, so also when a wrapper (e.g. ``TimeLimit``) cut the episode short."""
        if self._state is None:
            raise RuntimeError("call reset() before episode_metrics()")
        name = self.possible_agents[0] if agent is None else self._check_agent(agent)
        return self._task.episode_metrics(self._index[name])

    @property
    def state_space(self) -> spaces.Box:
        """The space of :meth:`state`: ``(6 n_robots + 4 n_humans + 4,)`` float32 in
        ``[-STATE_BOUND, STATE_BOUND]``."""
        return self._state_space

    def state(self) -> np.ndarray:
        """A global ground-truth vector (robot poses and velocities, humans, ball) for CTDE."""
        s = self._state
        if s is None:
            raise RuntimeError("call reset() before state()")
        return np.concatenate(
            [
                s.robot_pose.ravel(),
                s.robot_velocity.ravel(),
                s.human_position.ravel(),
                s.human_velocity.ravel(),
                s.ball_position,
                s.ball_velocity,
            ]
        ).astype(np.float32)

    # -- rendering ------------------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        if self._state is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            from soccer_env.render import Renderer

            self._renderer = Renderer(self.config, self.render_mode, self.metadata["render_fps"])
        return self._renderer.render(self._state, self._percepts, self.overlay)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_renderer"] = None  # pygame surfaces do not pickle; recreated on the next render
        return d
