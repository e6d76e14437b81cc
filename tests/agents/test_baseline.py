"""The DAVG + cf-MPC baseline: obstacle conversion, never-crash fallbacks, continuity when the
estimate enters a keep-out circle, the Fig. 13 overlay, and the on_invalidation policy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import agents
from agents.baseline import BaselineConfig, DAVGMPCController, ObstacleConverter, ObstacleMemory
from agents.baseline.replan import project_on_polyline, segments_clear
from agents.baseline.search import SearchPattern
from agents.scripted import PotentialField
from planners.mpc import MPCConfig, MPCSolution, MPCStatus

ROBOT = {
    "radius": 0.3,
    "team": "blue",
    "limits": {
        "vx_min": -0.6,
        "vx_max": 2.0,
        "vy_max": 0.6,
        "omega_max": 2.0,
        "ax_max": 1.5,
        "ay_max": 1.0,
        "alpha_max": 4.0,
    },
}


def make_info(x, y, th, obstacles, goal=(3.0, 0.0), t=0.0):
    obs = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    target = None if goal is None else np.asarray(goal, dtype=float)
    return {
        "estimate": {
            "pose": np.array([x, y, th], dtype=float),
            "velocity": np.zeros(3),
            "ball": target,
            "ball_visible": goal is not None,
            "ball_age": 0.0,
            "obstacles": obs,
            "obstacle_velocity": np.zeros((len(obs), 2)),
        },
        "robot": ROBOT,
        "target": target,
        "time": t,
        "rewards": {},
    }


def test_obstacles_become_radius_plus_robot_radius_plus_margin_and_bad_rows_drop():
    conv = ObstacleConverter(robot_radius=0.3, margin=0.1, max_range=5.0)
    bodies = np.array([[1.0, 0.0, 0.25], [np.nan, 0.0, 0.3], [9.0, 0.0, 0.3], [0.0, 2.0, 0.5]])
    out = conv(bodies, np.zeros(3))
    np.testing.assert_allclose(out, [[1.0, 0.0, 0.65], [0.0, 2.0, 0.9]])
    assert bodies[0, 2] == 0.25  # the percept is not modified
    assert conv(None, np.zeros(3)).shape == (0, 3)
    with pytest.raises(ValueError, match="margin"):
        ObstacleConverter(0.3, -0.1)


def test_memory_keeps_bodies_that_left_the_view_until_seen_absent_or_expired():
    mem = ObstacleMemory(horizon=2.0, fov=np.deg2rad(90), view_range=6.0, inflation=0.1)
    body = np.array([[1.0, 0.0, 0.3]])
    facing_it = np.array([0.0, 0.0, 0.0])
    np.testing.assert_allclose(mem(body, facing_it, 0.0), body)
    turned = np.array([0.0, 0.0, np.pi / 2])  # the body is now beside the robot, out of view
    out = mem(np.zeros((0, 3)), turned, 1.0)
    np.testing.assert_allclose(out, [[1.0, 0.0, 0.4]])  # remembered, radius grown by 0.1 m/s
    assert mem(np.zeros((0, 3)), turned, 3.5).shape == (0, 3)  # expired after 2 s
    mem.reset()
    mem(body, facing_it, 0.0)
    assert mem(np.zeros((0, 3)), facing_it, 0.1).shape == (0, 3)  # in view and not detected
    mem.reset()
    mem(body, facing_it, 0.0, velocities=np.array([[1.0, 0.0]]))  # a moving body
    assert mem(np.zeros((0, 3)), turned, 0.4).shape == (1, 3)
    assert mem(np.zeros((0, 3)), turned, 0.8).shape == (0, 3)  # forgotten after 0.5 s
    mem.reset()
    mem(body, facing_it, 0.0)
    moved = np.array([[1.2, 0.1, 0.3]])  # re-detected nearby: replaces, no duplicate
    np.testing.assert_allclose(mem(moved, facing_it, 0.5), moved)
    assert ObstacleMemory(horizon=0.0)(body, turned, 0.0).shape == (1, 3)


def _remembered_after_turning(robot: dict, **overrides) -> int:
    """Keep-out circles on the second tick: a body seen ahead, then 32 degrees off the heading
    after a turn and undetected (32 degrees: inside a 90 degree cone less its 0.1 rad edge,
    outside a 70 degree one)."""
    ctrl = DAVGMPCController(**overrides)
    first = make_info(0.0, 0.0, 0.0, [[3.0, 0.0, 0.3]], goal=(3.0, 3.0))
    first["robot"] = robot
    ctrl.reset(0, first)
    ctrl.act(np.zeros(1), first)
    turned = make_info(0.0, 0.0, np.deg2rad(32.0), [], goal=(3.0, 3.0), t=0.05)
    turned["robot"] = robot
    ctrl.act(np.zeros(1), turned)
    return len(ctrl.keep_out)


def test_memory_uses_the_camera_published_in_info_robot():
    narrow = {**ROBOT, "camera": {"fov": np.deg2rad(70.0), "max_range": 5.0}}
    wide = {**ROBOT, "camera": {"fov": np.deg2rad(90.0), "max_range": 7.0}}
    # 32 degrees off the heading: outside a 70 degree cone (remembered), inside a 90 degree cone
    # where it is not detected (forgotten).
    assert _remembered_after_turning(narrow) == 1
    assert _remembered_after_turning(wide) == 0
    assert _remembered_after_turning(ROBOT) == 0  # no camera in the info: the 90 degree default
    short = {**ROBOT, "camera": {"fov": np.deg2rad(90.0), "max_range": 2.5}}
    assert _remembered_after_turning(short) == 1  # 3 m away: beyond the camera's range
    assert _remembered_after_turning(wide, camera_fov=np.deg2rad(70.0)) == 1  # config overrides
    with pytest.raises(ValueError, match="camera_fov"):
        BaselineConfig(camera_fov=7.0)


def test_config_validation_names_the_field():
    with pytest.raises(ValueError, match="replan"):
        BaselineConfig(replan="sometimes")
    with pytest.raises(ValueError, match="mpc_kind"):
        BaselineConfig(mpc_kind="quadratic")
    with pytest.raises(ValueError, match="margin"):
        BaselineConfig(margin=float("nan"))
    with pytest.raises(ValueError, match="unknown baseline option 'marginn'"):
        DAVGMPCController(marginn=0.1)


def test_reaches_toward_the_goal_without_entering_the_keep_out_circle_in_a_kinematic_loop():
    # Integrate the commanded body velocity (the paper's model) with the controller in the loop.
    ctrl = agents.make("davg_lmpc")
    obstacles = [(0.0, 0.05, 0.4)]  # keep-out radius 0.8 m right on the straight line
    pose = np.array([-2.5, 0.0, 0.0])
    ctrl.reset(0, make_info(*pose, obstacles))
    lim = ROBOT["limits"]
    closest = np.inf
    for k in range(200):
        a = ctrl.act(None, make_info(*pose, obstacles, t=0.05 * k))
        vx = a[0] * (lim["vx_max"] if a[0] > 0 else -lim["vx_min"])
        vy, w = a[1] * lim["vy_max"], a[2] * lim["omega_max"]
        c, s = np.cos(pose[2]), np.sin(pose[2])
        pose = pose + 0.05 * np.array([c * vx - s * vy, s * vx + c * vy, w])
        closest = min(closest, np.hypot(pose[0], pose[1] - 0.05))
    assert np.hypot(pose[0] - 3.0, pose[1]) < 0.5  # arrived
    assert closest > 0.4 + 0.3  # never touched the body (margin may be eaten, not the body)
    assert ctrl.stats.mpc_failures == 0 and ctrl.stats.errors == 0


def _sweep(kind: str, n: int) -> tuple[np.ndarray, int]:
    ctrl = DAVGMPCController(mpc_kind=kind)
    obstacles = [(0.0, 0.25, 0.3)]  # keep-out radius 0.7 m
    xs = np.linspace(-1.2, -0.2, n)
    ctrl.reset(0, make_info(xs[0], 0.0, 0.0, obstacles))
    acts = np.array(
        [ctrl.act(None, make_info(x, 0.0, 0.0, obstacles, t=0.05 * k)) for k, x in enumerate(xs)]
    )
    inside = np.hypot(xs, 0.25) < 0.7
    assert ctrl.stats.mpc_failures == 0 and ctrl.stats.errors == 0
    assert ctrl.stats.planner_status.get("start_inside", 0) > 0
    return acts, int(np.flatnonzero(np.diff(inside))[0])


@pytest.mark.parametrize("kind", ["linear", "nonlinear"])
def test_command_is_continuous_when_noise_moves_the_estimate_into_a_keep_out_circle(kind):
    # The estimate creeps across the circle boundary; a switching controller (track -> avoid)
    # shows a fixed jump there whatever the step. cf-MPC's single formulation gives a change that
    # shrinks with the step: halving the step roughly halves the largest change near the crossing.
    # (Deeper inside, DAVG's exit vertex switches once, a discrete planner choice; the MPC keeps
    # that step bounded, checked by the whole-sweep bound.)
    changes = []
    for n, half_window in ((101, 1), (201, 2)):  # +-1 cm around the crossing
        acts, cross = _sweep(kind, n)
        d = np.abs(np.diff(acts[:, :3], axis=0)).max(axis=1)
        changes.append(d[cross - half_window : cross + half_window + 1].max())
        assert d.max() < 0.25  # never a mode switch (stop, reversal) anywhere in the sweep
    assert changes[0] < 0.1
    assert changes[1] < 0.75 * changes[0]


class FailingMPC:
    config = BaselineConfig().mpc_config

    def __init__(self):
        self.calls = 0

    def solve(self, x0, x_ref, u_ref, obstacles):
        self.calls += 1
        n = self.config.horizon
        return MPCSolution(
            np.zeros((n, 3)),
            np.tile(x0, (n + 1, 1)),
            np.zeros(len(obstacles)),
            0.0,
            MPCStatus.FAILED,
            0,
            0.0,
        )

    def reset(self):
        pass


def test_mpc_failure_and_pipeline_exceptions_give_a_safe_stop_not_a_crash():
    ctrl = agents.make("davg_lmpc")
    info = make_info(-2.0, 0.0, 0.0, [(0.0, 0.0, 0.3)])
    ctrl.reset(0, info)
    ctrl.mpc = FailingMPC()
    a = ctrl.act(None, info)
    np.testing.assert_allclose(a[:3], 0.0)
    assert ctrl.stats.mpc_failures == 1
    broken = make_info(-2.0, 0.0, 0.0, [(0.0, 0.0, 0.3)])
    broken["estimate"]["pose"] = np.array([np.nan, 0.0, 0.0])  # planner input error
    a = ctrl.act(None, broken)
    assert np.all(np.isfinite(a)) and np.allclose(a[:3], 0.0)
    assert ctrl.stats.errors == 1 and "ValueError" in ctrl.stats.last_error
    del broken["estimate"]  # a malformed info dict
    assert np.allclose(ctrl.act(None, broken)[:3], 0.0) and ctrl.stats.errors == 2


def test_unknown_ball_means_searching_and_turning_at_the_search_point():
    ctrl = agents.make("davg_lmpc", search="pattern")
    far = make_info(-4.0, 0.0, 0.0, [], goal=None)
    ctrl.reset(0, far)
    a = ctrl.act(None, far)
    assert a[0] > 0.05  # walks toward the centre spot
    at = make_info(0.0, 0.0, 0.0, [], goal=None, t=1.0)
    a = ctrl.act(None, at)
    np.testing.assert_allclose(a[:2], 0.0)
    assert a[2] > 0  # turns on the spot
    assert ctrl.stats.searching == 2


def test_spinning_to_search_drops_the_stale_horizon_and_search_points_get_no_kick():
    ctrl = DAVGMPCController(kick=True, search="pattern")
    near = make_info(0.45, 0.0, np.pi, [], goal=None)  # near the centre spot, not yet there
    ctrl.reset(0, near)
    a = ctrl.act(None, near)
    assert ctrl.solution is not None  # walking: an MPC horizon exists
    assert a[3] <= 0.0  # a search point is not the ball: no kick
    at = make_info(0.0, 0.0, 0.0, [], goal=None, t=0.05)
    ctrl.act(None, at)  # turning on the spot: no horizon, so draw() shows none
    assert ctrl.solution is None
    ov = RecordingOverlay()
    ctrl.draw(ov)
    from agents.baseline.controller import HORIZON

    assert all(c != HORIZON for _, c in ov.lines)
    at_ball = make_info(0.45, 0.0, np.pi, [], goal=(0.0, 0.0), t=0.1)
    assert ctrl.act(None, at_ball)[3] > 0.0  # at the real ball it kicks


class RecordingOverlay:
    def __init__(self):
        self.lines, self.rings = [], []

    def polyline(self, points, color=(0, 0, 0), width=2):
        self.lines.append((np.asarray(points), color))

    def circles(self, centres, radius, color=(0, 0, 0)):
        self.rings.append((np.asarray(centres), radius, color))


def test_draw_shows_new_and_old_path_and_the_mpc_horizon():
    ctrl = agents.make("davg_lmpc")
    obstacles = [(0.0, 0.1, 0.4)]
    ctrl.reset(0, make_info(-2.0, 0.0, 0.0, obstacles))
    ctrl.act(None, make_info(-2.0, 0.0, 0.0, obstacles))
    ctrl.act(None, make_info(-1.95, 0.0, 0.0, obstacles, t=0.05))
    ov = RecordingOverlay()
    ctrl.draw(ov)
    colours = [c for _, c in ov.lines]
    from agents.baseline.controller import HORIZON, NEW_PATH, OLD_PATH

    assert colours == [OLD_PATH, NEW_PATH, HORIZON]
    new_path = ov.lines[1][0]
    np.testing.assert_allclose(new_path[0], [-1.95, 0.0])
    np.testing.assert_allclose(new_path[-1], [3.0, 0.0])
    assert ov.lines[2][0].shape == (ctrl.mpc.config.horizon + 1, 2)
    assert any(np.isclose(r, 0.8) for _, r, _ in ov.rings)  # keep-out circle drawn


def test_on_invalidation_keeps_the_path_until_an_obstacle_blocks_it():
    ctrl = DAVGMPCController(replan="on_invalidation", max_path_age=10.0)
    ctrl.reset(0, make_info(-3.0, 0.0, 0.0, []))
    for k in range(5):
        ctrl.act(None, make_info(-3.0 + 0.02 * k, 0.0, 0.0, [], t=0.05 * k))
    assert ctrl.stats.replans == 1
    ctrl.act(None, make_info(-2.9, 0.0, 0.0, [(0.0, 0.0, 0.3)], t=0.3))  # sudden obstacle
    assert ctrl.stats.replans == 2
    assert segments_clear(ctrl.path, np.array([[0.0, 0.0, 0.7]]))
    ctrl.act(None, make_info(-2.9, 0.0, 0.0, [(0.0, 0.0, 0.3)], goal=(3.0, 1.0), t=0.35))
    assert ctrl.stats.replans == 3  # the ball moved


def test_replan_geometry_helpers_against_hand_values():
    w = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    d, i = project_on_polyline(np.array([1.0, 0.5]), w)
    assert (d, i) == (0.5, 0)
    d, i = project_on_polyline(np.array([2.5, 1.0]), w)
    assert np.isclose(d, 0.5) and i == 1
    assert segments_clear(w, np.array([[1.0, 1.0, 0.9]]))
    assert not segments_clear(w, np.array([[1.0, 1.0, 1.1]]))
    assert segments_clear(w, np.zeros((0, 3)))


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda: ObstacleMemory(horizon=-1.0), r"memory horizon must be finite and >= 0 s"),
        (lambda: ObstacleMemory(fov=7.0), r"memory fov must be finite and in \(0, 2 pi\]"),
        (lambda: ObstacleMemory(match_distance=np.nan), r"memory match_distance .* > 0 m"),
        (lambda: SearchPattern(arrive=0.0), r"arrive must be finite and > 0 m"),
        (lambda: SearchPattern(arrive=np.inf), r"arrive must be finite and > 0 m"),
        (lambda: SearchPattern(omega=-1.0), r"omega must be finite and > 0 rad/s"),
        (
            lambda: PotentialField(speed_fraction=1.5),
            r"speed_fraction must be finite and in \(0, 1\]",
        ),
        (lambda: PotentialField(repulsion=-0.1), r"repulsion must be finite and >= 0"),
        (lambda: PotentialField(influence=np.inf), r"influence must be finite and > 0 m"),
    ],
)
def test_validation_messages_name_the_argument_and_the_allowed_range(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_mpc_obstacle_slots_default_follows_the_mpc_kind():
    """LMPC: the 4 nearest keep-out circles; NMPC keeps 8 — also when the kind is overridden."""
    assert agents.make("davg_lmpc").config.mpc_config.max_obstacles == 4
    assert agents.make("davg_nmpc").config.mpc_config.max_obstacles == 8
    cfg = dataclasses.replace(BaselineConfig(), mpc_kind="nonlinear")
    assert cfg.mpc_config.max_obstacles == 8
    mine = MPCConfig(max_obstacles=6)
    assert BaselineConfig(mpc=mine).mpc_config is mine
    with pytest.raises(ValueError, match="mpc must be an MPCConfig or None"):
        BaselineConfig(mpc="fast")
