"""A ball teleported by a restart (centre after a goal, drop-in after going out) earns nothing:
the progress terms count only the ball's real motion on that step.

Oracle: the same episode in an env that ends on the event instead of restarting (no teleport)
ends that step with the ball where the restarting env found it before the jump, so its progress
terms are exactly what the restarting env must report."""

from __future__ import annotations

import numpy as np
import pytest

import soccer_env

SPEED = 3.0  # m/s, the ball's speed when it leaves the pitch in these tests


def _zero(env) -> dict[str, np.ndarray]:
    return {a: np.zeros(4, np.float32) for a in env.agents}


def _until_event(task: dict, ball: tuple[float, float], velocity: tuple[float, float]):
    """Place the ball, roll it with every robot standing still, return the infos of the step on
    which it left the pitch (and the env)."""
    env = soccer_env.parallel_env(info_mode="full", task=task)
    env.reset(seed=0)
    env.step(_zero(env))  # robots at rest: only the ball moves below
    if task["kind"] == "gotoball":  # put the ball straight ahead of the robot's line to the wall
        ball = (float(env.world_state.robot_pose[0, 0]), ball[1])
    env.world.place_ball(np.array(ball))
    env.world.ball_body.velocity = velocity
    before = np.array(ball)
    steps = 0
    while steps < 10:
        steps += 1
        _, _, term, _, infos = env.step(_zero(env))
        now = env.world_state.ball_position
        if np.abs(now - before).max() > SPEED * env.control_dt or any(term.values()):
            break  # teleported by a restart, or the episode ended on the event
        before = now.copy()
    assert steps > 1  # the bookkeeping saw the ball on the pitch first
    return env, infos, term


def _check(task: dict, ending: dict, key: str, ball, velocity) -> None:
    env, infos, term = _until_event(task, ball, velocity)
    _, ref_infos, ref_term = _until_event({**task, **ending}, ball, velocity)
    assert all(ref_term.values()) and not any(term.values())
    assert env.agents  # the restarting episode goes on
    for agent in ref_infos:
        got, want = infos[agent]["rewards"][key], ref_infos[agent]["rewards"][key]
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12), agent
        assert abs(got) <= SPEED * env.control_dt * 2.0 + 1e-9  # real motion, not a jump
    # From the restart on, progress is measured from the new position: a resting ball gives 0.
    _, _, _, _, infos = env.step(_zero(env))
    for agent in env.agents:
        assert infos[agent]["rewards"][key] == pytest.approx(0.0, abs=1e-12)


def test_goal_restart_gives_no_teleport_progress():
    task = {"kind": "match", "end_on_goal": False}
    env, infos, _ = _until_event(task, (6.6, 0.3), (SPEED, 0.0))
    assert infos["blue_0"]["rewards"]["goal"] == 10.0
    np.testing.assert_allclose(env.world_state.ball_position, [0.0, 0.0])
    _check(task, {"end_on_goal": True}, "ball_progress", (6.6, 0.3), (SPEED, 0.0))


@pytest.mark.parametrize("kind", ["match", "gotoball"])
def test_drop_in_gives_no_teleport_progress(kind):
    key = "ball_progress" if kind == "match" else "progress"
    task = {"kind": kind, "ball_out": "drop"}
    env, _, _ = _until_event(task, (6.5, 4.3), (0.0, SPEED))
    assert env.world_state.ball_position[1] == pytest.approx(4.5 - 0.3)  # dropped back in
    _check(task, {"ball_out": "end"}, key, (6.5, 4.3), (0.0, SPEED))
