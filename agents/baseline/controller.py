"""The paper's pipeline as a :class:`~agents.base.Controller`: perceived bodies -> DAVG path ->
timed reference -> cf-MPC (linear or nonlinear) -> env action.

Only ``info["estimate"]`` (the robot's noisy pose and detections), ``info["target"]`` (the
estimated ball) and ``info["robot"]`` (radius, limits and camera) are read; never ``info["truth"]``.

Replanning: ``every_tick`` by default, as in the paper (DAVG runs inside its 400 Hz loop): it is
stateless (a flickering detection changes one plan, not a cached one), reacts to a sudden obstacle
on the next tick, and its worst-case tick is the same as the alternative's replan tick anyway.
``on_invalidation`` keeps the path while the goal has not moved, the robot is near it, the
remaining segments stay clear of the current keep-out circles and the plan is younger than
``max_path_age``; it replans on ~10% of ticks and cuts the amortised tick by about 2.5x
(``scripts/benchmark.py controller``), with the same collisions and time-to-ball on 48 paired
episodes of the default scenarios. DAVG dominates the tick (~70% with 8 obstacles).

Bodies that left the 90 degree camera view are remembered for a few seconds
(:class:`~agents.baseline.obstacles.ObstacleMemory`): without it every collision the baseline had in
the env was with a body beside it that the camera no longer saw.

The single-formulation property of cf-MPC holds here by construction: when noise puts the
estimate inside a keep-out circle, DAVG exits through the nearest vertex in the heading direction
and the MPC's slack absorbs the violated rows, so no mode switch happens and the command moves
continuously with the estimate (``tests/agents/test_baseline.py`` sweeps the estimate across a
circle boundary and bounds the command's change per step).

Never raises inside :meth:`act`: a planner exception, an MPC ``FAILED`` status or a non-finite
command give the safe fallback (the MPC's own shifted-previous-inputs fallback, else a stop).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.base import Controller
from agents.baseline.actions import ActionMapper
from agents.baseline.active_search import ActiveSearch, LostBall, SearchParams
from agents.baseline.config import BaselineConfig
from agents.baseline.obstacles import ObstacleConverter, ObstacleMemory
from agents.baseline.replan import project_on_polyline, segments_clear
from agents.baseline.search import SearchPattern
from agents.baseline.seen_map import SeenMap
from planners.davg import DAVGPlanner
from planners.mpc import LinearMPC, MPCSolution, NonlinearMPC
from planners.trajectory import TrajectoryConfig, sample_path
from soccer_env.config import FieldConfig
from soccer_env.perception import PerceptionConfig

# A first segment shorter than this (the robot standing on a polygon vertex) has an arbitrary
# direction; the timed reference would turn in place toward it on every replan and the robot
# could chase that turn forever. Dropping the vertex cuts the corner by at most this much [m].
MIN_FIRST_SEGMENT = 0.15
# (full field of view [rad], range [m]) assumed when info["robot"] has no "camera": the
# perception's default camera.
DEFAULT_CAMERA = (PerceptionConfig().fov, PerceptionConfig().max_range)

STAGES = ("obstacles", "davg", "trajectory", "mpc", "total")

# Fig. 13's colours: red for the new path, blue for the old one; the MPC horizon in yellow.
NEW_PATH = (230, 40, 40)
OLD_PATH = (60, 110, 255)
HORIZON = (255, 220, 0)
KEEP_OUT = (255, 140, 0)


@dataclass
class ControllerStats:
    """Per-episode counters (deterministic) and stage timings (wall clock) of the baseline."""

    ticks: int = 0
    replans: int = 0
    searching: int = 0  # ticks spent searching for a ball not in view (or never seen: pattern)
    mpc_failures: int = 0
    errors: int = 0  # exceptions caught in act (fallback used)
    last_error: str | None = None
    planner_status: dict[str, int] = field(default_factory=dict)
    time_s: dict[str, float] = field(default_factory=lambda: dict.fromkeys(STAGES, 0.0))
    timed_ticks: int = 0  # ticks that ran the whole pipeline

    def counts(self) -> dict[str, Any]:
        return {
            "ticks": self.ticks,
            "replans": self.replans,
            "searching": self.searching,
            "mpc_failures": self.mpc_failures,
            "errors": self.errors,
            "last_error": self.last_error,
            "planner_status": dict(sorted(self.planner_status.items())),
        }

    def mean_ms(self) -> dict[str, float]:
        n = max(1, self.timed_ticks)
        return {k: 1e3 * v / n for k, v in self.time_s.items()}


class DAVGMPCController(Controller):
    """DAVG + trajectory + cf-MPC baseline (the paper's planner, sections II-III).

    :param config: a :class:`BaselineConfig`; keyword overrides of its fields are accepted too,
        e.g. ``DAVGMPCController(mpc_kind="nonlinear", replan="on_invalidation")``.
    """

    def __init__(self, config: BaselineConfig | None = None, **overrides: Any) -> None:
        cfg = BaselineConfig() if config is None else config
        if not isinstance(cfg, BaselineConfig):
            raise ValueError(f"config must be a BaselineConfig, got {type(cfg).__name__}")
        if overrides:
            names = {f.name for f in dataclasses.fields(BaselineConfig)}
            bad = sorted(set(overrides) - names)
            if bad:
                raise ValueError(f"unknown baseline option {bad[0]!r}; valid: {sorted(names)}")
            cfg = dataclasses.replace(cfg, **overrides)
        self.config = cfg
        self._search = SearchPattern(cfg.search_points, cfg.search_omega)
        davg = dataclasses.replace(cfg.davg, inflation=cfg.davg.inflation + cfg.plan_inflation)
        self.planner = DAVGPlanner(davg)
        self.mpc: LinearMPC | NonlinearMPC | None = None
        self._mpc_bounds: tuple[Any, Any] | None = None
        self.stats = ControllerStats()
        self._mapper = ActionMapper(None)
        self._obstacles = ObstacleConverter(0.3, cfg.margin, cfg.obstacle_range)
        self._memory = self._make_memory(None)
        self._trajectory = self._robot_trajectory()
        self._make_search(None)
        self._clear_episode()

    def _camera(self, robot: Any) -> tuple[float, float]:
        """(full field of view [rad], range [m]) of the env's camera (``info["robot"]["camera"]``;
        the perception's default camera when the info has none); ``config.camera_fov``
        overrides the field of view."""
        camera = robot.get("camera") if isinstance(robot, dict) else None
        fov, max_range = DEFAULT_CAMERA
        if isinstance(camera, dict):
            fov = float(camera.get("fov", fov))
            max_range = float(camera.get("max_range", max_range))
        if self.config.camera_fov is not None:
            fov = self.config.camera_fov
        return fov, max_range

    def _make_memory(self, robot: Any) -> ObstacleMemory:
        """The obstacle memory for the env's camera (see :meth:`_camera`)."""
        cfg = self.config
        fov, max_range = self._camera(robot)
        return ObstacleMemory(cfg.memory, fov, min(cfg.obstacle_range, max_range))

    def _robot_trajectory(self) -> TrajectoryConfig:
        """``config.trajectory`` with the profile's speed, acceleration and lateral speed within
        the robot's ``vx_max``, ``ax_max`` and ``vy_max``."""
        t, r = self.config.trajectory, self._mapper.robot
        return dataclasses.replace(
            t,
            max_speed=min(t.max_speed, r.vx_max),
            max_accel=min(t.max_accel, r.ax_max),
            lateral_speed=min(t.lateral_speed, r.vy_max),
        )

    def _make_search(self, robot: Any) -> None:
        """The active search and lost-ball check for the env's camera and the robot's limits:
        cells count as looked at inside the camera's view shrunk by ``search_edge`` per side
        and ``search_range_margin``."""
        cfg = self.config
        fov, max_range = self._camera(robot)
        fov = max(1e-3, fov - 2.0 * cfg.search_edge)
        view_range = max(0.1, max_range - cfg.search_range_margin)
        r = self._mapper.robot
        field = FieldConfig()
        seen = SeenMap(
            field.length, field.width, cfg.search_cell, fov, view_range, cfg.search_looks
        )
        params = SearchParams(
            speed=self._trajectory.top_speed,
            walk_turn_rate=min(r.omega_max, self._trajectory.turn_rate),
            turn_rate=min(r.omega_max, cfg.search_turn_rate or r.omega_max),
            spacing=cfg.search_spacing,
            n_headings=cfg.search_headings,
            overhead=cfg.search_overhead,
            hysteresis=cfg.search_hysteresis,
            period=cfg.search_period,
        )
        key = (fov, view_range, params)
        if getattr(self, "_search_key", None) != key:  # the candidate views cost ~10 ms to build
            self._active = ActiveSearch(seen, params)
            self._search_key = key
        self._lost = LostBall(fov, view_range, cfg.search_looks)

    # ------------------------------------------------------------------------------ episode
    def _clear_episode(self) -> None:
        self.path: np.ndarray | None = None  # current DAVG waypoints (m, 2)
        self.old_path: np.ndarray | None = None  # the previous plan, for the Fig. 13 view
        self.solution: MPCSolution | None = None
        self.keep_out = np.zeros((0, 3))
        self._path_goal: np.ndarray | None = None
        self._path_time = -np.inf
        self._path_status = "ok"
        self._search.reset()
        self._active.reset()
        self._lost.reset()
        self._searching = False  # active: a search is under way (its map is current)
        self._goal_is_ball = False
        self._last_vx = 0.0  # m/s, forward speed commanded on the last tick
        self._memory.reset()

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """New episode: limits, radius and camera (for the obstacle memory) from
        ``info["robot"]``; the MPC is reused (reset) when
        the limits are unchanged, rebuilt otherwise. The baseline is deterministic: ``seed`` is
        unused."""
        cfg = self.config
        robot = info.get("robot") if isinstance(info, dict) else None
        self._mapper = ActionMapper(robot)
        r = self._mapper.robot
        self._obstacles = ObstacleConverter(r.radius, cfg.margin, cfg.obstacle_range)
        self._memory = self._make_memory(robot)
        self._trajectory = self._robot_trajectory()
        self._make_search(robot)
        bounds = (self._mapper.u_min, self._mapper.u_max)
        if self.mpc is None or bounds != self._mpc_bounds:
            mpc_cfg = dataclasses.replace(cfg.mpc_config, u_min=bounds[0], u_max=bounds[1])
            cls = LinearMPC if cfg.mpc_kind == "linear" else NonlinearMPC
            self.mpc = cls(mpc_cfg)
            self._mpc_bounds = bounds
        else:
            self.mpc.reset()
        self.stats = ControllerStats()
        self._clear_episode()

    # ------------------------------------------------------------------------------ control
    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """One control tick; never raises (see the module docstring)."""
        self.stats.ticks += 1
        try:
            if self.mpc is None:  # act without reset: set up from this info
                self.reset(None, info)
                self.stats.ticks += 1
            return self._act(info)
        except Exception as exc:  # the loop must survive anything the pipeline does
            self.stats.errors += 1
            self.stats.last_error = f"{type(exc).__name__}: {exc}"
            return self._mapper(0.0, 0.0, 0.0)

    def _act(self, info: dict[str, Any]) -> np.ndarray:
        cfg, st = self.config, self.stats
        mpc = self.mpc
        assert mpc is not None
        est = info["estimate"]
        pose = np.asarray(est["pose"], dtype=float)
        now = float(info.get("time", 0.0))
        point = None
        if cfg.search == "pattern" and info.get("target") is None:
            # The original behaviour, step for step: the pattern decides before the obstacles
            # are updated, and a turn on the spot skips the obstacle memory.
            st.searching += 1
            point = self._search.step(pose, now)
            if point is None:
                return self._spin(cfg.search_omega)
        t0 = time.perf_counter()
        bodies = self._memory(est["obstacles"], pose, now, est.get("obstacle_velocity"))
        keep_out = self._obstacles(bodies, pose)
        self.keep_out = keep_out
        if point is not None:
            goal, self._goal_is_ball = point, False
        else:
            goal, omega = self._goal(pose, info, bodies, keep_out, now)
            if goal is None:  # turn on the spot to look
                return self._spin(omega)
        at_ball = self._goal_is_ball
        t1 = time.perf_counter()
        waypoints = self._waypoints(pose, goal, keep_out, now)
        t2 = time.perf_counter()
        ref = self._reference(pose, est, waypoints, keep_out)
        t3 = time.perf_counter()
        sol = mpc.solve(pose, ref.x, ref.u, keep_out)
        t4 = time.perf_counter()
        self.solution = sol
        if not sol.ok:
            st.mpc_failures += 1
        u = sol.u[0]
        if not np.all(np.isfinite(u)):  # cannot happen with the MPC's contract; stay safe anyway
            st.mpc_failures += 1
            u = np.zeros(3)
        # Kick only at the ball: while searching, ``goal`` is a search point.
        kick = (
            cfg.kick
            and at_ball
            and float(np.hypot(*(goal - pose[:2]))) < self._mapper.robot.radius + 0.3
        )
        self._last_vx = float(u[0])
        action = self._mapper(float(u[0]), float(u[1]), float(u[2]), kick)
        t5 = time.perf_counter()
        ts = st.time_s
        ts["obstacles"] += t1 - t0
        ts["davg"] += t2 - t1
        ts["trajectory"] += t3 - t2
        ts["mpc"] += t4 - t3
        ts["total"] += t5 - t0
        st.timed_ticks += 1
        return action

    def _spin(self, omega: float) -> np.ndarray:
        self.solution = None  # no horizon this tick: do not draw the last one
        self._last_vx = 0.0
        return self._mapper(0.0, 0.0, omega)

    def _reference(
        self, pose: np.ndarray, est: dict[str, Any], waypoints: np.ndarray, keep_out: np.ndarray
    ) -> Any:
        """The timed reference over the MPC horizon; with the speed profile it starts at the
        last commanded forward speed and is capped near bodies (``near_speed`` at a waypoint
        on a keep-out boundary, rising linearly to no cap ``near_distance`` away from it)."""
        cfg, traj = self.config, self._trajectory
        mc = self.mpc.config  # type: ignore[union-attr]
        if not traj.speed_profile:
            return sample_path(waypoints, float(pose[2]), mc.dt, mc.horizon, traj)
        # The last commanded forward speed, not the estimate: noise-free and deterministic, and
        # the env's acceleration limit makes the robot follow it within a tick or two.
        v0 = self._last_vx
        caps = None
        if len(keep_out) and cfg.near_speed < traj.max_speed:
            d = np.hypot(
                waypoints[:, None, 0] - keep_out[None, :, 0],
                waypoints[:, None, 1] - keep_out[None, :, 1],
            )
            clear = np.clip((d - keep_out[None, :, 2]).min(axis=1) / cfg.near_distance, 0, 1)
            caps = cfg.near_speed + (traj.max_speed - cfg.near_speed) * clear
            caps[clear >= 1.0] = np.inf
        return sample_path(
            waypoints, float(pose[2]), mc.dt, mc.horizon, traj, start_speed=v0, speed_limits=caps
        )

    def _goal(
        self,
        pose: np.ndarray,
        info: dict[str, Any],
        bodies: np.ndarray,
        keep_out: np.ndarray,
        now: float,
    ) -> tuple[np.ndarray | None, float]:
        """Where to walk (``(xy, 0)``), or a turn on the spot (``(None, omega)``): the ball
        estimate, else the search's next view. ``bodies`` (perceived and remembered) are the
        occluders of the seen map and the lost-ball check."""
        cfg, st = self.config, self.stats
        est = info["estimate"]
        target = info.get("target")
        self._goal_is_ball = False
        if cfg.search == "pattern":  # (a never-seen ball is handled in _act)
            self._goal_is_ball = True
            return np.asarray(target, dtype=float)[:2], 0.0
        visible = bool(est.get("ball_visible", target is not None))
        if target is not None and not self._lost.update(target, visible, pose, bodies):
            self._searching = False
            self._goal_is_ball = True
            return np.asarray(target, dtype=float)[:2], 0.0
        if not self._searching:  # a new search (first, or the ball has moved): a fresh map
            self._active.reset()
            self._searching = True
        st.searching += 1
        return self._active.step(pose, now, bodies, keep_out)

    def _waypoints(
        self, pose: np.ndarray, goal: np.ndarray, keep_out: np.ndarray, now: float
    ) -> np.ndarray:
        """The path to track from ``pose``: a fresh DAVG plan, or (``on_invalidation``) the kept
        plan re-anchored at the robot when it is still valid."""
        cfg = self.config
        if cfg.replan == "on_invalidation" and self.path is not None:
            kept = self._still_valid(pose, goal, keep_out, now)
            if kept is not None:
                return kept
        path = self.planner.plan(pose, goal, keep_out)
        waypoints = _trim_start(path.waypoints, MIN_FIRST_SEGMENT)
        st = self.stats
        st.replans += 1
        st.planner_status[path.status] = st.planner_status.get(path.status, 0) + 1
        self.old_path, self.path = self.path, waypoints
        self._path_goal = goal.copy()
        self._path_time = now
        self._path_status = path.status
        return waypoints

    def _still_valid(
        self, pose: np.ndarray, goal: np.ndarray, keep_out: np.ndarray, now: float
    ) -> np.ndarray | None:
        cfg = self.config
        assert self.path is not None and self._path_goal is not None
        if self._path_status == "unreachable" or now - self._path_time >= cfg.max_path_age:
            return None
        if np.hypot(*(goal - self._path_goal)) > cfg.goal_tolerance:
            return None
        dist, seg = project_on_polyline(pose[:2], self.path)
        if dist > cfg.deviation_tolerance:
            return None
        rest = _trim_start(np.vstack((pose[:2], self.path[seg + 1 :])), MIN_FIRST_SEGMENT)
        # A goal inside a keep-out circle is entered by the last segment on purpose (Fig. 5).
        checked = rest[:-1] if self._path_status.endswith("goal_inside") else rest
        if not segments_clear(checked, keep_out):
            return None
        return rest

    # ------------------------------------------------------------------------------ drawing
    def draw(self, overlay: Any) -> None:
        """The Fig. 13 view: old path (blue), new path (red), MPC horizon (yellow), keep-out
        circles (orange). Draws on top of what the overlay holds; the caller clears it."""
        if self.old_path is not None and len(self.old_path) >= 2:
            overlay.polyline(self.old_path, color=OLD_PATH, width=2)
            overlay.circles(self.old_path, 0.05, color=OLD_PATH)
        if self.path is not None and len(self.path) >= 2:
            overlay.polyline(self.path, color=NEW_PATH, width=3)
            overlay.circles(self.path, 0.06, color=NEW_PATH)
        if self.solution is not None:
            overlay.polyline(self.solution.x[:, :2], color=HORIZON, width=2)
            overlay.circles(self.solution.x[:, :2], 0.03, color=HORIZON)
        if len(self.keep_out):
            overlay.circles(self.keep_out[:, :2], self.keep_out[:, 2], color=KEEP_OUT)

    def episode_stats(self) -> dict[str, Any]:
        """Counters (deterministic) and mean stage times in ms (wall clock) of this episode."""
        return {"counts": self.stats.counts(), "timing_ms": self.stats.mean_ms()}


def _trim_start(waypoints: np.ndarray, min_length: float) -> np.ndarray:
    """Drop the vertices (never the goal) closer than ``min_length`` to the start."""
    w = waypoints
    while len(w) > 2 and (w[1, 0] - w[0, 0]) ** 2 + (w[1, 1] - w[0, 1]) ** 2 < min_length**2:
        w = np.vstack((w[:1], w[2:]))
    return w
