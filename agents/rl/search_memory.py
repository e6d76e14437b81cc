"""Search memory for a policy that must find a ball it cannot see (issue 13's third memory arm,
beside frame stacking and an LSTM): where the robot has already looked this episode, and for
how long the ball has been out of sight, appended to the env's observation.

The features are computed from the observation alone (the robot's own pose estimate and the
"ball detected" flag), so training (:class:`SearchMemoryWrapper`) and inference
(:class:`agents.rl.policy.SB3Controller`) run the same code on the same inputs, whatever the
env's ``info`` holds. The camera model (field of view, range) is the training perception
preset's; occlusion is ignored (a cell in the view cone counts as looked at).

``SIZE`` = 10 entries, each in [0, 1]:

- ``search_unseen_0`` .. ``_7``: the share of pitch cells (0.5 m grid) not yet inside the view
  cone this episode, per 45 deg sector of the robot's body frame (sector 0 straight ahead, then
  counter-clockwise); a sector without cells (the robot at a line, facing out) reads 0;
- ``search_time_unseen``: seconds since the ball was last detected (or since the episode began)
  / :data:`HORIZON` s, capped at 1 (the env's own ``ball_age`` saturates at 5 s);
- ``search_ball_ever_seen``: 1 once the ball has been detected this episode.

Optional training shaping (``TrainConfig.search_bonus``, :class:`SearchMemoryWrapper`'s
``bonus``): until the ball is first detected, each step earns ``bonus`` x the share of the
pitch's cells that entered the view cone for the first time (at most ``bonus`` per episode), as
the extra reward term ``info["rewards"]["search"]``. The evaluation env and the metrics never
get it.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np

N_SECTORS = 8
SIZE = N_SECTORS + 2
FIELDS = (*(f"search_unseen_{k}" for k in range(N_SECTORS)), "search_time_unseen",
          "search_ball_ever_seen")  # fmt: skip
HORIZON = 40.0  # s: the benchmark's episode time limit
CELL = 0.5  # m, grid pitch of the seen map


class SearchMemory:
    """The per-episode memory behind the features (see the module docstring).

    :param half_extent: the observation's position scales (m): pose_x = x / half_extent[0], ...
    :param pose_index: indices of pose_x, pose_y, cos_heading, sin_heading, ball_visible.
    """

    def __init__(
        self,
        half_extent: tuple[float, float] = (7.0, 4.5),
        fov: float = math.radians(90.0),
        max_range: float = 7.0,
        dt: float = 0.05,
        pose_index: tuple[int, int, int, int, int] = (0, 1, 2, 3, 9),
    ) -> None:
        hx, hy = (float(v) for v in half_extent)
        if not (hx > 0 and hy > 0 and 0 < fov <= 2 * math.pi and max_range > 0 and dt > 0):
            raise ValueError(
                "SearchMemory needs half_extent > 0 m, fov in (0, 2 pi], max_range > 0 m and "
                f"dt > 0 s; got {half_extent}, {fov}, {max_range}, {dt}"
            )
        xs = np.arange(-hx + CELL / 2, hx, CELL)
        ys = np.arange(-hy + CELL / 2, hy, CELL)
        gx, gy = np.meshgrid(xs, ys)
        self._cells = np.stack([gx.ravel(), gy.ravel()], axis=1)
        self._half = (hx, hy)
        self._half_fov = fov / 2
        self._range = float(max_range)
        self._dt = float(dt)
        self._idx = pose_index
        self._seen = np.zeros(len(self._cells), dtype=bool)
        self._unseen_time = 0.0
        self._ever = False
        self.new_share = 0.0  # share of all cells first seen by the last update()

    @classmethod
    def for_training(cls, perception: Any, n_obs_bodies: int = 6) -> SearchMemory:
        """The memory for a TrainConfig's perception preset and the env's default geometry."""
        from agents.rl.envs import HEAD_FIELDS, observation_signature
        from soccer_env.config import EnvConfig
        from soccer_env.perception import PerceptionConfig

        camera = PerceptionConfig.noise_free() if perception is None else perception
        if isinstance(camera, str):
            camera = PerceptionConfig.preset(camera)
        sig = observation_signature(n_obs_bodies=n_obs_bodies)
        hx, hy = sig["scales"]["position"]
        names = ("pose_x", "pose_y", "cos_heading", "sin_heading", "ball_visible")
        index = tuple(HEAD_FIELDS.index(n) for n in names)
        dt = EnvConfig().physics.control_dt
        return cls((hx, hy), camera.fov, camera.max_range, dt, index)  # type: ignore[arg-type]

    @property
    def ever_seen(self) -> bool:
        """Whether the ball has been detected this episode (up to the last update)."""
        return self._ever

    def reset(self) -> None:
        self._seen[:] = False
        self._unseen_time = 0.0
        self._ever = False
        self.new_share = 0.0

    def update(self, obs: np.ndarray) -> np.ndarray:
        """Add this step's view to the memory; the features, float32 ``(SIZE,)``."""
        ix, iy, ic, is_, iv = self._idx
        x, y = float(obs[ix]) * self._half[0], float(obs[iy]) * self._half[1]
        heading = math.atan2(float(obs[is_]), float(obs[ic]))
        d = self._cells - (x, y)
        dist = np.hypot(d[:, 0], d[:, 1])
        bearing = np.mod(np.arctan2(d[:, 1], d[:, 0]) - heading + math.pi, 2 * math.pi) - math.pi
        before = int(np.count_nonzero(self._seen))
        self._seen |= (dist <= self._range) & (np.abs(bearing) <= self._half_fov)
        self.new_share = (int(np.count_nonzero(self._seen)) - before) / len(self._seen)
        if obs[iv] > 0.5:
            self._unseen_time, self._ever = 0.0, True
        else:
            self._unseen_time += self._dt
        sector = np.floor((bearing + math.pi / N_SECTORS) / (2 * math.pi / N_SECTORS)).astype(int)
        sector %= N_SECTORS
        total = np.bincount(sector, minlength=N_SECTORS)
        unseen = np.bincount(sector, weights=~self._seen, minlength=N_SECTORS)
        share = np.divide(unseen, total, out=np.zeros(N_SECTORS), where=total > 0)
        tail = [min(self._unseen_time / HORIZON, 1.0), float(self._ever)]
        return np.concatenate([share, tail]).astype(np.float32)


class SearchMemoryWrapper(gymnasium.Wrapper):
    """Appends :class:`SearchMemory`'s features to a flat Box observation; with ``bonus`` > 0,
    adds the search shaping term (module docstring) to the reward."""

    def __init__(self, env: gymnasium.Env, memory: SearchMemory, bonus: float = 0.0) -> None:
        super().__init__(env)
        if not (isinstance(bonus, (int, float)) and 0.0 <= bonus <= 1e3):
            raise ValueError(f"bonus must be in [0, 1e3], got {bonus!r}")
        self.bonus = float(bonus)
        space = env.observation_space
        if not isinstance(space, gymnasium.spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"SearchMemoryWrapper needs a flat Box observation, got {space}")
        self.memory = memory
        low = np.concatenate([space.low, np.zeros(SIZE)]).astype(space.dtype)
        high = np.concatenate([space.high, np.ones(SIZE)]).astype(space.dtype)
        self.observation_space = gymnasium.spaces.Box(low, high, dtype=space.dtype)

    def _extend(self, obs: np.ndarray) -> np.ndarray:
        return np.concatenate([obs, self.memory.update(obs)]).astype(obs.dtype)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.memory.reset()
        return self._extend(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, term, trunc, info = self.env.step(action)
        searching = not self.memory.ever_seen
        extended = self._extend(obs)
        if self.bonus and searching:
            # the view of this step counts while the ball is unseen up to (and on) first sight
            extra = self.bonus * self.memory.new_share
            reward = float(reward) + extra
            if isinstance(info.get("rewards"), dict):
                info["rewards"] = {**info["rewards"], "search": extra}
        return extended, float(reward), term, trunc, info
