"""The noisy perception model: pose estimate + detections, one :class:`Percept` per robot."""

from __future__ import annotations

from numbers import Real
from typing import Any

import numpy as np

from soccer_env.perception.config import PerceptionConfig
from soccer_env.perception.detection import BLOCK, NO_SHADOW, DetectionModel, Detections
from soccer_env.perception.pose import PoseEstimator
from soccer_env.state import Percept, WorldState


class NoisyPerception:
    """Bipedal pose noise, limited FOV, occlusion, misses, ghosts, flicker and track memory.

    Implements :class:`~soccer_env.perception.base.Perception`. See
    :mod:`soccer_env.perception.pose` and :mod:`soccer_env.perception.detection` for the model.
    All randomness comes from the generator passed to :meth:`reset`.

    With ``config.ball_known`` the percepts' ball comes from a :class:`BallModel` instead of the
    camera (whose ball detections still run, so the detection stream is unchanged).

    After each :meth:`perceive`, :attr:`last` holds the step's raw :class:`Detections`,
    :attr:`last_fresh` (per robot, a bool per obstacle row: detected this step, ghosts included)
    and :attr:`last_pose_error` (the undelayed (n_r, 3) pose error added this step); these are
    the camera's diagnostics for tests and privileged learning (``ball_known`` leaves them as
    they are), not part of the percept.

    :param config: the noise model.
    :param dt: control period (s); rates (1/s) and the memory (s) are converted with it.
    """

    def __init__(self, config: PerceptionConfig | None = None, *, dt: float) -> None:
        if not (isinstance(dt, Real) and not isinstance(dt, bool) and dt > 0.0 and np.isfinite(dt)):
            raise ValueError(f"perception dt: must be a finite number > 0 s, got {dt!r}")
        self.config: PerceptionConfig = config if config is not None else PerceptionConfig()
        self.dt = float(dt)
        self._pose: PoseEstimator = PoseEstimator(self.config, self.dt)
        self._det: DetectionModel = DetectionModel(self.config, self.dt)
        self._rng: np.random.Generator | None = None
        self._last: Detections | None = None
        self._stepped: bool = False  # perceive has run (then self._last None means: not built yet)
        self._fresh_rows: list[np.ndarray] | None = []
        self._known: BallModel | None = None

    @property
    def last(self) -> Detections | None:
        """The last step's raw :class:`Detections` (None before any); built on first access."""
        if self._last is None and self._stepped:
            self._last = self._det.detections()
        return self._last

    @property
    def camera(self) -> tuple[float, float]:
        """(full field of view [rad], detection range [m]) of the configured camera."""
        return (self.config.fov, self.config.max_range)

    @property
    def last_pose_error(self) -> np.ndarray | None:
        """The undelayed (n_r, 3) pose error added at the last step (None before any)."""
        return self._pose.last_error() if self._stepped else None

    @property
    def last_fresh(self) -> list[np.ndarray]:
        """Per robot, a bool per row of its last percept's obstacles: detected at that step
        (ghosts included), not remembered. Built on first access (a diagnostic)."""
        if self._fresh_rows is None:
            det, cuts = self.last, self._cuts
            assert det is not None  # _fresh_rows is None only after a perceive
            fresh_all = det.fresh[det.report]
            rows = []
            for i in range(len(cuts) - 1):
                fresh = fresh_all[cuts[i] : cuts[i + 1]]
                if det.ghosts and (g := det.ghosts[i].shape[0]):
                    fresh = np.concatenate([fresh, np.ones(g, dtype=bool)])
                rows.append(fresh)
            self._fresh_rows = rows
        return self._fresh_rows

    def reset(self, state: WorldState, rng: np.random.Generator) -> None:
        self._rng = rng
        # Separate streams so adding a ghost does not shift every later pose draw. The
        # ball_known stream is a third child, spawned only when used: the first two (and so the
        # poses and detections) are the same with and without it.
        known = self.config.ball_known
        try:
            pose_rng, det_rng, *rest = rng.spawn(3 if known else 2)
        except (AttributeError, TypeError, ValueError):  # no spawn(), or no SeedSequence
            pose_rng = det_rng = rng
            rest = [rng]
        n_r, n_h = state.n_robots, state.n_humans
        n_b = n_r + n_h
        self._pose.reset(n_r, pose_rng)
        self._det.reset(n_r, n_b, det_rng)
        self._known = BallModel(self.config.detection_noise, n_r, rest[0]) if known else None
        self._shape = (n_r, n_h)
        # Per-step buffers (internal only: nothing handed out points into them).
        self._targets = np.empty(n_b + 1, dtype=complex)  # robots, humans, ball
        self._bvel = np.zeros(n_b + 1, dtype=complex)  # the ball's entry stays 0 (never read)
        self._make_views()
        self._radius_src: tuple[np.ndarray, np.ndarray] | None = None
        # Column (body row) of every cell of the flattened (n_r, n_b + 1) detection grid.
        self._cols = np.tile(np.arange(n_b + 1), n_r)
        self._ball_cells = np.arange(n_r) * (n_b + 1) + n_b  # flat cells of the ball column

    def _make_views(self) -> None:
        # Float (x, y) views of the complex buffers, written by perceive.
        self._targets_xy = self._targets.view(float).reshape(-1, 2)
        self._bvel_xy = self._bvel.view(float).reshape(-1, 2)

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d.pop("_targets_xy", None)  # views do not survive pickling: rebuilt on load
        d.pop("_bvel_xy", None)
        return d

    def __setstate__(self, d: dict[str, Any]) -> None:
        self.__dict__.update(d)
        if "_targets" in d:
            self._make_views()

    def _radii(self, state: WorldState) -> tuple[np.ndarray, np.ndarray]:
        """Body radii with a trailing 0 for the ball column, and the (n_r, n_b + 1) squared
        radii of the targets as occluders (the ball: :data:`NO_SHADOW`), cached while the
        state's radius arrays are the same objects (the world shares its read-only ones
        between snapshots)."""
        src = self._radius_src
        if src is None or src[0] is not state.robot_radius or src[1] is not state.human_radius:
            self._radius_src = (state.robot_radius, state.human_radius)
            radius = np.concatenate([state.robot_radius, state.human_radius]).astype(float)
            r2 = np.append(radius * radius, NO_SHADOW)
            self._r2 = np.tile(r2, (self._shape[0], 1))
            self._radius = np.append(radius, 0.0)
        return self._radius, self._r2

    def perceive(self, state: WorldState) -> list[Percept]:
        if self._rng is None:
            raise RuntimeError("NoisyPerception.perceive called before reset")
        n_r, n_h = self._shape
        if state.n_robots != n_r or state.n_humans != n_h:
            # The body set changed mid-episode: restart the per-pair state rather than misindex.
            self.reset(state, self._rng)
            n_r, n_h = self._shape
        n_b = n_r + n_h
        pose = state.robot_pose
        est, vel, heading, rot_est = self._pose.step(state.time, pose, state.robot_velocity)
        txy, bxy = self._targets_xy, self._bvel_xy
        txy[:n_r] = pose[:, :2]
        bxy[:n_r] = state.robot_velocity[:, :2]
        radius, r2 = self._radii(state)
        active = None
        if n_h:
            txy[n_r:n_b] = state.human_position
            bxy[n_r:n_b] = state.human_velocity
            h_active = state.human_active
            if not np.logical_and.reduce(h_active):  # .all() without its Python wrapper
                active = np.concatenate([np.ones(n_r, dtype=bool), h_active.astype(bool)])
                r2 = np.where(np.append(active, True), r2, NO_SHADOW)
        txy[n_b] = state.ball_position
        grid = self._det.step(
            state.time,
            self._targets,
            heading.conj()[:, None],
            est,
            rot_est[:, None],
            radius,
            r2,
            active,
            self._bvel,
        )
        self._last = None  # Detections are built on demand (a diagnostic)
        self._stepped = True
        # Gather every robot's reported cells of the detection grid at once (flat indices,
        # row-major: robot by robot), then hand out contiguous slices (one gather, not n_r).
        report = grid.report
        cells = report.reshape(-1).nonzero()[0]
        m = cells.shape[0]
        rows = np.empty((m, 3))
        position = grid.position
        # (take without an axis indexes the flattened, C-contiguous grid arrays)
        rows[:, :2] = position.take(cells).view(float).reshape(m, 2)
        rows[:, 2] = grid.radius.take(cells)
        vrows = grid.velocity.take(cells).view(float).reshape(m, 2)
        ids_all = self._cols.take(cells)
        age_all = grid.age.take(cells)
        ball_cells = self._ball_cells
        balls = position.take(ball_cells).view(float).reshape(n_r, 2)  # NaN if never seen
        visible = grid.seen.take(ball_cells).tolist()
        ages = grid.age.take(ball_cells).tolist()
        if self._known is not None:  # a shared ball model replaces the camera's ball
            balls = self._known.step(state.ball_position)
            visible, ages = [True] * n_r, [0.0] * n_r
        ghosts = grid.ghosts
        out: list[Percept] = []
        cuts = [0]
        a = 0
        for i, count in enumerate(np.add.reduce(report, axis=1).tolist()):  # rows per robot
            b = a + count
            cuts.append(b)
            obstacles, ovel, ids, oage = rows[a:b], vrows[a:b], ids_all[a:b], age_all[a:b]
            a = b
            if ghosts and (g := ghosts[i].shape[0]):
                obstacles = np.concatenate([obstacles, ghosts[i]])
                ovel = np.concatenate([ovel, np.zeros((g, 2))])
                ids = np.concatenate([ids, np.full(g, -1)])
                oage = np.concatenate([oage, np.zeros(g)])
            out.append(
                Percept(est[i], vel[i], balls[i], visible[i], ages[i], obstacles, ovel, ids, oage)
            )
        self._cuts = cuts
        self._fresh_rows = None
        return out


class BallModel:
    """A shared team ball model (``PerceptionConfig.ball_known``): every robot gets the true ball
    position plus isotropic Gaussian noise of std ``noise`` per axis, drawn per robot and step.

    The noise is drawn :data:`BLOCK` steps at a time from its own generator.
    """

    def __init__(self, noise: float, n_robots: int, rng: np.random.Generator) -> None:
        self.noise = noise
        self.n_r = n_robots
        self.rng = rng
        self._k = BLOCK  # next row of the current block; BLOCK = exhausted

    def step(self, ball_position: np.ndarray) -> np.ndarray:
        """(n_r, 2) ball estimates (a new array) for a true ball at ``ball_position``."""
        if self.noise <= 0.0:
            return np.tile(ball_position, (self.n_r, 1))
        if self._k >= BLOCK:
            self._z = self.noise * self.rng.standard_normal((BLOCK, self.n_r, 2))
            self._k = 0
        k = self._k
        self._k = k + 1
        return self._z[k] + ball_position
