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

Issue 12: by default the search is active and occlusion-aware (``search="active"``,
``search_occlusion``), the reference is the speed profile (``TrajectoryConfig(speed_profile=
True)``) capped near bodies and on the last stretch to a contested ball (``contest_distance``);
``BaselineConfig(**OLD_BASELINE)`` is the baseline before it, bit-identically. Options, off:
caps earlier for moving bodies (``moving_lookahead``), a range-dependent margin
(``margin_per_m``), a constant-velocity memory of bodies out of view (``memory_predict``,
``memory_moving``), constant-velocity circles for moving bodies (``predict_horizon``). Its second
pass (docs/baseline.md): a ball seen rolling out of view is looked for where it rolled
(``ball_predict``), a ball covered by keep-out circles is approached from its free side
(``free_side``), a search turn near a body is tracked by the cf-MPC (``spin_guard``), and a fresh
plan on another route round a body replaces the current one only when clearly cheaper
(``switch_cost``). The goal choice lives in :mod:`agents.baseline.goal`, the reference timing in
:mod:`agents.baseline.reference`.

Options, off by default (measured worse): after a contact the robot feels (its collision
reward), a back-off goal or grown circles at hand (``bump_retreat``,
:mod:`agents.baseline.bump`). Never raises inside
:meth:`act`: a planner exception, an MPC ``FAILED`` status or a non-finite command give the safe
fallback (the MPC's own shifted-previous-inputs fallback, else a stop)."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from agents.base import Controller, structured_info
from agents.baseline.actions import ActionMapper
from agents.baseline.bump import BumpGuard
from agents.baseline.config import BaselineConfig
from agents.baseline.drawing import HORIZON, KEEP_OUT, NEW_PATH, OLD_PATH, draw_plan
from agents.baseline.free_side import covered_ball_goal
from agents.baseline.goal import GoalChooser, camera_of
from agents.baseline.mpc_rows import circle_velocities, mpc_rows, row_velocities
from agents.baseline.obstacles import ObstacleConverter, ObstacleMemory, with_predicted
from agents.baseline.reference import robot_trajectory, timed_reference, turn_reference
from agents.baseline.replan import MIN_FIRST_SEGMENT, held_path, kept_path, trim_start
from agents.baseline.stats import ControllerStats
from planners.davg import DAVGPlanner
from planners.mpc import LinearMPC, MPCSolution, NonlinearMPC

__all__ = ["HORIZON", "KEEP_OUT", "NEW_PATH", "OLD_PATH", "DAVGMPCController"]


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
        self._goals = GoalChooser(cfg)
        davg = dataclasses.replace(cfg.davg, inflation=cfg.davg.inflation + cfg.plan_inflation)
        self.planner = DAVGPlanner(davg)
        self.mpc: LinearMPC | NonlinearMPC | None = None
        self._mpc_bounds: tuple[Any, Any] | None = None
        self.stats = ControllerStats()
        self._mapper = ActionMapper(None)
        self._obstacles = ObstacleConverter(
            0.3, cfg.margin, cfg.obstacle_range, cfg.margin_per_m, cfg.speed_margin
        )
        self._memory = self._make_memory(None)
        self._trajectory = robot_trajectory(cfg.trajectory, self._mapper.robot)
        self._make_search(None)
        self._bump = BumpGuard(cfg.bump_retreat, cfg.bump_distance, sideways=cfg.bump_sideways)
        self._clear_episode()

    def _make_memory(self, robot: Any) -> ObstacleMemory:
        """The obstacle memory for the env's camera (``config.camera_fov`` overrides its field
        of view)."""
        cfg = self.config
        fov, max_range = camera_of(robot, cfg.camera_fov)
        return ObstacleMemory(
            cfg.memory,
            fov,
            min(cfg.obstacle_range, max_range),
            moving_horizon=cfg.memory_moving,
            predict=cfg.memory_predict,
            stale_rows=cfg.memory_stale,
        )

    def _make_search(self, robot: Any) -> None:
        r = self._mapper.robot
        self._goals.setup(
            robot, self._trajectory.top_speed, self._trajectory.turn_rate, r.omega_max
        )

    # ------------------------------------------------------------------------------ episode
    def _clear_episode(self) -> None:
        self.path: np.ndarray | None = None  # current DAVG waypoints (m, 2)
        self.old_path: np.ndarray | None = None  # the previous plan, for the Fig. 13 view
        self.solution: MPCSolution | None = None
        self.keep_out = np.zeros((0, 3))
        self._path_goal: np.ndarray | None = None
        self._path_time = -np.inf
        self._path_status = "ok"
        self._goals.reset()
        self._last_vx = 0.0  # m/s, forward speed commanded on the last tick
        self._side_goal: np.ndarray | None = None  # the last free-side goal at a covered ball
        self._keep_vel: np.ndarray | None = None  # velocities of keep_out's circles, or None
        self._memory.reset()
        self._bump.reset()

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """New episode: limits, radius and camera (for the obstacle memory) from
        ``info["robot"]``; the MPC is reused (reset) when
        the limits are unchanged, rebuilt otherwise. The baseline is deterministic: ``seed`` is
        unused."""
        cfg = self.config
        robot = structured_info(info, "the DAVG + cf-MPC baseline").get("robot")
        self._mapper = ActionMapper(robot)
        r = self._mapper.robot
        self._obstacles = ObstacleConverter(
            r.radius, cfg.margin, cfg.obstacle_range, cfg.margin_per_m, cfg.speed_margin
        )
        self._memory = self._make_memory(robot)
        self._trajectory = robot_trajectory(cfg.trajectory, r)
        self._make_search(robot)
        bounds = (self._mapper.u_min, self._mapper.u_max)
        if self.mpc is None or bounds != self._mpc_bounds:
            mpc_cfg = dataclasses.replace(cfg.mpc_config, u_min=bounds[0], u_max=bounds[1])
            if cfg.moving_circles > 0.0:
                mpc_cfg = dataclasses.replace(mpc_cfg, velocity_horizon=cfg.moving_circles)
            cls = LinearMPC if cfg.mpc_kind == "linear" else NonlinearMPC
            self.mpc = cls(mpc_cfg)
            self._mpc_bounds = bounds
        else:
            self.mpc.reset()
        self.stats = ControllerStats()
        self._clear_episode()

    # ------------------------------------------------------------------------------ control
    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """One control tick; never raises (see the module docstring; :meth:`reset` rejects info
        that is not the env's structured ``info_mode="full"`` info)."""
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
            point = self._goals.pattern_point(pose, now)
            if point is None:
                return self._spin(cfg.search_omega)
        t0 = time.perf_counter()
        bodies = self._memory(
            est["obstacles"], pose, now, est.get("obstacle_velocity"), est.get("obstacle_age")
        )
        mem, r = self._memory, self._mapper.robot
        planned_bodies, speeds = with_predicted(
            bodies, mem.speeds, mem.velocities, cfg.predict_horizon
        )
        keep_out = self._obstacles(planned_bodies, pose, speeds)
        self.keep_out = keep_out
        self._keep_vel = self._circle_velocities(bodies, planned_bodies)
        back = self._bump(info, pose, bodies, r.radius, self._last_vx, now, mem.velocities)
        if cfg.bump_margin > 0.0:  # grow the circles at hand instead of a back-off goal
            keep_out = self.keep_out = self._bump.grown(keep_out, pose, cfg.bump_margin, now)
            back = None
        goal: np.ndarray | None
        if point is not None:
            goal = point
        else:
            goal, omega, searching = self._goals.choose(pose, info, bodies, keep_out, now)
            st.searching += searching
            if goal is None and back is None:  # turn on the spot to look
                return self._guarded_spin(omega, pose, keep_out)
        at_ball = self._goals.is_ball
        if back is not None:  # a contact was felt: step away from the body first
            goal, at_ball = back, False
        assert goal is not None
        ball = goal
        if at_ball and cfg.free_side:
            goal = self._free_side(pose, goal, keep_out)
        t1 = time.perf_counter()
        waypoints = self._waypoints(pose, goal, keep_out, now)
        t2 = time.perf_counter()
        mc = mpc.config
        ref = timed_reference(
            pose,
            waypoints,
            keep_out,
            cfg,
            self._trajectory,
            mc.dt,
            mc.horizon,
            self._last_vx,
            self._obstacles.speeds,
            at_ball,
            None if ball is goal else ball,
        )
        t3 = time.perf_counter()
        sol = self._solve_mpc(pose, ref, keep_out)
        t4 = time.perf_counter()
        self.solution = sol
        if not sol.ok:
            st.mpc_failures += 1
        u = sol.u[0]
        if not np.all(np.isfinite(u)):  # cannot happen with the MPC's contract; stay safe anyway
            st.mpc_failures += 1
            u = np.zeros(3)
        # Kick only at the ball: while searching, ``goal`` is a search point.
        kick = cfg.kick and at_ball and float(np.hypot(*(ball - pose[:2]))) < r.radius + 0.3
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

    def _free_side(self, pose: np.ndarray, ball: np.ndarray, keep_out: np.ndarray) -> np.ndarray:
        """The ball, or when a keep-out circle covers it the nearest point of its free side
        (:mod:`agents.baseline.free_side`): within ``robot radius + ball radius + free_side_gap``
        of it and outside the planner's polygons."""
        cfg = self.config
        speeds = self._obstacles.speeds if cfg.free_side_wait else None
        reach = self._mapper.robot.radius + cfg.free_side_gap
        point = covered_ball_goal(
            ball, pose, keep_out, self.planner.config, reach, self._side_goal, speeds
        )
        self._side_goal = point
        return ball if point is None else point

    def _guarded_spin(self, omega: float, pose: np.ndarray, keep_out: np.ndarray) -> np.ndarray:
        """A search turn on the spot at ``omega`` [rad/s]; with a keep-out boundary within
        ``spin_guard`` the turn is the cf-MPC's reference (stand here, heading ramping at
        ``omega``), so the constraints step the robot away from a body walking into it rather
        than it turning blind (on ``crowded_ball`` opponents ran into a turning robot)."""
        guard = self.config.spin_guard
        if guard <= 0 or not len(keep_out):
            return self._spin(omega)
        gap = np.hypot(keep_out[:, 0] - pose[0], keep_out[:, 1] - pose[1]) - keep_out[:, 2]
        if gap.min() >= guard:
            return self._spin(omega)
        assert self.mpc is not None
        mc = self.mpc.config
        ref = turn_reference(pose, omega, mc.dt, mc.horizon)
        sol = self._solve_mpc(pose, ref, keep_out)
        u = sol.u[0]
        if not sol.ok or not np.all(np.isfinite(u)):
            self.stats.mpc_failures += 1
            return self._spin(omega)
        self.solution = sol
        self._last_vx = float(u[0])
        return self._mapper(float(u[0]), float(u[1]), float(u[2]))

    def _circle_velocities(self, bodies: np.ndarray, planned: np.ndarray) -> np.ndarray | None:
        """Velocities of this tick's keep-out circles for the cf-MPC (``moving_circles``)."""
        if self.config.moving_circles <= 0.0:
            return None
        return circle_velocities(self._memory.velocities, bodies, planned, self._obstacles.kept)

    def _solve_mpc(self, pose: np.ndarray, ref: Any, keep_out: np.ndarray) -> MPCSolution:
        """The cf-MPC on ``ref`` with the keep-out rows (and their velocities when moving)."""
        assert self.mpc is not None
        rows = self._with_walls(pose, keep_out)
        vel = row_velocities(self._keep_vel, len(rows))  # keep-out circles', then walls' 0
        if vel is None:  # the paper's fixed circles (and any MPC with the 4-argument solve)
            return self.mpc.solve(pose, ref.x, ref.u, rows)
        return self.mpc.solve(pose, ref.x, ref.u, rows, vel)

    def _with_walls(self, pose: np.ndarray, keep_out: np.ndarray) -> np.ndarray:
        """The cf-MPC's keep-out rows (:func:`agents.baseline.mpc_rows.mpc_rows`)."""
        return mpc_rows(pose, keep_out, self.config, self._mapper.robot.radius)

    def _spin(self, omega: float) -> np.ndarray:
        self.solution = None  # no horizon this tick: do not draw the last one
        self._last_vx = 0.0
        return self._mapper(0.0, 0.0, omega)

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
        waypoints = trim_start(path.waypoints, MIN_FIRST_SEGMENT)
        status = path.status
        st = self.stats
        st.replans += 1
        st.planner_status[status] = st.planner_status.get(status, 0) + 1
        if self.path is not None and cfg.switch_cost > 0 and status != "unreachable":
            held = held_path(
                self.path,
                self._path_status,
                waypoints,
                pose,
                goal,
                keep_out,
                self.planner.config.turn_weight,
                cfg.switch_cost,
                cfg.deviation_tolerance,
                cfg.margin,
            )
            if held is not None:  # keep the route: the fresh one is not better enough
                waypoints, status = held, self._path_status
        self.old_path, self.path = self.path, waypoints
        self._path_goal = goal.copy()
        self._path_time = now
        self._path_status = status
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
        return kept_path(self.path, self._path_status, pose, keep_out, cfg.deviation_tolerance)

    # ------------------------------------------------------------------------------ drawing
    def draw(self, overlay: Any) -> None:
        """The Fig. 13 view (:func:`agents.baseline.drawing.draw_plan`)."""
        horizon = None if self.solution is None else self.solution.x
        draw_plan(overlay, self.old_path, self.path, horizon, self.keep_out)

    def episode_stats(self) -> dict[str, Any]:
        """Counters (deterministic) and mean stage times in ms (wall clock) of this episode."""
        return {"counts": self.stats.counts(), "timing_ms": self.stats.mean_ms()}
