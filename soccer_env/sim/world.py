"""The pymunk world: walled pitch with a run-off border, robots, humans, ball, kicks, collisions.

Robots are dynamic discs driven every substep by the acceleration-limited body-frame command
(:mod:`soccer_env.sim.robot`) through a force-capped joint to a kinematic control body
(:mod:`soccer_env.sim.bodies`), so walls and people stop them at their surface. Humans are
kinematic discs; an inactive human is removed from the space. The ball is a dynamic disc slowed
by rolling resistance. Collisions (robot vs robot, human or wall) are counted by
:class:`soccer_env.sim.collisions.ContactCounter`.

The world pickles by snapshotting body states and rebuilding the space
(:mod:`soccer_env.sim.world_pickle`). Body access goes through the pymunk C bindings where
available (:mod:`soccer_env.sim.pymunk_fastpath`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk

from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.geometry import wrap_angle
from soccer_env.sim.bodies import add_ball, add_human, add_robot, add_walls, new_space
from soccer_env.sim.collisions import ContactCounter
from soccer_env.sim.pymunk_fastpath import get_angle as _get_angle
from soccer_env.sim.pymunk_fastpath import get_pos as _get_pos
from soccer_env.sim.pymunk_fastpath import get_vel as _get_vel
from soccer_env.sim.pymunk_fastpath import get_w as _get_w
from soccer_env.sim.pymunk_fastpath import handle as _handle
from soccer_env.sim.pymunk_fastpath import set_vel as _set_vel
from soccer_env.sim.pymunk_fastpath import set_w as _set_w
from soccer_env.sim.pymunk_fastpath import space_stepper as _space_stepper
from soccer_env.sim.robot import MotionLimits
from soccer_env.sim.world_pickle import world_getstate, world_setstate
from soccer_env.state import BodyRows, WorldState, other_rows


class World:
    """Ground-truth simulation of one episode's bodies.

    :param robot_teams: team ("blue"/"red") of each robot, in index order.
    :param human_radius: radius of each human (m).
    """

    def __init__(
        self,
        field: FieldConfig,
        robot: RobotConfig,
        physics: PhysicsConfig,
        robot_names: tuple[str, ...],
        robot_teams: tuple[str, ...],
        human_radius: np.ndarray,
    ) -> None:
        self.field_cfg = field
        self.robot_cfg = robot
        self.physics = physics
        self.geometry = field.geometry
        self.robot_names = tuple(robot_names)
        self.robot_teams = tuple(robot_teams)
        self.n_robots = len(robot_names)
        self.human_radius = np.asarray(human_radius, dtype=float).reshape(-1)
        self.n_humans = self.human_radius.shape[0]
        self.limits = MotionLimits.from_config(robot)
        self.dt = 1.0 / physics.physics_hz
        self.substeps = physics.substeps
        self._a_step = (self.limits.a_max * self.dt).tolist()  # velocity change per substep
        # Per robot, the rows of every other body (BodyRows.others while all are active).
        n_bodies = self.n_robots + self.n_humans
        self._others = [np.delete(np.arange(n_bodies), i) for i in range(self.n_robots)]
        self._gather = np.array(self._others, dtype=np.intp)
        self._build()

    # -- construction -------------------------------------------------------------------------

    def _build(self) -> None:
        self.space = space = new_space()
        self.walls = add_walls(space, self.field_cfg)
        self.robot_bodies: list[pymunk.Body] = []
        self.control_bodies: list[pymunk.Body] = []
        self._shape_robot: dict[pymunk.Shape, int] = {}
        for i in range(self.n_robots):
            body, shape, control = add_robot(space, self.robot_cfg)
            self.robot_bodies.append(body)
            self.control_bodies.append(control)
            self._shape_robot[shape] = i
        self.human_bodies: list[pymunk.Body] = []
        self.human_shapes: list[pymunk.Circle] = []
        self._shape_human: dict[pymunk.Shape, int] = {}
        for j in range(self.n_humans):
            body, shape = add_human(space, float(self.human_radius[j]))
            self.human_bodies.append(body)
            self.human_shapes.append(shape)
            self._shape_human[shape] = j
        self.human_active = np.ones(self.n_humans, dtype=bool)
        self._n_inactive = 0  # humans off the pitch (kept with human_active)
        self._all_active = np.ones(self.n_robots + self.n_humans, dtype=bool)
        self.ball_body, self.ball_shape = add_ball(space, self.physics)
        self.contacts = ContactCounter(self.n_robots, {**self._shape_robot, **self._shape_human})
        self.contacts.attach(space)
        self._robot_handles = [_handle(b) for b in self.robot_bodies]
        self._control_handles = [_handle(b) for b in self.control_bodies]
        self._human_handles = [_handle(b) for b in self.human_bodies]
        self._ball_handle = _handle(self.ball_body)
        self._space_step = _space_stepper(space)
        # Lists of [vx, vy, omega] per robot (body frame): scalar code in the substep loop.
        self.v_body: list[list[float]] = [[0.0, 0.0, 0.0] for _ in range(self.n_robots)]
        self.command: list[list[float]] = [[0.0, 0.0, 0.0] for _ in range(self.n_robots)]
        self._v_min = self.limits.v_min.tolist()
        self._v_max = self.limits.v_max.tolist()
        self._angles: list[float] = [0.0] * self.n_robots
        self.last_kick = np.full(self.n_robots, -math.inf)
        self.time = 0.0
        # Constant per episode, shared by every snapshot, so made read-only.
        self._robot_radius = np.full(self.n_robots, self.robot_cfg.radius)
        self._robot_radius.setflags(write=False)
        self._human_radius = self.human_radius.copy()
        self._human_radius.setflags(write=False)
        self._body_radius = np.concatenate([self._robot_radius, self._human_radius])

    @property
    def collisions(self) -> np.ndarray:
        """Contact-begins so far, ``(n_robots, 3)``: columns robot, human, wall."""
        return self.contacts.counts

    # -- episode control ----------------------------------------------------------------------

    def reset(
        self,
        robot_pose: np.ndarray,
        human_position: np.ndarray,
        ball_position: np.ndarray,
        human_active: np.ndarray | None = None,
    ) -> None:
        """Place every body at rest on a freshly built space; clears collision counts and time."""
        self._build()
        for body, pose in zip(self.robot_bodies, np.asarray(robot_pose, float), strict=True):
            body.position = (float(pose[0]), float(pose[1]))
            body.angle = float(pose[2])
        self._angles = [b.angle for b in self.robot_bodies]
        for body, pos in zip(self.human_bodies, np.asarray(human_position, float), strict=True):
            body.position = (float(pos[0]), float(pos[1]))
        bx, by = (float(v) for v in ball_position)
        self.ball_body.position = (bx, by)
        self.space.reindex_static()
        if human_active is not None:
            for j, act in enumerate(np.asarray(human_active, bool)):
                self.set_human_active(j, bool(act))

    def set_human_active(self, j: int, active: bool) -> None:
        if active == self.human_active[j]:
            return
        body, shape = self.human_bodies[j], self.human_shapes[j]
        if active:
            self.space.add(body, shape)
        else:
            self.space.remove(body, shape)
        self.human_active[j] = active
        self._n_inactive += -1 if active else 1

    def command_humans(
        self,
        velocity: np.ndarray,
        active: np.ndarray | None = None,
        teleport: list[np.ndarray | None] | None = None,
    ) -> None:
        """Velocities (n_h, 2) for the coming control step; optional activity and teleports."""
        current = self.human_active.tolist()
        handles = self._human_handles
        for j, body in enumerate(self.human_bodies):
            if active is not None and bool(active[j]) != current[j]:
                self.set_human_active(j, bool(active[j]))
            if teleport is not None and (to := teleport[j]) is not None:
                body.position = (float(to[0]), float(to[1]))
                if self.human_active[j]:
                    self.space.reindex_shapes_for_body(body)
            _set_vel(handles[j], (float(velocity[j][0]), float(velocity[j][1])))

    def command_robots(self, command: np.ndarray | list[list[float]]) -> None:
        """Body-frame (vx, vy, omega[, ...]) commands (n, >=3); clipped to the speed limits."""
        (lx, ly, lw), (hx, hy, hw) = self._v_min, self._v_max
        cmd = []
        for c in command:
            vx, vy, w = float(c[0]), float(c[1]), float(c[2])
            cmd.append(
                [
                    lx if vx < lx else (hx if vx > hx else vx),
                    ly if vy < ly else (hy if vy > hy else vy),
                    lw if w < lw else (hw if w > hw else w),
                ]
            )
        if len(cmd) != self.n_robots:
            raise ValueError(
                f"command must have one row per robot ({self.n_robots}), got {len(cmd)}"
            )
        self.command = cmd
        # Start the rate limiter from the robots' actual motion, so a robot stopped by a contact
        # accelerates again from rest instead of resuming an unphysical commanded velocity.
        vb = []
        angles = []
        for h in self._robot_handles:
            th = _get_angle(h)
            co, si = math.cos(th), math.sin(th)
            v = _get_vel(h)
            vb.append([co * v.x + si * v.y, -si * v.x + co * v.y, _get_w(h)])
            angles.append(th)
        self.v_body = vb
        self._angles = angles

    def kick(self, index: int) -> bool:
        """Kick for robot ``index`` if the ball is in reach in front of it; returns whether."""
        cfg = self.robot_cfg
        if self.time - self.last_kick[index] < cfg.kick_cooldown:
            return False
        body = self._robot_handles[index]
        b, r = _get_pos(self._ball_handle), _get_pos(body)
        dx, dy = b.x - r.x, b.y - r.y
        gap = math.hypot(dx, dy) - cfg.radius - self.physics.ball_radius
        if gap > cfg.kick_reach:
            return False
        angle = _get_angle(body)
        bearing = wrap_angle(math.atan2(dy, dx) - angle)
        if abs(bearing) > cfg.kick_cone:
            return False
        c, s = math.cos(angle), math.sin(angle)
        _set_vel(self._ball_handle, (c * cfg.kick_speed, s * cfg.kick_speed))
        self.last_kick[index] = self.time
        return True

    def step(self) -> None:
        """One control step: ``substeps`` physics steps at ``physics_hz``.

        The per-robot rate limiter is written with scalars: with a handful of robots, numpy's
        per-call overhead would dominate (:func:`soccer_env.sim.robot.limit_acceleration` is the
        vectorised reference the tests compare against)."""
        dt = self.dt
        robots = self._robot_handles
        ball = self._ball_handle
        decel = self.physics.ball_rolling_decel
        damping = self.physics.ball_damping
        sx, sy, sw = self._a_step
        cos, sin = math.cos, math.sin
        substeps = self.substeps
        # Nothing in the physics feeds back into the rate limiter within a control step, so every
        # substep's drive velocities are computed first (docs/performance.md says why exactly).
        # Per substep, the (control handle, drive velocity, robot handle, omega) of every robot.
        subs: list[list[tuple[Any, tuple[float, float], Any, float]]] = [
            [] for _ in range(substeps)
        ]
        angles = self._angles
        for k, (v, c, b, ctl) in enumerate(
            zip(self.v_body, self.command, robots, self._control_handles, strict=True)
        ):
            vx, vy, w = v
            cx, cy, cw = c
            th = angles[k]
            for sub in subs:
                d = cx - vx
                vx += sx if d > sx else (-sx if d < -sx else d)
                d = cy - vy
                vy += sy if d > sy else (-sy if d < -sy else d)
                d = cw - w
                w += sw if d > sw else (-sw if d < -sw else d)
                co, si = cos(th), sin(th)
                sub.append((ctl, (co * vx - si * vy, si * vx + co * vy), b, w))
                th = th + w * dt
            v[0], v[1], v[2] = vx, vy, w
            angles[k] = th
        step = self._space_step
        set_vel, set_w, get_vel = _set_vel, _set_w, _get_vel
        contacts = self.contacts
        for sub in subs:
            for ctl, vel, b, w in sub:
                set_vel(ctl, vel)
                set_w(b, w)
            bv = get_vel(ball)
            vx, vy = bv.x, bv.y
            speed = math.hypot(vx, vy)
            if speed > 1e-9:
                new = max(0.0, speed - (decel + damping * speed) * dt)
                f = new / speed
                set_vel(ball, (vx * f, vy * f))
            step(dt)
            self.time += dt
            contacts.time = self.time

    # -- ball rules ---------------------------------------------------------------------------

    def ball_event(self) -> str | None:
        """``"blue"``/``"red"`` when that team scored, ``"out"`` when the ball fully crossed a line
        elsewhere, else None."""
        p = _get_pos(self._ball_handle)
        x, y = p.x, p.y
        rb = self.physics.ball_radius
        hl, hw = self.geometry.half_length, self.geometry.half_width
        if abs(x) > hl + rb:
            if abs(y) < self.geometry.goal_width / 2:
                return "blue" if x > 0 else "red"
            return "out"
        if abs(y) > hw + rb:
            return "out"
        return None

    def ball_position(self) -> tuple[float, float]:
        """The ball's current position (m), read without a snapshot."""
        p = _get_pos(self._ball_handle)
        return (p.x, p.y)

    def place_ball(self, position: np.ndarray) -> None:
        self.ball_body.position = (float(position[0]), float(position[1]))
        self.ball_body.velocity = (0.0, 0.0)
        self.ball_body.angular_velocity = 0.0

    def drop_ball_in(self, margin: float = 0.3) -> None:
        """Put an out-of-play ball back on the pitch at the nearest point ``margin`` inside."""
        x, y = self.ball_body.position
        hl, hw = self.geometry.half_length - margin, self.geometry.half_width - margin
        self.place_ball(np.array([min(max(x, -hl), hl), min(max(y, -hw), hw)]))

    # -- snapshots ----------------------------------------------------------------------------

    def state(self) -> WorldState:
        """A fresh ground-truth snapshot (new arrays, safe to keep), with its
        :class:`~soccer_env.state.BodyRows` built in the same pass (hot path)."""
        nr, nh = self.n_robots, self.n_humans
        flat: list[float] = []
        pi, two_pi = math.pi, 2.0 * math.pi
        for h in self._robot_handles:
            p, v = _get_pos(h), _get_vel(h)
            th = (_get_angle(h) + pi) % two_pi - pi  # wrap_angle, inlined (hot path)
            flat += (p.x, p.y, pi if th == -pi else th, v.x, v.y, _get_w(h))
        for h in self._human_handles:
            p, v = _get_pos(h), _get_vel(h)
            flat += (p.x, p.y, 0.0, v.x, v.y, 0.0)
        ball = self._ball_handle
        bp, bv = _get_pos(ball), _get_vel(ball)
        flat += (bp.x, bp.y, bv.x, bv.y)
        arr = np.array(flat)
        rows = arr[: 6 * (nr + nh)].reshape(nr + nh, 6)
        active = self.human_active.copy()
        if self._n_inactive:
            rows[nr:][~active, 3:5] = 0.0
        ball = arr[6 * (nr + nh) :]
        bodies = np.empty((nr + nh, 3))
        bodies[:, :2] = rows[:, :2]
        bodies[:, 2] = self._body_radius
        body_active = self._all_active.copy()
        if self._n_inactive:
            body_active[nr:] = active
            body_rows = BodyRows(
                bodies, rows[:, 3:5].copy(), body_active, other_rows(body_active, nr), None
            )
        else:
            body_rows = BodyRows(
                bodies, rows[:, 3:5].copy(), body_active, self._others, self._gather
            )
        return WorldState(  # positional (hot path): the fields in declaration order
            self.time,
            self.robot_names,
            self.robot_teams,
            rows[:nr, :3],  # robot_pose
            rows[:nr, 3:],  # robot_velocity
            self._robot_radius,
            rows[nr:, :2],  # human_position
            rows[nr:, 3:5],  # human_velocity
            self._human_radius,
            active,  # human_active
            ball[:2],  # ball_position
            ball[2:],  # ball_velocity
            self.geometry,
            body_rows,
        )

    def __getstate__(self) -> dict[str, Any]:
        return world_getstate(self)

    def __setstate__(self, d: dict[str, Any]) -> None:
        world_setstate(self, d)
