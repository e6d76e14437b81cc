"""Environment construction for training: scenario presets, a per-episode scenario mixture,
vectorisation (DummyVecEnv / SubprocVecEnv), observation normalisation, and the observation-layout
signature saved with every model.

Training presets (``TrainConfig.scenario``) are built here from the env's public scenario API:

- ``rl_interceptor``: ``gotoball_default``'s layout (robot in its own half, ball ahead, two people
  standing in midfield) plus one scripted red opponent (``TrainConfig.opponent``, by default the
  adversarial ``interceptor`` that steps into the robot's path to the ball).
- ``rl_chasers``: an interceptor and a ball chaser racing for the ball, one person standing.
- ``rl_crowd``: four people standing, one referee walking across midfield, a marker on the robot.
- ``rl_mix``: one of the three above, drawn per episode (the default, so the policy sees open and
  crowded pitches, blocking and racing opponents).

- ``generalisation`` / ``generalisation:fam1,fam2``: a new instance of the benchmark's families
  every episode, from the ``train`` split (the evaluation env: ``validation``), see
  :mod:`agents.rl.family_env`.

Any other name is looked up in the env's scenario library (``soccer_env.scenarios``).
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium
import numpy as np
from gymnasium.core import RenderFrame
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import (
    DummyVecEnv,
    SubprocVecEnv,
    VecEnv,
    VecFrameStack,
    VecNormalize,
)

import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from agents.rl.config import TrainConfig
from soccer_env.config import make_config
from soccer_env.envs import observation as obs_layout
from soccer_env.scenarios import HumanSpec, RobotSpec, Scenario, get_scenario, red_opponent

#: version of the signature format below (bump when its fields change)
SIGNATURE_VERSION = 1
#: entries of the observation vector before / after the K body slots, as documented in
#: ``soccer_env/envs/observation.py`` (the env's observation version is the gym id's ``-v0``)
HEAD_FIELDS = (
    "pose_x", "pose_y", "cos_heading", "sin_heading", "vx_body", "vy_body", "omega",
    "ball_dx", "ball_dy", "ball_visible", "ball_age",
)  # fmt: skip
BODY_FIELDS = ("dx", "dy", "radius", "dvx", "dvy", "mask")
TAIL_FIELDS = ("target_dx", "target_dy", "team", "time_left")

_OWN_HALF = (-6.0, -2.0, -3.5, 3.5)
_BALL_AHEAD = (-1.0, 5.0, -3.0, 3.0)
_MIDFIELD = (-2.0, 2.0, -3.5, 3.5)
PRESETS = ("rl_interceptor", "rl_chasers", "rl_crowd", "rl_mix")


def _opponent(behaviour: str, tier: str, target: str = "blue_0") -> RobotSpec:
    return red_opponent(behaviour, tier, target)


def preset_scenarios(name: str, opponent: str = "interceptor", tier: str = "medium") -> list:
    """The scenario(s) of a training preset (a list: ``rl_mix`` has several)."""
    blue = RobotSpec(team="blue", region=_OWN_HALF)
    people = [HumanSpec(region=_MIDFIELD, radius=0.3) for _ in range(2)]
    interceptor = Scenario(
        name="rl_interceptor",
        robots=(blue, _opponent(opponent, tier)),
        humans=tuple(people),
        ball_region=_BALL_AHEAD,
        description="gotoball_default plus an adversarial opponent",
    )
    chasers = Scenario(
        name="rl_chasers",
        robots=(blue, _opponent("interceptor", tier), _opponent("ball_chaser", tier)),
        humans=(HumanSpec(region=_MIDFIELD, radius=0.35),),
        ball_region=_BALL_AHEAD,
        description="an interceptor and a ball chaser",
    )
    walk = [[-1.0, 3.5], [2.0, 0.0], [-1.0, -3.5]]
    crowd = Scenario(
        name="rl_crowd",
        robots=(blue, _opponent("marker", tier)),
        humans=(
            *(HumanSpec(region=(-4.0, 4.0, -3.5, 3.5), radius=0.35) for _ in range(4)),
            HumanSpec(
                position=(-1.0, 3.5),
                radius=0.3,
                behaviour="referee",
                params={"waypoints": walk, "speed": 1.0},
            ),
        ),
        ball_region=_BALL_AHEAD,
        description="crowded midfield, a walking referee, a marker",
    )
    table = {"rl_interceptor": [interceptor], "rl_chasers": [chasers], "rl_crowd": [crowd]}
    table["rl_mix"] = [interceptor, chasers, crowd]
    if name in table:
        return table[name]
    return [get_scenario(name)]


class ScenarioMixture(gymnasium.Env):
    """A single-agent soccer env that draws its scenario per episode from a list.

    Every scenario's env has the same spaces (they depend only on the env config), so a policy
    sees one env. The draw and each episode's env seed come from this env's ``np_random``, so a
    seeded mixture replays exactly. ``set_stage`` (used by the curriculum) swaps the opponent tier
    and the perception preset; it takes effect at the next reset.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(
        self,
        env_id: str,
        scenarios: list[Scenario],
        perception: Any = None,
        tier: str | None = None,
        n_obs_bodies: int = 6,
        render_mode: str | None = None,
        time_limit: float | None = None,
        task: dict[str, Any] | None = None,
    ) -> None:
        if not scenarios:
            raise ValueError("scenarios must list at least one scenario")
        self.env_id = env_id
        self.base_scenarios = list(scenarios)
        self.n_obs_bodies = n_obs_bodies
        self.render_mode = render_mode
        self.time_limit = time_limit
        # Env ``task`` overrides (collision penalty, ...); ``time_limit`` is one of them.
        self.task = dict(task or {})
        if time_limit is not None:
            self.task["time_limit"] = time_limit
        self._perception = perception
        self._tier = tier
        self._envs: dict[int, gymnasium.Env] = {}
        self._current: gymnasium.Env | None = None
        probe = self._env(0)
        self.observation_space = probe.observation_space
        self.action_space = probe.action_space

    def _env(self, i: int) -> gymnasium.Env:
        if i not in self._envs:
            sc = self.base_scenarios[i]
            if self._tier is not None:
                sc = sc.with_tier(self._tier)
            task: dict[str, Any] = {"task": dict(self.task)} if self.task else {}
            self._envs[i] = gymnasium.make(
                self.env_id,
                scenario=sc,
                perception=self._perception,
                n_obs_bodies=self.n_obs_bodies,
                render_mode=self.render_mode,
                info_mode="full",  # episode_metrics at the end (is_success, callbacks)
                **task,
            ).unwrapped
        return self._envs[i]

    def set_stage(self, tier: str | None = None, perception: Any = "keep") -> None:
        """Change the opponents' tier and/or the perception preset from the next episode on."""
        if tier is not None:
            self._tier = tier
        if perception != "keep":
            self._perception = perception
        for env in self._envs.values():
            env.close()
        self._envs.clear()

    def stage(self) -> dict[str, Any]:
        return {"tier": self._tier, "perception": self._perception}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        i = int(self.np_random.integers(len(self.base_scenarios)))
        self._current = self._env(i)
        obs, info = self._current.reset(seed=int(self.np_random.integers(2**31 - 1)))
        return obs, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._current is None:
            raise RuntimeError("call reset() before step()")
        obs, rew, term, trunc, info = self._current.step(action)
        if term or trunc:
            em = info.get("episode_metrics")
            if em is not None:
                info["is_success"] = bool(em["success"])  # read by SB3's EvalCallback
        return obs, float(rew), bool(term), bool(trunc), info

    def render(self) -> RenderFrame | list[RenderFrame] | None:  # whatever env_id's env renders
        return None if self._current is None else self._current.render()

    def close(self) -> None:
        for env in self._envs.values():
            env.close()


def make_single_env(
    cfg: TrainConfig, render_mode: str | None = None, *, eval_env: bool = False
) -> gymnasium.Env:
    """One training env for ``cfg`` (not vectorised, not normalised). With ``scenario =
    "generalisation[:families]"`` a :class:`~agents.rl.family_env.FamilyMixture` on the
    ``train`` split, or on ``validation`` for the evaluation env (``eval_env``). With
    ``cfg.search_memory`` the observation gains :mod:`agents.rl.search_memory`'s features."""
    env = _base_env(cfg, render_mode, eval_env=eval_env)
    if cfg.search_memory:
        from agents.rl.search_memory import SearchMemory, SearchMemoryWrapper

        memory = SearchMemory.for_training(cfg.perception, cfg.n_obs_bodies)
        env = SearchMemoryWrapper(env, memory, bonus=0.0 if eval_env else cfg.search_bonus)
    return env


def _base_env(
    cfg: TrainConfig, render_mode: str | None, *, eval_env: bool, scenario: str | None = None
) -> gymnasium.Env:
    from agents.rl.family_env import FamilyMixture, parse_families
    from agents.rl.mixed_env import SceneMixture, parse_mixture

    scenario = cfg.scenario if scenario is None else scenario
    mixture = parse_mixture(scenario)
    if mixture is not None:
        fams, preset, share = mixture
        first = _base_env(cfg, render_mode, eval_env=eval_env, scenario=fams)
        second = _base_env(cfg, render_mode, eval_env=eval_env, scenario=preset)
        return SceneMixture(first, second, share)
    families = parse_families(scenario)
    if families is not None:
        return FamilyMixture(
            cfg.env_id,
            families,
            split="validation" if eval_env else "train",
            perception=cfg.perception,
            tier=None,
            n_obs_bodies=cfg.n_obs_bodies,
            render_mode=render_mode,
            task=cfg.task_overrides(),
        )
    return ScenarioMixture(
        cfg.env_id,
        preset_scenarios(scenario, cfg.opponent, cfg.opponent_tier),
        perception=cfg.perception,
        tier=cfg.opponent_tier,
        n_obs_bodies=cfg.n_obs_bodies,
        render_mode=render_mode,
        task=cfg.task_overrides(),
    )


def _worker(cfg: TrainConfig, seed: int, eval_env: bool = False) -> Any:
    def init() -> gymnasium.Env:
        import torch

        torch.set_num_threads(1)  # one core per worker: the machine is shared
        env = Monitor(make_single_env(cfg, eval_env=eval_env), info_keywords=("is_success",))
        env.reset(seed=seed)
        env.action_space.seed(seed)
        return env

    return init


def make_vec_env(cfg: TrainConfig, *, eval_env: bool = False) -> VecEnv:
    """The vectorised (and, if ``cfg.norm_obs``, normalised) training or evaluation env.

    Training copies are seeded ``seed + rank``; the eval env (one copy in-process, so its
    episodes are replayable) from ``eval_seed``. The eval normaliser does not update its
    statistics; SB3's EvalCallback copies them from the training env before each evaluation.

    With ``cfg.frame_stack = k > 1`` the policy sees the last k observations (SB3's
    :class:`VecFrameStack`: oldest first, newest last, the older slots zero at an episode start).
    For ppo and recurrent_ppo the stack goes on top of the normaliser, so it stacks *normalised*
    frames, each with the one-frame statistics (``vecnormalize.pkl`` keeps one frame's shape).
    For sac it goes below, see :func:`stacks_raw_frames`.
    """
    if cfg.multiagent:
        from agents.rl.multiagent import make_shared_vec_env

        venv: VecEnv = make_shared_vec_env(cfg, eval_env=eval_env)
    elif eval_env:
        venv = DummyVecEnv([_worker(cfg, cfg.eval_seed, eval_env=True)])
    else:
        fns = [_worker(cfg, cfg.seed + rank) for rank in range(cfg.n_envs)]
        if cfg.vec_env == "subproc" and cfg.n_envs > 1:
            venv = SubprocVecEnv(fns, start_method="fork" if os.name == "posix" else "spawn")
        else:
            venv = DummyVecEnv(fns)
    # The eval env is wrapped whenever the training env is: EvalCallback syncs the two wrapper
    # stacks level by level.
    raw_stack = cfg.frame_stack > 1 and stacks_raw_frames(cfg.algo)
    if raw_stack:
        venv = VecFrameStack(venv, n_stack=cfg.frame_stack)
    if cfg.norm_obs or cfg.norm_reward:
        venv = VecNormalize(
            venv,
            training=not eval_env,
            norm_obs=cfg.norm_obs,
            norm_reward=cfg.norm_reward and not eval_env and cfg.algo in ("ppo", "recurrent_ppo"),
            clip_obs=10.0,
            gamma=cfg.gamma,
        )
    if cfg.frame_stack > 1 and not raw_stack:  # the eval env gets the same wrapper stack
        venv = VecFrameStack(venv, n_stack=cfg.frame_stack)
    venv.seed(cfg.eval_seed if eval_env else cfg.seed)
    return venv


def stacks_raw_frames(algo: str) -> bool:
    """Whether frame stacking sits *below* VecNormalize for ``algo`` (stacked raw frames,
    normalised with statistics of the stacked shape, k x one frame's) rather than above it.

    True for sac: SB3's off-policy algorithms put VecNormalize's *original* observations in the
    replay buffer (renormalised at sampling), and those must have the policy's input shape;
    with the stack above the normaliser they are single frames and the first transition fails
    to store (SB3 issue #693, whose suggested fix is this order). The zero padding of an
    episode start is then zero before normalisation. ppo / recurrent_ppo stack normalised frames.
    """
    return algo == "sac"


# -- observation-layout signature --------------------------------------------------------------


def observation_signature(
    env_id: str = "soccer_env/GoToBall-v0", n_obs_bodies: int = 6, **env_kwargs: Any
) -> dict[str, Any]:
    """What a policy's input means: shape, the env's documented field layout and scales.

    Built from the env's public observation module for a given config, so a model trained with
    another K, other field or robot scales, or another env version is caught at load time.
    """
    config = make_config(None, n_obs_bodies=n_obs_bodies, **env_kwargs)
    builder = obs_layout.ObservationBuilder(config)
    k = config.n_obs_bodies
    fields = [*HEAD_FIELDS]
    fields += [f"body{j}_{name}" for j in range(k) for name in BODY_FIELDS]
    fields += TAIL_FIELDS
    if len(fields) != builder.size:  # the env changed its layout under this module
        raise RuntimeError(
            f"agents.rl.envs field table ({len(fields)}) disagrees with the env's observation "
            f"size ({builder.size}); update HEAD_FIELDS/BODY_FIELDS/TAIL_FIELDS"
        )
    version = env_id.rsplit("-", 1)[-1]
    return {
        "signature_version": SIGNATURE_VERSION,
        "env_version": f"soccer_env observation {version}",
        "shape": [builder.size],
        "n_obs_bodies": k,
        "fields": fields,
        "scales": {
            "position": [round(1.0 / s, 9) for s in builder.pos_scale],
            "range": round(1.0 / builder.inv_range, 9),
            "velocity": [round(1.0 / s, 9) for s in builder.vel_scale],
            "ball_age": obs_layout.BALL_AGE_SCALE,
            "radius": obs_layout.RADIUS_SCALE,
            "rel_speed": obs_layout.REL_SPEED_SCALE,
        },
    }


def signature_mismatch(saved: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """Human-readable differences between two observation signatures (empty: compatible)."""
    out = []
    for key in ("env_version", "shape", "n_obs_bodies", "scales", "fields"):
        a, b = saved.get(key), current.get(key)
        if a != b:
            if key == "fields" and isinstance(a, list) and isinstance(b, list):
                diff = [(i, x, y) for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y]
                if diff:
                    i, x, y = diff[0]
                    detail = f"entry {i} is {x!r} in the model, {y!r} in the env"
                else:
                    detail = "one is a prefix of the other"
                out.append(f"fields: {detail} (model {len(a)}, env {len(b)} entries)")
            else:
                out.append(f"{key}: model {a!r}, env {b!r}")
    return out


__all__ = [
    "PRESETS",
    "ScenarioMixture",
    "make_single_env",
    "make_vec_env",
    "observation_signature",
    "preset_scenarios",
    "signature_mismatch",
    "stacks_raw_frames",
]
