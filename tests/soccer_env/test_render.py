"""Rendering: rgb_array frames without a window, overlay drawing, validation."""

from __future__ import annotations

import os

import gymnasium
import numpy as np
import pytest

import soccer_env
from soccer_env.render import Overlay

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def test_rgb_array_frame_and_overlay_changes_pixels():
    env = soccer_env.parallel_env(task="match", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (550, 800, 3)
    env.overlay.polyline(np.array([[-5.0, -3.0], [5.0, 3.0]]), color=(255, 0, 255), width=3)
    env.overlay.circles(np.array([[0.0, -2.0]]), 0.8, color=(0, 255, 255))
    with_overlay = env.render()
    magenta = np.all(with_overlay == (255, 0, 255), axis=2)
    cyan = np.all(with_overlay == (0, 255, 255), axis=2)
    assert magenta.sum() > 500 and cyan.sum() > 50
    assert not np.all(frame == (255, 0, 255), axis=2).any()
    env.reset(seed=0)  # reset clears the overlay
    np.testing.assert_array_equal(env.render(), frame)
    env.close()


def test_robots_and_ball_are_drawn_where_they_are():
    env = soccer_env.parallel_env(task="match", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    s = env.world_state
    r = env._renderer
    for i, team in enumerate(s.robot_team):
        col, row = r.px(s.robot_pose[i] + np.array([0.15, -0.15, 0.0]))  # off the heading line
        expected = (40, 90, 230) if team == "blue" else (220, 50, 40)
        assert tuple(frame[row, col]) == expected
    col, row = r.px(s.ball_position)
    assert tuple(frame[row, col]) == (250, 250, 250)


def test_gym_env_reaches_overlay_through_unwrapped():
    env = gymnasium.make("soccer_env/GoToBall-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.unwrapped.overlay.polyline(np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert env.render().shape[2] == 3
    env.close()


def test_overlay_validation_and_no_render_mode():
    ov = Overlay()
    with pytest.raises(ValueError, match="finite"):
        ov.polyline(np.array([[0.0, np.nan], [1.0, 1.0]]))
    with pytest.raises(ValueError, match="render_mode must be one of"):
        soccer_env.parallel_env(render_mode="ascii")
    env = soccer_env.parallel_env()
    env.reset(seed=0)
    assert env.render() is None
