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
from soccer_env.info import agent_infos, other_bodies, perfect_percepts, robot_info
from soccer_env.metrics import EpisodeMetrics
from soccer_env.observation import ObservationBuilder, clip_unit
from soccer_env.perception import PerfectPerception, make_perception
from soccer_env.render import Overlay
from soccer_env.rewards import gotoball_step, match_step, zero_terms
from soccer_env.scenarios import Scenario, resolve_scenario, sample_start
from soccer_env.scenarios.spec import check_scenario_fits, check_start_overlaps
from soccer_env.state import Percept, WorldState
from soccer_env.world import World

# Stream keys for the per-consumer generators: adding a consumer must not shift the others.
_START, _PERCEPTION, _ROBOT, _HUMAN = 0, 1, 2, 3


class SoccerParallelEnv(ParallelEnv):
    """
    ## Description

    Humanoid soccer on a 14 m x 9 m RoboCup adult-size pitch simulated with pymunk. Robots are
    discs (radius 0.3 m, 35 kg) driven by body-frame velocity commands with separate speed and
    acceleration limits (the paper's model, section III-A), humans (referees, handlers) are moving
    discs, the ball rolls with resistance. Which robots are agents (``"external"``) and which are
    scripted is set by the scenario. Blue attacks +x, red attacks -x; agents are named
    ``blue_0, blue_1, ..., red_0, ...``. Each control step the world is turned into ground truth
    (``WorldState``), the perception model turns it into one ``Percept`` per robot, and
    observations and ``info`` are built from percepts.

    ## Action Space

    ``Box(-1, 1, (4,), float32)`` per agent: ``a[0]`` forward speed (``a < 0`` scales to
    ``|vx_min|`` = 0.6 m/s, ``a > 0`` to ``vx_max`` = 2.0 m/s), ``a[1] * vy_max`` (0.6 m/s)
    sideways, ``a[2] * omega_max`` (2 rad/s) turning, kick when ``a[3] > 0`` (if the ball is
    within 0.15 m in front, within 0.8 rad of the heading). Finite values outside [-1, 1] are
    clipped; NaN/inf, a wrong shape, or an unknown/missing agent key raise ``ValueError``. Use
    ``soccer_env.actions.action_to_command`` / ``command_to_action`` to convert.

    ## Observation Space

    ``Box(-1, 1, (15 + 6K,), float32)`` (K = 6 by default: 51 entries), built from the percept
    (perceived, not true, data); every entry is clipped to [-1, 1]:

    | index   | entry                                             | scale                   |
    |---------|---------------------------------------------------|-------------------------|
    | 0, 1    | own position estimate x, y                        | / 7 m, / 4.5 m          |
    | 2, 3    | cos, sin of own heading estimate                  | 1                       |
    | 4, 5, 6 | own velocity estimate vx, vy (body frame), omega  | / 2, / 0.6, / 2         |
    | 7, 8    | ball (last known) relative position, body frame   | / 7 m (0 if never seen) |
    | 9       | ball detected this step                           | 0 / 1                   |
    | 10      | time since the ball was last seen                 | / 5 s, capped at 1      |
    | 11+6k.. | k-th nearest perceived body: dx, dy (body frame)  | / 7 m                   |
    |         | radius                                            | / 1 m                   |
    |         | relative velocity dvx, dvy (body frame)           | / 2 m/s                 |
    |         | mask (1 = slot holds a body, 0 = empty)           | 0 / 1                   |
    | 11+6K   | target relative position dx, dy (body frame)      | / 7 m                   |
    | 13+6K   | team (+1 blue, -1 red)                            | 1                       |
    | 14+6K   | time remaining                                    | / time limit            |

    The target is the last known ball for ``gotoball`` and the opponent goal centre for ``match``.

    ``info[agent]`` holds the structured data a planner needs, clearly separated:
    ``"estimate"`` (pose (3,), velocity (3,) world frame, ball (2,), ball_visible, ball_age,
    obstacles (k, 3) rows (x, y, r), obstacle_velocity (k, 2), obstacle_age (k,) s since each
    was last detected, 0 = seen now), ``"truth"`` (pose, velocity, ball, ball_velocity,
    obstacles (k, 3) of all other active bodies), ``"robot"`` (radius, team, limits, camera: the
    perception's full ``fov`` [rad] and ``max_range`` [m]), ``"target"`` (2,), ``"time"`` (s),
    ``"rewards"`` (per-term), and at the agent's last step ``"episode_metrics"``: ``collisions``,
    ``collisions_by_type``, ``time_to_ball`` (s until the true gap is within ``reach_distance``,
    None if never), ``time_to_first_sight`` (s until the robot's own percept first shows the ball
    visible, checked at reset and after every step; None if never; 0 with ground truth),
    ``time_to_ball_lower_bound`` (s: the start gap minus ``reach_distance``, at least 0, over
    ``vx_max``), ``success``, ``path_length``, ``min_clearance``, ``goals``, ``goals_conceded``
    (see :mod:`soccer_env.info` and :mod:`soccer_env.metrics`). Perception option
    ``ball_known=True`` (e.g. ``{"preset": "default", "ball_known": True}``) gives every robot
    the ball every step, visible at its true position plus ``detection_noise``, as a shared team
    ball model would: navigation without search.

    ## Rewards

    ``gotoball``: ``progress`` = ``progress_weight`` x reduction of the true robot-to-ball gap (m);
    ``collision`` = -``collision_penalty`` per new collision; ``time`` = -``time_penalty`` per step;
    ``success`` = +``success_bonus`` on reaching the ball. ``match``: ``goal`` = +-``goal_reward``
    for a goal scored / conceded by the agent's team; ``ball_progress`` = ``ball_progress_weight`` x
    the ball's progress toward the opponent goal (m); plus ``collision`` and ``time`` as above.
    A restart (ball to the centre after a goal, or dropped back in) is no progress: on that step
    only the ball's motion up to the restart counts. The reward is the sum; the terms are in
    ``info[agent]["rewards"]``.

    ## Starting State

    Drawn from the scenario with the env's seed: fixed poses as given, spawn regions sampled
    uniformly without overlaps. Default scenario: ``gotoball_default`` or ``match_default``.

    ## Episode End

    Termination: ``gotoball`` - the agent's robot edge is within ``reach_distance`` (0.15 m) of the
    ball edge (that agent only); ``match`` - a goal (all agents, if ``end_on_goal``). Truncation:
    the time limit (scenario's, else ``task.time_limit``, 30 s). A ball fully over a touch or goal
    line outside the goal mouth (in ``gotoball`` also inside it) is dropped back in 0.3 m inside
    the nearest point, or ends the episode (terminated, all agents) if ``task.ball_out="end"``.

    ## Arguments

    | argument     | default  | meaning                                                       |
    |--------------|----------|---------------------------------------------------------------|
    | render_mode  | None     | "human" (window) or "rgb_array" (uint8 H x W x 3, no window)  |
    | config       | None     | an ``EnvConfig`` or dict; the keywords below override it       |
    | task         | gotoball | "gotoball" / "match", or a ``TaskConfig`` / dict               |
    | scenario     | None     | a scenario name, ``Scenario`` or dict (None: task default)    |
    | perception   | None     | passed to ``make_perception`` (None: ground truth)            |
    | field, robot, physics | defaults | ``FieldConfig`` etc. or dicts of overrides         |
    | n_obs_bodies | 6        | K, bodies in the observation vector                           |

    ## Version History

    * v0: initial version.
    """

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
        self.config: EnvConfig = make_config(kwargs.pop("config", None), **kwargs)
        cfg = self.config
        # Frames come once per control step: the class-level value is the default config's.
        hz = cfg.physics.control_hz
        self.metadata = {**type(self).metadata, "render_fps": int(hz) if hz == int(hz) else hz}
        self.scenario: Scenario = resolve_scenario(cfg.scenario, f"{cfg.task.kind}_default")
        sc = self.scenario
        check_scenario_fits(sc, cfg.field)
        check_start_overlaps(sc, cfg.robot.radius, cfg.physics.ball_radius)
        self.robot_names = sc.robot_names()
        self.robot_teams = tuple(r.team for r in sc.robots)
        self.possible_agents = list(sc.external_names())
        self.agents: list[str] = []
        self._index = {name: i for i, name in enumerate(self.robot_names)}
        self.control_dt = cfg.physics.control_dt
        self.time_limit = sc.time_limit if sc.time_limit is not None else cfg.task.time_limit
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
        for j, beh in enumerate(self._human_behaviours):
            beh.reset(j, state, self._rng(_HUMAN, j))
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
        rows = stacked_commands(actions, live, cfg.robot)
        dt = self.control_dt
        n = len(self.robot_names)
        cmd = agent_commands(rows, idx, n)
        apply_robot_behaviours(cmd, self._robot_behaviours, state, self._percepts, dt)
        if self._human_behaviours:
            world.command_humans(*human_commands(self._human_behaviours, state, dt))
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
        bodies, bvel, _ = self._bodies_cache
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
