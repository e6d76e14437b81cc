"""Parameter sharing over the PettingZoo parallel env: several blue robots, one policy.

A small native SB3 :class:`VecEnv` (not SuperSuit): SuperSuit is not installed in this project's
environment, and what it would give (``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``)
is ~150 lines here with two things SuperSuit does not do for us: the go-to-ball task ends per
agent (a robot at the ball stops while its team-mates go on), handled with SuperSuit-style
"black death" slots; and the per-episode ``info["episode_metrics"]`` of every robot is passed
through so the evaluation callback logs collisions and time-to-ball per robot.

Each of ``n_envs`` parallel envs contributes ``n_agents`` slots (``blue_0 .. blue_{n-1}``), so the
VecEnv has ``n_envs * n_agents`` entries. A slot whose robot has finished while others play on is
"dead": zero observation, zero reward, ``done=True`` each step (a one-step episode the value
function learns is worth 0; its action is ignored). When every agent of an env is done the env
resets and all its slots start again. Real episode ends carry ``info["episode"]`` (return,
length), ``is_success`` and ``episode_metrics``; ``env_is_wrapped`` reports Monitor-wrapped so
SB3's ``evaluate_policy`` counts only real episodes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvStepReturn

import soccer_env
from agents.rl.config import TrainConfig
from soccer_env.envs.parallel import SoccerParallelEnv
from soccer_env.scenarios import HumanSpec, RobotSpec, Scenario, get_scenario, red_opponent


def team_scenario(n_agents: int, opponent: str = "interceptor", tier: str = "medium") -> Scenario:
    """Go-to-ball for ``n_agents`` blue robots (external), one scripted red opponent per blue
    robot (an interceptor / marker targets its own blue robot), two people in midfield."""
    if not 1 <= n_agents <= 5:
        raise ValueError(f"n_agents must be in [1, 5], got {n_agents!r}")
    blues = [RobotSpec(team="blue", region=(-6.0, -2.0, -3.5, 3.5)) for _ in range(n_agents)]
    reds = [red_opponent(opponent, tier, target=f"blue_{k}") for k in range(n_agents)]
    return Scenario(
        name=f"rl_team{n_agents}",
        robots=(*blues, *reds),
        humans=tuple(HumanSpec(region=(-2.0, 2.0, -3.5, 3.5), radius=0.3) for _ in range(2)),
        ball_region=(-1.0, 5.0, -3.0, 3.0),
        description="team go-to-ball against scripted opponents",
    )


def match_scenario(n_agents: int, opponent: str, tier: str) -> Scenario:
    """``match_default`` with the blue robots external and the red ones scripted."""
    sc = get_scenario("match_default")
    names = sc.robot_names()
    blues = [n for n in names if n.startswith("blue_")]
    if n_agents > len(blues):
        raise ValueError(f"n_agents must be <= {len(blues)} for match_default, got {n_agents}")
    table = {}
    for n in names:
        if n.startswith("red_"):
            params: dict[str, Any] = {"tier": tier}
            if opponent in ("interceptor", "marker"):
                params["target"] = "blue_0"
            table[n] = (opponent, params)
        elif n not in blues[:n_agents]:
            table[n] = ("ball_chaser", {"tier": tier})
    return sc.with_behaviours(table)


class SharedPolicyVecEnv(VecEnv):
    """``n_envs`` parallel soccer envs x ``agents`` as one SB3 VecEnv (parameter sharing).

    :param make_env: builds one :class:`SoccerParallelEnv`; called again after ``set_stage``.
    :param n_envs: parallel env copies (stepped in this process).
    :param agents: the agents the shared policy controls (the others must not be external).
    """

    def __init__(
        self,
        make_env: Callable[[dict[str, Any]], SoccerParallelEnv],
        n_envs: int,
        agents: Sequence[str],
        stage: dict[str, Any] | None = None,
    ) -> None:
        self.make_env = make_env
        self.agents = list(agents)
        self.stage_kw: dict[str, Any] = dict(stage or {})
        self.envs = [make_env(self.stage_kw) for _ in range(n_envs)]
        for env in self.envs:
            if set(env.possible_agents) != set(self.agents):
                raise ValueError(
                    f"the env's external agents {env.possible_agents} must be exactly {self.agents}"
                )
        self.render_mode = None
        par = self.envs[0]
        super().__init__(
            n_envs * len(self.agents),
            par.observation_space(self.agents[0]),
            par.action_space(self.agents[0]),
        )
        obs_shape = self.observation_space.shape
        assert obs_shape is not None  # the soccer env's observation space is a Box
        self._dim = int(np.prod(obs_shape))
        self._rebuild = [False] * n_envs
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)

    # -- helpers --------------------------------------------------------------------------------

    def _slot(self, e: int, k: int) -> int:
        return e * len(self.agents) + k

    def _reset_env(self, e: int, obs_out: np.ndarray) -> None:
        if self._rebuild[e]:
            self.envs[e].close()
            self.envs[e] = self.make_env(self.stage_kw)
            self._rebuild[e] = False
        seed = self._seeds[self._slot(e, 0)]
        obs, infos = self.envs[e].reset(seed=seed)
        for k, a in enumerate(self.agents):
            s = self._slot(e, k)
            self._seeds[s] = None
            obs_out[s] = obs[a]
            self.reset_infos[s] = infos[a]
            self._returns[s] = 0.0
            self._lengths[s] = 0

    # -- VecEnv API -----------------------------------------------------------------------------

    def reset(self) -> np.ndarray:
        out = np.zeros((self.num_envs, self._dim), dtype=np.float32)
        for e in range(len(self.envs)):
            self._reset_env(e, out)
        return out

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async first"
        n = self.num_envs
        obs_out = np.zeros((n, self._dim), dtype=np.float32)
        rews = np.zeros(n, dtype=np.float32)
        dones = np.ones(n, dtype=bool)  # dead slots stay done
        infos: list[dict[str, Any]] = [{"dead": True} for _ in range(n)]
        for e, env in enumerate(self.envs):
            live = [a for a in self.agents if a in env.agents]
            acts = {a: self._actions[self._slot(e, self.agents.index(a))] for a in live}
            obs, rew, term, trunc, inf = env.step(acts)
            for a in live:
                s = self._slot(e, self.agents.index(a))
                r = float(rew[a])
                self._returns[s] += r
                self._lengths[s] += 1
                rews[s] = r
                end = bool(term[a] or trunc[a])
                dones[s] = end
                info = dict(inf[a])
                obs_out[s] = obs[a]
                if end:
                    info["terminal_observation"] = obs[a].copy()
                    info["TimeLimit.truncated"] = bool(trunc[a] and not term[a])
                    info["episode"] = {"r": self._returns[s], "l": int(self._lengths[s])}
                    em = info.get("episode_metrics")
                    if em is not None:
                        info["is_success"] = bool(em["success"])
                infos[s] = info
            if not env.agents:
                self._reset_env(e, obs_out)  # all done: every slot starts a new episode
        self._actions = None
        return obs_out, rews, dones, infos

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        na = len(self.agents)
        return [getattr(self.envs[i // na], attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        na = len(self.agents)
        for i in self._indices(indices):
            setattr(self.envs[i // na], attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kw: Any
    ) -> list[Any]:
        if method_name == "set_stage":  # the curriculum: rebuild each env at its next reset
            self.set_stage(*method_args, **kw)
            return [None] * len(self._indices(indices))
        na = len(self.agents)
        return [
            getattr(self.envs[i // na], method_name)(*method_args, **kw)
            for i in self._indices(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        # Episode statistics are reported like Monitor's (only on real episode ends).
        from stable_baselines3.common.monitor import Monitor

        return [wrapper_class is Monitor for _ in self._indices(indices)]

    def set_stage(self, tier: str | None = None, perception: Any = "keep") -> None:
        if tier is not None:
            self.stage_kw["tier"] = tier
        if perception != "keep":
            self.stage_kw["perception"] = perception
        self._rebuild = [True] * len(self.envs)


def make_shared_vec_env(cfg: TrainConfig, *, eval_env: bool = False) -> SharedPolicyVecEnv:
    """The parameter-sharing VecEnv for ``cfg`` (``cfg.multiagent``): ``cfg.n_agents`` blue
    robots against scripted opponents, on the task of ``cfg.env_id``."""
    match = cfg.env_id.endswith("Match-v0")
    agents = [f"blue_{k}" for k in range(cfg.n_agents)]

    def make(stage: dict[str, Any]) -> SoccerParallelEnv:
        tier = stage.get("tier", cfg.opponent_tier)
        perception = stage.get("perception", cfg.perception)
        if match:
            sc = match_scenario(cfg.n_agents, cfg.opponent, tier)
        else:
            sc = team_scenario(cfg.n_agents, cfg.opponent, tier).with_tier(tier)
        task: dict[str, Any] = {"kind": "match" if match else "gotoball", **cfg.task_overrides()}
        return soccer_env.parallel_env(
            task=task,
            scenario=sc,
            perception=perception,
            n_obs_bodies=cfg.n_obs_bodies,
            info_mode="full",  # episode_metrics at the end (is_success, callbacks)
        )

    venv = SharedPolicyVecEnv(make, 1 if eval_env else cfg.n_envs, agents)
    venv.seed(cfg.eval_seed if eval_env else cfg.seed)
    return venv
