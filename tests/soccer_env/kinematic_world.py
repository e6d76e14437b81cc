"""Test scaffolding: a pure-numpy kinematic world that produces :class:`WorldState` snapshots.

Robots integrate clipped body-frame velocity commands with the env's default speed and
acceleration limits (the paper's model, section III-A); humans follow :class:`HumanCommand`; the
ball rolls with linear drag and is kicked along the heading when within reach in front. No
collisions: tests measure geometry (distances, blocking positions) instead. Not a stand-in for
the env, only for closed-loop tests of behaviours and perception without pymunk.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from soccer_env.behaviours.base import HumanCommand
from soccer_env.state import FieldGeometry, WorldState

VX_MIN, VX_MAX, VY_MAX, OMEGA_MAX = -0.6, 2.0, 0.6, 2.0
AX_MAX, AY_MAX, ALPHA_MAX = 1.5, 1.0, 4.0  # m/s^2, m/s^2, rad/s^2 (the env's defaults)
BALL_RADIUS = 0.11
KICK_SPEED = 4.0  # m/s given to the ball by a kick
BALL_DRAG = 0.8  # 1/s


class KinematicWorld:
    def __init__(
        self,
        robot_pose: Sequence[Sequence[float]],
        robot_team: Sequence[str],
        robot_names: Sequence[str] | None = None,
        human_position: Sequence[Sequence[float]] = (),
        ball: Sequence[float] = (0.0, 0.0),
        robot_radius: float = 0.3,
        human_radius: float = 0.25,
        dt: float = 0.05,
        field: FieldGeometry | None = None,
    ) -> None:
        self.dt = dt
        self.time = 0.0
        self.pose = np.array(robot_pose, dtype=float).reshape(-1, 3)
        n = self.pose.shape[0]
        self.team = tuple(robot_team)
        if robot_names is None:
            counts: dict[str, int] = {}
            names = []
            for t in self.team:
                names.append(f"{t}_{counts.get(t, 0)}")
                counts[t] = counts.get(t, 0) + 1
            robot_names = names
        self.names = tuple(robot_names)
        self.velocity = np.zeros((n, 3))
        self.body_velocity = np.zeros((n, 3))  # vx, vy (body frame), omega
        self.robot_radius = np.full(n, robot_radius)
        self.human_position = np.array(human_position, dtype=float).reshape(-1, 2)
        m = self.human_position.shape[0]
        self.human_velocity = np.zeros((m, 2))
        self.human_radius = np.full(m, human_radius)
        self.human_active = np.ones(m, dtype=bool)
        self.ball = np.array(ball, dtype=float)
        self.ball_velocity = np.zeros(2)
        self.field = field or FieldGeometry()
        self.kicks = 0

    def state(self) -> WorldState:
        """A snapshot with read-only arrays, as the env's contract says (catches mutation)."""

        def frozen(a: np.ndarray) -> np.ndarray:
            a = a.copy()
            a.flags.writeable = False
            return a

        return WorldState(
            time=self.time,
            robot_names=self.names,
            robot_team=self.team,
            robot_pose=frozen(self.pose),
            robot_velocity=frozen(self.velocity),
            robot_radius=frozen(self.robot_radius),
            human_position=frozen(self.human_position),
            human_velocity=frozen(self.human_velocity),
            human_radius=frozen(self.human_radius),
            human_active=frozen(self.human_active),
            ball_position=frozen(self.ball),
            ball_velocity=frozen(self.ball_velocity),
            field=self.field,
        )

    def step(
        self,
        robot_commands: np.ndarray | None = None,
        human_commands: Sequence[HumanCommand] = (),
    ) -> WorldState:
        dt = self.dt
        n = self.pose.shape[0]
        cmd = np.zeros((n, 4)) if robot_commands is None else np.asarray(robot_commands, float)
        want = np.column_stack(
            [
                np.clip(cmd[:, 0], VX_MIN, VX_MAX),
                np.clip(cmd[:, 1], -VY_MAX, VY_MAX),
                np.clip(cmd[:, 2], -OMEGA_MAX, OMEGA_MAX),
            ]
        )
        step = np.array([AX_MAX, AY_MAX, ALPHA_MAX]) * dt
        self.body_velocity = self.body_velocity + np.clip(want - self.body_velocity, -step, step)
        vx, vy, om = self.body_velocity.T
        th = self.pose[:, 2]
        c, s = np.cos(th), np.sin(th)
        self.velocity = np.column_stack([c * vx - s * vy, s * vx + c * vy, om])
        self.pose[:, :2] += self.velocity[:, :2] * dt
        self.pose[:, 2] = (th + om * dt + np.pi) % (2 * np.pi) - np.pi
        for i in range(n):
            if cmd[i, 3] > 0.5:
                rel = self.ball - self.pose[i, :2]
                heading = np.array([np.cos(self.pose[i, 2]), np.sin(self.pose[i, 2])])
                reach = self.robot_radius[i] + BALL_RADIUS + 0.15
                if np.linalg.norm(rel) <= reach and rel @ heading > 0:
                    self.ball_velocity = KICK_SPEED * heading
                    self.kicks += 1
        self.ball += self.ball_velocity * dt
        self.ball_velocity *= np.exp(-BALL_DRAG * dt)
        for j, hc in enumerate(human_commands):
            if hc.teleport is not None:
                self.human_position[j] = hc.teleport
            self.human_active[j] = hc.active
            self.human_velocity[j] = hc.velocity if hc.active else 0.0
            self.human_position[j] += self.human_velocity[j] * dt
        self.time += dt
        return self.state()
