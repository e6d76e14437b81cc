"""Rendering: rgb_array frames without a window, overlay drawing, validation."""

from __future__ import annotations

import os
import subprocess
import sys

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


_NO_SIDE_EFFECTS = """
import os, pygame, soccer_env
env = soccer_env.parallel_env(task="match", render_mode="rgb_array")
env.reset(seed=0)
assert env.render().shape == (550, 800, 3)
assert "SDL_VIDEODRIVER" not in os.environ, os.environ["SDL_VIDEODRIVER"]
assert not pygame.display.get_init() and not pygame.get_init()
env.close()
print("ok")
"""


def test_rgb_array_needs_no_display_and_changes_nothing_process_wide():
    # A fresh interpreter with no video driver or display configured at all.
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "DISPLAY")}
    out = subprocess.run(
        [sys.executable, "-c", _NO_SIDE_EFFECTS], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_human_mode_opens_and_closes_its_display():
    import pygame

    assert os.environ["SDL_VIDEODRIVER"] == "dummy"  # headless window
    pygame.display.quit()  # start from a process without a display
    a = soccer_env.parallel_env(render_mode="human")
    b = soccer_env.parallel_env(render_mode="human", physics={"control_hz": 10.0})
    a.reset(seed=0)
    b.reset(seed=0)
    assert a.metadata["render_fps"] == 20 and b.metadata["render_fps"] == 10
    assert b._renderer.fps == 10
    assert pygame.display.get_init()
    a.close()
    assert pygame.display.get_init()  # b still draws on it
    b.close()
    b.close()  # idempotent
    assert not pygame.display.get_init()
    # A display the application opened itself stays open.
    pygame.display.init()
    c = soccer_env.parallel_env(render_mode="human")
    c.reset(seed=0)
    c.close()
    assert pygame.display.get_init()
    pygame.display.quit()


def test_render_fps_follows_the_control_rate():
    from soccer_env.envs.gym_envs import SoccerGymEnv
    from soccer_env.envs.parallel import SoccerParallelEnv

    env = gymnasium.make("soccer_env/GoToBall-v0", physics={"control_hz": 25.0})
    assert env.unwrapped.metadata["render_fps"] == 25
    assert env.unwrapped.par.metadata["render_fps"] == 25
    # The class-level metadata (what the API checkers read) keeps the default config's rate.
    assert SoccerParallelEnv.metadata["render_fps"] == 20 == SoccerGymEnv.metadata["render_fps"]
    env.close()
