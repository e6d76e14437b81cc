"""Scripted opponents: ball chaser, interceptor (adversarial blocker), marker, goalie.

All act on their own (noisy, delayed) percept and return SI body-frame commands
``(vx, vy, omega, kick)`` already inside their skill-scaled limits. Registered in
:data:`~soccer_env.behaviours.base.ROBOT_BEHAVIOURS` as ``ball_chaser``, ``interceptor``,
``marker`` and ``goalie``; each accepts ``tier`` and the skill overrides ``speed_fraction``,
``reaction_delay`` and ``aggressiveness`` (see :mod:`soccer_env.behaviours.skill`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from soccer_env.behaviours.base import ROBOT_BEHAVIOURS
from soccer_env.behaviours.skill import (
    BALL_RADIUS,
    KICK_MARGIN,
    OMEGA_MAX,
    ScriptedRobot,
    _is_real,
    go_to,
    robot_index,
    search,
    turn_and_run,
)
from soccer_env.geometry import wrap_angle
from soccer_env.state import Percept, WorldState


def _known_ball(p: Percept) -> np.ndarray | None:
    return None if not np.all(np.isfinite(p.ball)) else p.ball


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.hypot(v[0], v[1]))
    return v / n if n > 1e-9 else np.array([1.0, 0.0])


class BallChaser(ScriptedRobot):
    """Races to the ball and kicks it toward the opponent goal when within reach.

    It runs straight at the ball when it is already on the goal side of it; otherwise it aims at a
    point behind the ball (on the line from the goal through the ball) so the kick goes goal-ward.
    Aggressiveness shortens that detour and the slow-down before contact. It kicks when the ball
    is within ``radius + ball radius + 0.15 m`` and within 35 deg of its heading.
    """

    def decide(self, index: int, state: WorldState, own: Percept, seen: Percept, dt: float):
        ball = _known_ball(seen)
        if ball is None:
            return search(own.pose)
        pose = own.pose
        goal = state.field.opponent_goal(self.team)
        u = _unit(goal - ball)
        to_ball = ball - pose[:2]
        dist = float(np.hypot(*to_ball))
        reach = self.radius + BALL_RADIUS + KICK_MARGIN
        behind = float(to_ball @ u) > 0.3 * dist  # approaching from the side away from the goal
        ag = self.skill.aggressiveness
        aim = ball if behind or dist < reach else ball - u * (0.2 + 0.6 * (1.0 - ag))
        cmd = turn_and_run(pose, aim, self.v_max, slow_radius=0.2 + 0.8 * (1.0 - ag))
        # Never stall short of the ball: keep a walking pace into contact.
        cmd[0] = max(cmd[0], 0.3 * self.v_max * max(0.0, math.cos(_bearing(pose, ball))))
        if dist <= reach and abs(_bearing(pose, ball)) < math.radians(35.0):
            cmd[3] = 1.0
        return cmd


def _bearing(pose: np.ndarray, point: np.ndarray) -> float:
    return wrap_angle(math.atan2(point[1] - pose[1], point[0] - pose[0]) - pose[2])


class _TargetTracker(ScriptedRobot):
    """Opponent that watches one robot (``target``) through its own percept.

    A light tracker: sightings are low-passed (position and velocity, factor 0.5); a sighting
    identical to the previous one is the percept's track memory echoing an old detection and is
    ignored (the test is "same as last time", not ``obstacle_age > 0``: until the reaction-delay
    buffer fills, the behaviour decides on its first percept several times, and a fresh row seen
    again is no news either); a lost target is dead-reckoned with its last velocity for up to
    2 s."""

    def __init__(self, target: str = "blue_0", **skill: Any) -> None:  # ScriptedRobot's kwargs
        if not isinstance(target, str):
            raise ValueError(f"target: expected a robot name such as 'blue_0', got {target!r}")
        super().__init__(**skill)
        self.target = target

    def reset(self, index: int, state: WorldState, rng: np.random.Generator) -> None:
        super().reset(index, state, rng)
        self.target_index = robot_index(state, self.target)
        if self.target_index == index:
            raise ValueError(f"target: robot {self.target!r} cannot target itself")
        self._gap: float | None = None  # Interceptor: chosen block spot, metres before the ball
        self._last: tuple[np.ndarray, np.ndarray, float] | None = None  # position, velocity, time
        self._raw = np.full(2, np.nan)  # last raw sighting, to tell memory echoes from news

    def _target(self, state: WorldState, seen: Percept) -> tuple[np.ndarray, np.ndarray] | None:
        rows = np.flatnonzero(seen.obstacle_ids == self.target_index)
        if rows.size and np.array_equal(seen.obstacles[rows[0], :2], self._raw):
            rows = rows[:0]  # the percept's track memory repeating an old sighting: not news
        if rows.size:
            r = rows[0]
            pos, vel = seen.obstacles[r, :2], seen.obstacle_velocity[r]
            self._raw = pos.copy()
            if self._last is not None and state.time - self._last[2] < 0.5:
                # Low-pass the noisy detections (a simple tracker) so the plan does not jitter.
                pos = self._last[0] + 0.5 * (pos - self._last[0])
                vel = self._last[1] + 0.5 * (vel - self._last[1])
            self._last = (pos.copy(), vel.copy(), state.time)
        if self._last is None:
            return None
        pos, vel, t = self._last
        # Dead-reckon a lost target for a while, then stop extrapolating (it may have stopped).
        age = min(state.time - t, 2.0)
        return pos + vel * age, vel


class Interceptor(_TargetTracker):
    """Adversarial blocker: gets between ``target`` and the ball on the target's predicted path.

    The target (tracked from the interceptor's own percept, see :class:`_TargetTracker`) is
    predicted to walk straight to the ball from where it will be 0.3 s from now. Along that path
    the interceptor picks the point nearest the target that it can reach 0.5 s before the target
    does (its own time at 60 % of its top speed vs the target's at >= 1 m/s), but no nearer than a
    preferred distance set by aggressiveness (1 -> right in front of the target, 0 -> half way to
    the ball), and no nearer the ball than the target's kicking reach plus its own body, so the
    target cannot reach the ball past its side. If no point is reachable in time it takes that
    ball-side end. The chosen spot is kept (hysteresis) while it stays reachable. Far from the
    spot it turns and runs (braking to arrive, not overshoot); within 0.5 m it holds the spot
    facing the target, closing the cross-path offset first, so a straight-line go-to-ball robot
    runs into it. Before it has seen the target it turns toward the target's own half to look.

    :param target: name of the robot to block (e.g. ``"blue_0"``).
    """

    def decide(self, index: int, state: WorldState, own: Percept, seen: Percept, dt: float):
        ball = _known_ball(seen)
        tgt = self._target(state, seen)
        pose = own.pose
        if tgt is None:
            # Never seen the target: look toward where it comes from (its own half), then sweep.
            home = state.field.own_goal(state.robot_team[self.target_index])
            err = _bearing(pose, home)
            if abs(err) > 0.3:
                return np.array([0.0, 0.0, math.copysign(OMEGA_MAX, err), 0.0])
            return search(pose, fast=True)
        p_t, v_t = tgt
        if ball is None:  # the target is going for the ball: find the ball first
            return search(pose, fast=True)
        ag = self.skill.aggressiveness
        start = p_t + v_t * 0.3
        path = ball - start
        length = float(np.hypot(*path))
        u = _unit(path)
        s_close = self.radius + 0.35 + 0.1  # just clear of the target's body
        # Stand far enough in front of the ball that the target cannot reach it past our side:
        # its reach (own radius + ball + kick margin, radius taken equal to ours) plus our body.
        s_max = max(0.0, length - (2.0 * self.radius + BALL_RADIUS + KICK_MARGIN + 0.1))
        s_pref = min(s_max, s_close + (1.0 - ag) * max(0.0, 0.5 * length - s_close))
        s = np.linspace(s_pref, s_max, 16)
        points = start[None, :] + s[:, None] * u[None, :]
        # Arrive with time to spare (a humanoid settles slowly): reaching a point only just in
        # time means chasing it as it recedes and grazing the target instead of blocking it.
        speed_t = max(float(np.hypot(*v_t)), 1.0)
        t_me = np.hypot(*(points - pose[:2]).T) / (0.6 * self.v_max)
        ok = np.flatnonzero(t_me + 0.5 <= s / speed_t)
        block = points[ok[0]] if ok.size else points[-1]
        # Hysteresis: keep the spot chosen before (measured from the ball, which does not move
        # as the target comes) while it is still reachable in time and not inside the target;
        # re-planning every step makes a humanoid dither instead of arriving.
        if self._gap is not None:
            s_prev = length - self._gap
            q = start + s_prev * u
            reachable = np.hypot(*(q - pose[:2])) / (0.6 * self.v_max) <= s_prev / speed_t
            if s_close <= s_prev <= s_max and reachable:
                block = q
        self._gap = length - float((block - start) @ u)
        if np.hypot(*(block - pose[:2])) <= 0.5:
            # Close in: getting onto the path matters more than the exact spot along it.
            d = block - pose[:2]
            along = float(d @ u)
            block = pose[:2] + (d - along * u) + 0.5 * along * u
        return go_to(pose, block, p_t, self.v_max, near=0.5)


class Marker(_TargetTracker):
    """Shadows ``target`` on the goal side, ``distance`` metres from it, facing it.

    :param target: name of the robot to mark.
    :param distance: marking distance (m, > 0); default ``2.0 - 1.2 * aggressiveness``.
    """

    def __init__(
        self, target: str = "blue_0", distance: float | None = None, **skill: float | str | None
    ) -> None:
        super().__init__(target, **skill)
        if distance is None:
            distance = 2.0 - 1.2 * self.skill.aggressiveness
        if not (_is_real(distance) and math.isfinite(distance) and distance > 0):
            raise ValueError(f"distance: must be a finite number > 0 m, got {distance!r}")
        self.distance = float(distance)

    def decide(self, index: int, state: WorldState, own: Percept, seen: Percept, dt: float):
        tgt = self._target(state, seen)
        if tgt is None:
            return search(own.pose)
        p_t, _ = tgt
        goal = state.field.own_goal(self.team)
        spot = p_t + _unit(goal - p_t) * self.distance
        return go_to(own.pose, spot, p_t, self.v_max, near=1.0)


class Goalie(ScriptedRobot):
    """Keeps to a line ``line_offset`` metres in front of its own goal line, on the segment from
    the goal centre to the ball (clipped to the goal mouth), facing the ball.

    :param line_offset: distance of its line from the goal line (m, >= 0); default
        ``0.4 + 0.8 * aggressiveness`` (bolder goalies stand further out).
    """

    def __init__(self, line_offset: float | None = None, **skill: Any) -> None:
        super().__init__(**skill)
        if line_offset is None:
            line_offset = 0.4 + 0.8 * self.skill.aggressiveness
        if not (_is_real(line_offset) and math.isfinite(line_offset) and line_offset >= 0):
            raise ValueError(f"line_offset: must be a finite number >= 0 m, got {line_offset!r}")
        self.line_offset = float(line_offset)

    def guard_point(self, field, ball: np.ndarray | None) -> np.ndarray:
        """Where the goalie wants to be for a given (perceived) ball position."""
        goal = field.own_goal(self.team)
        inward = -math.copysign(1.0, goal[0])
        x_line = goal[0] + inward * self.line_offset
        if ball is None:
            return np.array([x_line, goal[1]])
        depth = (ball[0] - goal[0]) * inward
        if depth <= self.line_offset:  # ball level with or behind the line: mirror its y
            y = ball[1]
        else:
            y = goal[1] + (ball[1] - goal[1]) * self.line_offset / depth
        half = field.goal_width / 2.0
        return np.array([x_line, min(max(y, goal[1] - half), goal[1] + half)])

    def decide(self, index: int, state: WorldState, own: Percept, seen: Percept, dt: float):
        ball = _known_ball(seen)
        spot = self.guard_point(state.field, ball)
        if ball is None:  # hold the goal centre and sweep the camera until the ball is found
            cmd = go_to(own.pose, spot, spot, self.v_max, near=1.0)
            cmd[2] = search(own.pose)[2]
            return cmd
        return go_to(own.pose, spot, ball, self.v_max, near=1.0)


ROBOT_BEHAVIOURS.update(
    {
        "ball_chaser": BallChaser,
        "interceptor": Interceptor,
        "marker": Marker,
        "goalie": Goalie,
    }
)
