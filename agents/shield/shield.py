"""A predictive safety filter around any controller, on the cf-MPC's constraint set.

Each tick the wrapped controller proposes an action; the shield turns it into a body-frame
command ``u_p`` and keeps it unchanged when a stop from it exists (:mod:`.backup`). Otherwise it
solves :class:`~agents.shield.filter_qp.FilterQP`: the commands nearest ``u_p`` (first step
weighted most, the rest of the horizon free to recover) under the robot model, the speed and
acceleration limits and the LMPC's slack-relaxed tangent-plane keep-out rows, built from the same
perceived and remembered bodies as the baseline. If the filtered ``u_0`` is within
``pass_tolerance`` of ``u_p`` the proposal passes unchanged (bit-identical action).

Never raises inside :meth:`SafetyShield.act`: a solver failure (status ``FAILED``) applies the
safest (largest predicted clearance) of the proposal, a braking command and the escape (the
proposal projected out of the circles the robot is in, ``escape_push``); any other exception
brakes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.base import Controller
from agents.baseline.actions import ActionMapper
from agents.baseline.goal import camera_of
from agents.baseline.obstacles import WALL_RADIUS, ObstacleConverter, ObstacleMemory, wall_rows
from agents.shield.backup import braking, escape, min_clearance
from agents.shield.config import ShieldConfig
from agents.shield.filter_qp import FilterQP, reachable_bounds
from agents.shield.memory import TrackMemory
from planners.mpc import MPCConfig
from soccer_env.envs.actions import action_to_command
from soccer_env.sim.robot import MotionLimits, limit_acceleration

__all__ = ["SafetyShield", "ShieldStats"]

_DEFAULT_TICK = 0.05  # s, the env's default control step, until two ticks give the real one


@dataclass
class ShieldStats:
    """Per-episode counters of the shield (deterministic)."""

    ticks: int = 0
    interventions: int = 0  # ticks whose action was changed
    qp_solves: int = 0  # ticks the fast check could not pass
    qp_failures: int = 0  # QP status FAILED (fallback applied)
    errors: int = 0  # exceptions caught in act (braking applied)
    last_error: str | None = None
    change_sum: float = 0.0  # sum over changed ticks of |a_out - a_in| (normalised action)
    change_max: float = 0.0
    fallback: dict[str, int] = field(default_factory=dict)  # "proposal" / "braking" on failure

    def metrics(self) -> dict[str, Any]:
        """Intervention rate (share of ticks changed), mean command change over all ticks and
        its maximum (Euclidean norm of the (vx, vy, omega) part of the normalised action, in
        [0, 2 sqrt 3]), QP solves and failures, errors."""
        n = max(1, self.ticks)
        return {
            "ticks": self.ticks,
            "interventions": self.interventions,
            "intervention_rate": self.interventions / n,
            "command_change_mean": self.change_sum / n,
            "command_change_max": self.change_max,
            "qp_solves": self.qp_solves,
            "qp_failures": self.qp_failures,
            "errors": self.errors,
            "last_error": self.last_error,
            "fallback": dict(sorted(self.fallback.items())),
        }


class SafetyShield(Controller):
    """Wraps ``controller`` and filters its actions (see the module docstring).

    :param controller: any :class:`~agents.base.Controller`.
    :param config: a :class:`ShieldConfig` (or a dict of its fields).
    """

    def __init__(self, controller: Controller, config: ShieldConfig | dict | None = None) -> None:
        if not isinstance(controller, Controller):
            raise ValueError(f"controller must be an agents.Controller, got {controller!r}")
        if isinstance(config, dict):
            config = ShieldConfig.from_dict(config)
        cfg = ShieldConfig() if config is None else config
        if not isinstance(cfg, ShieldConfig):
            raise ValueError(f"config must be a ShieldConfig or dict, got {type(cfg).__name__}")
        self.inner = controller
        self.config = cfg
        n = cfg.horizon
        self._weights = np.full(n, cfg.recovery_weight)
        self._weights[0] = cfg.first_weight
        self.qp: FilterQP | None = None
        self._qp_bounds: tuple[Any, Any] | None = None
        self.stats = ShieldStats()
        self.status = "pass"  # last tick: pass | filtered | fallback_proposal | fallback_braking
        self._setup(None)

    # ------------------------------------------------------------------------------ episode
    def _setup(self, robot: Any) -> None:
        cfg = self.config
        self._mapper = ActionMapper(robot)
        r = self._mapper.robot
        self._limits = MotionLimits.from_config(r)
        self._umin, self._umax = self._limits.v_min, self._limits.v_max
        self._box = (self._umin, self._umax)
        self._obstacles = ObstacleConverter(
            r.radius, cfg.margin, cfg.obstacle_range, cfg.margin_per_m
        )
        fov, max_range = camera_of(robot)
        self._memory = ObstacleMemory(
            cfg.memory,
            fov,
            min(cfg.obstacle_range, max_range),
            moving_horizon=cfg.memory_moving,
            stale_rows=cfg.memory_stale,
        )
        self._tracks = TrackMemory(
            cfg.track_static_memory,
            cfg.track_moving_memory,
            cfg.track_predict,
            cfg.track_static_growth,
            cfg.track_moving_growth,
            cfg.track_max_growth,
            fov,
            min(cfg.obstacle_range, max_range),
        )
        bounds = (tuple(self._umin), tuple(self._umax))
        if self.qp is None or bounds != self._qp_bounds:
            mpc = MPCConfig(
                horizon=cfg.horizon,
                dt=cfg.dt,
                rho=cfg.rho,
                u_min=bounds[0],
                u_max=bounds[1],
                max_obstacles=cfg.max_obstacles,
                osqp_eps_abs=cfg.osqp_eps,
                osqp_eps_rel=cfg.osqp_eps,
                osqp_max_iter=cfg.osqp_max_iter,
            )
            if cfg.memory_model == "track":
                # Moving circles need planners.mpc's velocity rows (session 7); only the track
                # memory gives velocities, so the default shield does not depend on them.
                mpc = dataclasses.replace(mpc, velocity_horizon=cfg.velocity_horizon)
            self.qp = FilterQP(mpc, self._weights, np.array(cfg.axis_weight))
            self._qp_bounds = bounds
        else:
            self.qp.reset()
        self._v = np.zeros(3)  # modelled body velocity (the env's acceleration law)
        self._last_cmd = np.zeros(3)
        self._last_time: float | None = None
        self._tick = _DEFAULT_TICK
        self.keep_out = np.zeros((0, 3))
        self.keep_out_velocity: np.ndarray | None = None
        self.stats = ShieldStats()
        self.status = "pass"

    def reset(self, seed: int | None, info: dict[str, Any]) -> None:
        """New episode for the shield and the wrapped controller (which gets ``seed``; the
        shield itself is deterministic)."""
        robot = info.get("robot") if isinstance(info, dict) else None
        self._setup(robot)
        self.inner.reset(seed, info)

    # ------------------------------------------------------------------------------ control
    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        """The wrapped controller's action, filtered; never raises."""
        st = self.stats
        st.ticks += 1
        try:
            raw = self.inner.act(observation, info)
            proposal = np.asarray(raw, dtype=float)
            if proposal.shape != (4,) or not np.isfinite(proposal).all():
                raise ValueError(f"wrapped controller returned {raw!r}")
            out = self._filter(proposal, info)
            if out is proposal:  # passed: the wrapped controller's own object, untouched
                out = raw
        except Exception as exc:  # the loop must survive anything
            st.errors += 1
            st.last_error = f"{type(exc).__name__}: {exc}"
            self.status = "error_braking"
            out = self._mapper(0.0, 0.0, 0.0)  # a stop command: the env brakes at a_max
        self._last_cmd = action_to_command(out, self._mapper.robot)[:3]
        return out

    def _advance_velocity(self, now: float) -> None:
        if self._last_time is not None and now > self._last_time:
            self._tick = now - self._last_time
        if self._last_time is not None:
            self._v = limit_acceleration(self._v, self._last_cmd, self._limits, self._tick)
        self._last_time = now

    def _filter(self, proposal: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        cfg, st = self.config, self.stats
        original, raw_kick = proposal, bool(proposal[3] > 0)
        est = info["estimate"]
        pose = np.asarray(est["pose"], dtype=float)
        now = float(info.get("time", 0.0))
        self._advance_velocity(now)
        keep_out, vel = self._bodies(est, pose, now)
        if cfg.walls is not None:
            clearance = self._mapper.robot.radius + cfg.wall_margin
            walls = wall_rows(pose, cfg.walls, clearance, cfg.wall_range, no_closer=False)
            # Already inside a wall's margin: "get no closer", which keeps the row feasible
            # (slack-relaxed, the robot rubbed along the wall). A wall's distance moves only
            # with the slowly drifting pose estimate, not with per-tick detection noise, so
            # this does not let the robot creep in; for bodies it would (measured).
            near = np.hypot(walls[:, 0] - pose[0], walls[:, 1] - pose[1])
            walls[:, 2] = np.minimum(walls[:, 2], near)
            if walls.shape[0]:
                keep_out = np.vstack((keep_out, walls))
                if vel is not None:
                    vel = np.vstack((vel, np.zeros((walls.shape[0], 2))))
        self.keep_out, self.keep_out_velocity = keep_out, vel
        vh = cfg.velocity_horizon
        self.status = "pass"
        u_p = action_to_command(proposal, self._mapper.robot)[:3]
        # Backwards the camera sees nothing: a body there was never seen (the replays' most
        # frequent contact of the SAC policy), so backing is slowed to blind_speed.
        blind = cfg.blind_speed
        capped = blind is not None and u_p[0] < -blind
        if blind is not None and capped:
            u_p = u_p.copy()
            u_p[0] = -blind
            self.status = "capped"
            proposal = self._mapper(float(u_p[0]), float(u_p[1]), float(u_p[2]), raw_kick)
        passed = proposal if not capped else self._changed(original, u_p)
        if keep_out.shape[0] == 0:
            return passed
        a_max, dt, n, v = self._limits.a_max, cfg.dt, cfg.horizon, self._v
        # Braking after one control tick of the proposal, delayed by dt / 2 (>= the tick).
        v_next = limit_acceleration(v, u_p, self._limits, self._tick)
        if min_clearance(pose, braking(v_next, a_max, dt, n), dt, keep_out, vel, vh) >= 0.0:
            return passed
        lo, hi = reachable_bounds(v, self._umin, self._umax, a_max, dt, n)
        hold = np.clip(u_p, lo, hi)  # the proposal held (mean velocity per step)
        if min_clearance(pose, hold, dt, keep_out, vel, vh) >= 0.0:
            return passed
        st.qp_solves += 1
        assert self.qp is not None
        sol = self.qp.filter(pose, hold[0], hold, keep_out, lo, hi, vel)
        if not sol.ok:
            st.qp_failures += 1
            if capped:
                st.interventions -= 1
                st.change_sum -= float(np.linalg.norm(passed[:3] - original[:3]))
            return self._fallback(original, proposal, pose, keep_out)
        u0 = sol.u[0]
        if np.abs(u0 - hold[0]).max() <= cfg.pass_tolerance:
            return passed
        self.status = "filtered"
        if capped:  # counted once per tick
            st.interventions -= 1
            st.change_sum -= float(np.linalg.norm(passed[:3] - original[:3]))
        # u_0 is the mean velocity over the first step; a ramp at a_max reaching 2 u_0 - v at
        # its end has that mean, so that is the command.
        return self._changed(original, np.clip(2.0 * u0 - v, self._umin, self._umax))

    def _bodies(
        self, est: dict[str, Any], pose: np.ndarray, now: float
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Keep-out circles of the perceived and remembered bodies and their velocities (None:
        all standing, or ``velocity_horizon`` 0)."""
        cfg = self.config
        args = (est["obstacles"], pose, now, est.get("obstacle_velocity"), est.get("obstacle_age"))
        if cfg.memory_model == "baseline":
            bodies = self._memory(*args)
            keep_out = self._obstacles(bodies, pose, self._memory.speeds)
            vel = None
        else:
            bodies = self._tracks(*args)
            near = np.hypot(bodies[:, 0] - pose[0], bodies[:, 1] - pose[1]) <= cfg.obstacle_range
            v = self._tracks.velocities[near]
            keep_out = self._obstacles(bodies[near], pose, self._tracks.speeds[near])
            # A track's uncertainty growth never swallows the robot (it did not move toward
            # the body; inside a circle the QP is slack-active and slow to fail): "no closer".
            d = np.hypot(keep_out[:, 0] - pose[0], keep_out[:, 1] - pose[1]) - 0.01
            base = keep_out[:, 2] - self._tracks.growth[near]
            keep_out[:, 2] = np.maximum(base, np.minimum(keep_out[:, 2], d))
            vel = v if cfg.velocity_horizon > 0.0 and np.any(v) else None
        if cfg.moving_inflation > 0.0 and keep_out.shape[0]:
            # A moving body may be anywhere within speed x lookahead by the time it matters.
            keep_out[:, 2] += cfg.moving_inflation * np.minimum(self._obstacles.speeds, 2.0)
        return keep_out, vel

    def _fallback(
        self, original: np.ndarray, proposal: np.ndarray, pose: np.ndarray, keep_out: np.ndarray
    ) -> np.ndarray:
        """The safest (largest predicted clearance, braking after one tick) of the proposal
        (``original`` capped, see ``blind_speed``), braking from now and, with
        ``escape_push``, the proposal projected out of the circles it is in or at
        (:func:`~agents.shield.backup.escape`)."""
        cfg, st = self.config, self.stats
        a_max, dt, n = self._limits.a_max, cfg.dt, cfg.horizon
        u_p = action_to_command(proposal, self._mapper.robot)[:3]
        v_next = limit_acceleration(self._v, u_p, self._limits, self._tick)
        vel, vh = self.keep_out_velocity, cfg.velocity_horizon
        c_prop = min_clearance(pose, braking(v_next, a_max, dt, n), dt, keep_out, vel, vh)
        c_brake = min_clearance(pose, braking(self._v, a_max, dt, n), dt, keep_out, vel, vh)
        options = [("proposal", c_prop), ("braking", c_brake)]
        if cfg.escape_push is not None:
            u_esc = escape(pose, u_p, keep_out, cfg.escape_band, cfg.escape_push, *self._box)
            v_esc = limit_acceleration(self._v, u_esc, self._limits, self._tick)
            c_esc = min_clearance(pose, braking(v_esc, a_max, dt, n), dt, keep_out, vel, vh)
            options.append(("escape", c_esc))
        choice = max(options, key=lambda o: o[1])[0]  # the first of equals
        st.fallback[choice] = st.fallback.get(choice, 0) + 1
        self.status = f"fallback_{choice}"
        if choice == "proposal":
            if proposal is original:
                return proposal
            return self._changed(original, u_p)
        if choice == "escape":
            return self._changed(original, u_esc)
        return self._changed(original, np.zeros(3))  # a stop command: the env brakes at a_max

    def _changed(self, proposal: np.ndarray, u0: np.ndarray) -> np.ndarray:
        st = self.stats
        out = self._mapper(float(u0[0]), float(u0[1]), float(u0[2]), bool(proposal[3] > 0))
        change = float(np.linalg.norm(out[:3] - proposal[:3]))
        st.interventions += 1
        st.change_sum += change
        st.change_max = max(st.change_max, change)
        return out

    # ------------------------------------------------------------------------------ reporting
    def shield_metrics(self) -> dict[str, Any]:
        """This episode's shield metrics (:meth:`ShieldStats.metrics`)."""
        return self.stats.metrics()

    def episode_stats(self) -> dict[str, Any]:
        """The wrapped controller's counters (if it has any) with the shield's under
        ``"shield"``."""
        inner = getattr(self.inner, "episode_stats", None)
        base = inner() if callable(inner) else {}
        counts = dict(base.get("counts") or {})
        counts["shield"] = self.stats.metrics()
        return {**base, "counts": counts}

    def draw(self, overlay: Any) -> None:
        """The wrapped controller's drawing, then the shield's keep-out circles."""
        self.inner.draw(overlay)
        bodies = self.keep_out[self.keep_out[:, 2] < WALL_RADIUS]
        if len(bodies):
            overlay.circles(bodies[:, :2], bodies[:, 2], color=(255, 60, 200))
