"""The PettingZoo ParallelEnv: the control loop around the pymunk world."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from soccer_env.actions import ACTION_DIM, stacked_commands
from soccer_env.behaviours import make_human_behaviour, make_robot_behaviour
from soccer_env.commands import agent_commands, apply_robot_behaviours, human_commands
from soccer_env.config import EnvConfig, make_config
from soccer_env.datasheet import DATASHEET
from soccer_env.env_args import (
    check_info_mode,
    check_max_cycles,
    check_max_obstacles,
    given_task_fields,
    time_limit,
    with_scenario_kind,
)
from soccer_env.info import agent_infos, other_bodies, perfect_percepts, robot_info
from soccer_env.info_vector import GHOST_SLOTS, VectorInfo
from soccer_env.metrics import EpisodeMetrics
from soccer_env.observation import ObservationBuilder, clip_unit
from soccer_env.perception import PerfectPerception, make_perception
from soccer_env.render import Overlay
from soccer_env.rewards import gotoball_step, match_step, zero_terms
from soccer_env.safety_cost import set_costs
from soccer_env.scenarios import Scenario, resolve_scenario, sample_start
from soccer_env.scenarios.spec import check_scenario_fits, check_start_overlaps
from soccer_env.state import Percept, WorldState
from soccer_env.world import World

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
        self._external_idx = np.array([self._index[a] for a in self.possible_agents], dtype=int)
        self._team_sign = np.array([1.0 if t == "blue" else -1.0 for t in self.robot_teams])
        self._team_sign_l = self._team_sign.tolist()
        n_bodies = len(sc.robots) + len(sc.humans)
        # A finite bound (m, m/s, rad) far outside what the walled pitch allows: PettingZoo's
        # state_test flags infinite bounds.
        self._state_space = spaces.Box(
            -STATE_BOUND, STATE_BOUND, (6 * len(sc.robots) + 4 * len(sc.humans) + 4,), np.float32
        )
        self._vector_info = VectorInfo(
            n_bodies,
            check_max_obstacles(max_obstacles, n_bodies - 1 + GHOST_SLOTS),
            tuple(zero_terms(cfg.task.kind)),
        )
        self._others = [np.delete(np.arange(n_bodies), i) for i in range(len(sc.robots))]
        mat = np.array(self._others, dtype=np.intp)  # (n_r, n_b - 1): all bodies active
        self._others_mat: np.ndarray | None = mat if mat.ndim == 2 else None
        self._gather: np.ndarray | None = None
        self._gotoball = cfg.task.kind == "gotoball"
        geometry = cfg.field.geometry
        self._goals = [geometry.opponent_goal(t) for t in self.robot_teams]
        self._goal_xy = [tuple(g.tolist()) for g in self._goals]
        self._goal_x = self._team_sign * geometry.half_length  # x of the goal each robot attacks
        self._metrics = EpisodeMetrics(
            cfg.physics.ball_radius, cfg.robot.reach_distance, cfg.robot.vx_max
        )
        camera = self._perception.camera
        self._robot_info = {
            a: robot_info(cfg.robot, self.robot_teams[self._index[a]], camera)
            for a in self.possible_agents
        }
        self.overlay = Overlay()
        self._renderer: Any = None
        self._seed_seq: np.random.SeedSequence | None = None
        self._episode = 0
        self.world: World | None = None
        self._state: WorldState | None = None
        self._percepts: list[Percept] = []
        self._bodies_cache: tuple[Any, ...] = (None, None, None)
        self._others_now: list[np.ndarray] = []  # per robot, rows it sees in truth this step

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
        self.world.reset(poses, humans, ball, np.array([h.active for h in sc.humans], dtype=bool))
        state, *_ = self.world.snapshot()
        self._perception.reset(state, self._rng(_PERCEPTION))
        for i, beh in self._robot_behaviours.items():
            beh.reset(i, state, self._rng(_ROBOT, i))
        for j, human in enumerate(self._human_behaviours):
            human.reset(j, state, self._rng(_HUMAN, j))
        self.agents = list(self.possible_agents)
        self._steps = 0
        self._observe_world()
        self._metrics.reset(state, self.robot_teams)
        # Per-robot step-to-step quantities as lists: the step works on them with scalars.
        self._prev_gap = self._metrics.update(state, self.world.collisions, percepts=self._percepts)
        self._prev_ball_goal = self._ball_to_goal(state).tolist()
        self._prev_collisions = [0] * len(self.robot_names)
        reach = cfg.robot.reach_distance
        self._reached = [g <= reach for g in self._prev_gap]
        self.overlay.clear()
        idx = [self._index[a] for a in self.agents]
        observations = self._observe_agents(self.agents, idx)
        infos = self._infos(self.agents, idx, [zero_terms(cfg.task.kind) for _ in idx])
        if self.render_mode == "human":
            self.render()
        return observations, infos

    def _ball_to_goal(self, state: WorldState) -> np.ndarray:
        """Per robot, the ball's distance (m) to the goal that robot's team attacks."""
        bx, by = state.ball_position.tolist()
        return np.hypot(self._goal_x - bx, by)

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
        world, state, cfg = self.world, self._state, self.config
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

        event = world.ball_event()
        goal_for: str | None = None
        ball_out_end = False
        ball_before: tuple[float, float] | None = None  # where the ball was when teleported
        if event in ("blue", "red") and cfg.task.kind == "match":
            goal_for = event
            self._metrics.score(event)
            if not cfg.task.end_on_goal:
                ball_before = world.ball_position()
                world.place_ball(np.zeros(2))
        elif event is not None:
            if cfg.task.ball_out == "end":
                ball_out_end = True
            else:
                ball_before = world.ball_position()
                world.drop_ball_in()

        state = self._observe_world()
        bodies, _, active = self._bodies_cache
        gap_l = self._metrics.update(state, world.collisions, bodies, active, self._percepts)
        # Progress terms compare the previous step with these; after a restart teleport they are
        # taken at the ball's position before the jump (its real motion counts, the jump not),
        # while the bookkeeping for the next step starts from the new position.
        reward_gap_l = gap_l
        if ball_before is not None and self._gotoball:
            reward_gap_l = self._ball_gap_at(state, ball_before)
        self._steps += 1
        total_coll = [sum(row) for row in world.collisions.tolist()]
        new_coll_l = [t - p for t, p in zip(total_coll, self._prev_collisions, strict=True)]
        self._prev_collisions = total_coll
        reach = cfg.robot.reach_distance
        reached_l = self._reached
        reached_now_l = [g <= reach and not r for g, r in zip(gap_l, reached_l, strict=True)]
        reached_l = self._reached = [r or g for r, g in zip(reached_l, reached_now_l, strict=True)]
        truncated_all = self._steps >= self.max_steps
        task = cfg.task

        if self._gotoball:
            ball_goal_l = self._prev_ball_goal  # unused by gotoball: carried unchanged
            rewards, terms_list = gotoball_step(
                task, live, idx, self._prev_gap, reward_gap_l, new_coll_l, reached_now_l
            )
            terms = {a: reached_l[i] or ball_out_end for a, i in zip(live, idx, strict=True)}
        else:
            ball_goal_l = self._ball_to_goal(state).tolist()
            reward_goal_l = ball_goal_l
            if ball_before is not None:
                bx, by = ball_before
                reward_goal_l = np.hypot(self._goal_x - bx, by).tolist()
            rewards, terms_list = match_step(
                task,
                live,
                idx,
                self.robot_teams,
                goal_for,
                self._prev_ball_goal,
                reward_goal_l,
                new_coll_l,
            )
            terminated = (goal_for is not None and task.end_on_goal) or ball_out_end
            terms = dict.fromkeys(live, terminated)
        truncs = {a: truncated_all and not t for a, t in terms.items()}
        observations = self._observe_agents(live, idx)
        infos = self._infos(live, idx, terms_list)
        set_costs(infos, live, idx, new_coll_l, self._metrics.last_clearance)  # info['cost']
        if self.info_mode == "full":
            for agent, i in zip(live, idx, strict=True):
                if terms[agent] or truncated_all:
                    infos[agent]["episode_metrics"] = self._metrics.result(i, self._success(i))
        self._prev_gap = gap_l
        self._prev_ball_goal = ball_goal_l
        self.agents = [a for a in self.agents if not (terms[a] or truncs[a])]
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terms, truncs, infos

    def _ball_gap_at(self, state: WorldState, ball: tuple[float, float]) -> list[float]:
        """Each robot's edge-to-edge gap (m) to a ball at ``ball`` (as the metrics measure it)."""
        xy = state.robot_pose[:, :2]
        dist = np.hypot(xy[:, 0] - ball[0], xy[:, 1] - ball[1])
        return (dist - state.robot_radius - self.config.physics.ball_radius).tolist()

    def _success(self, i: int) -> bool:
        if self.config.task.kind == "gotoball":
            return bool(self._reached[i])
        team = self.robot_teams[i]
        other = "red" if team == "blue" else "blue"
        return self._metrics.goals[team] > self._metrics.goals[other]

    # -- observation and info -------------------------------------------------------------------

    def _observe_agents(self, agents: list[str], idx: list[int]) -> dict[str, np.ndarray]:
        """Every listed agent's observation, stacked into one array and clipped at once
        (each agent gets its own row: new every step, disjoint from the others)."""
        if not agents:
            return {}
        time_left = max(0.0, 1.0 - self._steps / self.max_steps)
        extend, percepts, team = self._obs.extend, self._percepts, self._team_sign_l
        goals = None if self._gotoball else self._goal_xy
        flat: list[float] = []  # every agent's entries in one list: one conversion
        for i in idx:
            extend(flat, percepts[i], None if goals is None else goals[i], team[i], time_left)
        obs = np.fromiter(flat, np.float32, len(flat)).reshape(len(idx), self._obs.size)
        return dict(zip(agents, clip_unit(obs), strict=True))

    def _infos(
        self, agents: list[str], idx: list[int], reward_terms: list[dict[str, float]]
    ) -> dict[str, dict[str, Any]]:
        assert self._state is not None
        bodies, bvel, active = self._bodies_cache
        if self.info_mode == "vector":
            return self._vector_info.build(
                agents,
                idx,
                self._percepts,
                self._state,
                bodies,
                bvel,
                active,
                None if self._gotoball else self._goals,
                reward_terms,
                self._metrics,
                [self._success(i) for i in range(len(self.robot_names))],
            )
        return agent_infos(
            agents,
            idx,
            self._percepts,
            self._state,
            bodies,
            bvel,
            self._others_now,
            self._robot_info,
            None if self._gotoball else self._goals,
            reward_terms,
            self._gather,
        )

    def _observe_world(self) -> WorldState:
        """Snapshot the world and run perception (the once-per-step ground truth -> percepts)."""
        assert self.world is not None
        state, bodies, bvel, active = self.world.snapshot()
        self._state = state
        self._bodies_cache = (bodies, bvel, active)
        if self.world.all_bodies_active:
            others, gather = self._others, self._others_mat
        else:
            others = [other_bodies(i, active, self._others) for i in range(state.n_robots)]
            gather = None
        self._others_now = others
        self._gather = gather
        if type(self._perception) is PerfectPerception:
            self._percepts = perfect_percepts(state, bodies, bvel, others, gather)
        else:
            self._percepts = self._perception.perceive(state)
        return state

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
        i = self._index[name]
        return self._metrics.result(i, self._success(i))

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
