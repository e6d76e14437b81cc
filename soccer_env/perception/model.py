"""The noisy perception model: pose estimate + detections, one :class:`Percept` per robot."""

from __future__ import annotations

from numbers import Real

import numpy as np

from soccer_env.perception.config import PerceptionConfig
from soccer_env.perception.detection import DetectionModel, Detections
from soccer_env.perception.pose import PoseEstimator
from soccer_env.state import Percept, WorldState


class NoisyPerception:
    """Bipedal pose noise, limited FOV, occlusion, misses, ghosts, flicker and track memory.

    Implements :class:`~soccer_env.perception.base.Perception`. See
    :mod:`soccer_env.perception.pose` and :mod:`soccer_env.perception.detection` for the model.
    All randomness comes from the generator passed to :meth:`reset`.

    After each :meth:`perceive`, :attr:`last` holds the step's raw :class:`Detections`,
    :attr:`last_fresh` (per robot, a bool per obstacle row: detected this step, ghosts included)
    and :attr:`last_pose_error` (the undelayed (n_r, 3) pose error added this step); these are
    diagnostics for tests and privileged learning, not part of the percept.

    :param config: the noise model.
    :param dt: control period (s); rates (1/s) and the memory (s) are converted with it.
    """

    def __init__(self, config: PerceptionConfig | None = None, *, dt: float) -> None:
        if not (isinstance(dt, Real) and not isinstance(dt, bool) and dt > 0.0 and np.isfinite(dt)):
            raise ValueError(f"perception dt: must be a finite number > 0 s, got {dt!r}")
        self.config = config if config is not None else PerceptionConfig()
        self.dt = float(dt)
        self._pose = PoseEstimator(self.config, self.dt)
        self._det = DetectionModel(self.config, self.dt)
        self._rng: np.random.Generator | None = None
        self.last: Detections | None = None
        self.last_fresh: list[np.ndarray] = []
        self.last_pose_error: np.ndarray | None = None

    def reset(self, state: WorldState, rng: np.random.Generator) -> None:
        self._rng = rng
        # Separate streams so adding a ghost does not shift every later pose draw.
        try:
            pose_rng, det_rng = rng.spawn(2)
        except (TypeError, ValueError):  # a bit generator without a SeedSequence
            pose_rng = det_rng = rng
        self._pose.reset(state.n_robots, pose_rng)
        self._det.reset(state.n_robots, state.n_robots + state.n_humans, det_rng)
        self._shape = (state.n_robots, state.n_humans)

    def perceive(self, state: WorldState) -> list[Percept]:
        if self._rng is None:
            raise RuntimeError("NoisyPerception.perceive called before reset")
        if (state.n_robots, state.n_humans) != self._shape:
            # The body set changed mid-episode: restart the per-pair state rather than misindex.
            self.reset(state, self._rng)
        est, vel, err = self._pose.step(state.time, state.robot_pose, state.robot_velocity)
        det = self._det.step(
            state.time,
            state.robot_pose,
            est,
            state.bodies(),
            state.body_velocities(),
            state.body_active(),
            state.ball_position,
        )
        self.last = det
        self.last_pose_error = err
        # Gather every robot's reported rows at once, then hand out contiguous slices (views):
        # per-robot fancy indexing would cost more than the whole detection model.
        mask = det.report
        rows = np.empty((int(mask.sum()), 3))
        rows[:, 0] = det.position.real[mask]
        rows[:, 1] = det.position.imag[mask]
        rows[:, 2] = det.radius[mask]
        vrows = np.empty((rows.shape[0], 2))
        vrows[:, 0] = det.velocity.real[mask]
        vrows[:, 1] = det.velocity.imag[mask]
        ids_all = np.nonzero(mask)[1]
        fresh_all = det.fresh[mask]
        cuts = [0, *np.cumsum(mask.sum(axis=1)).tolist()]
        visible = det.ball_visible.tolist()
        ages = det.ball_age.tolist()
        out: list[Percept] = []
        fresh_rows: list[np.ndarray] = []
        for i in range(state.n_robots):
            a, b = cuts[i], cuts[i + 1]
            obstacles, ovel, ids, fresh = rows[a:b], vrows[a:b], ids_all[a:b], fresh_all[a:b]
            ghosts = det.ghosts[i]
            g = ghosts.shape[0]
            if g:
                obstacles = np.concatenate([obstacles, ghosts])
                ovel = np.concatenate([ovel, np.zeros((g, 2))])
                ids = np.concatenate([ids, np.full(g, -1)])
                fresh = np.concatenate([fresh, np.ones(g, dtype=bool)])
            fresh_rows.append(fresh)
            out.append(
                Percept(
                    pose=est[i],
                    velocity=vel[i],
                    ball=det.ball[i],
                    ball_visible=visible[i],
                    ball_age=ages[i],
                    obstacles=obstacles,
                    obstacle_velocity=ovel,
                    obstacle_ids=ids,
                )
            )
        self.last_fresh = fresh_rows
        return out
