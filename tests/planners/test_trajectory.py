"""Timed linear interpolation of DAVG paths (planners.trajectory)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.davg import DAVGConfig, DAVGPlanner
from planners.trajectory import (
    Reference,
    TrajectoryConfig,
    path_duration,
    path_knots,
    sample_path,
)


def rollout(x0: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """The paper's discrete humanoid model, section III-A."""
    xs = [np.asarray(x0, dtype=float)]
    for uk in u:
        th = xs[-1][2]
        rot = np.array(
            [[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]]
        )
        xs.append(xs[-1] + rot @ uk * dt)
    return np.array(xs)


def test_config_validation() -> None:
    assert TrajectoryConfig() == TrajectoryConfig(nominal_speed=1.0, turn_rate=1.5)
    for field in ("nominal_speed", "turn_rate"):
        for bad in (0.0, -1.0, math.nan, math.inf):
            with pytest.raises(ValueError, match=field):
                TrajectoryConfig(**{field: bad})
    with pytest.raises(AttributeError):
        TrajectoryConfig().turn_rate = 2.0  # type: ignore[misc]


def test_duration_counts_walking_and_turning() -> None:
    cfg = TrajectoryConfig(nominal_speed=0.5, turn_rate=2.0)
    wp = [[0, 0], [2, 0], [2, 1]]
    assert path_duration(wp, 0.0, cfg) == pytest.approx(2 / 0.5 + (math.pi / 2) / 2 + 1 / 0.5)
    assert path_duration(wp, math.pi, cfg, goal_heading=0.0) == pytest.approx(
        math.pi / 2 + 4 + math.pi / 4 + 2 + math.pi / 4
    )
    assert path_duration([[1, 1]], 0.0, cfg) == 0.0


def test_states_follow_path_and_face_segments() -> None:
    wp = np.array([[0, 0], [1, 0], [1, 1]], dtype=float)
    ref = sample_path(wp, 0.0, 0.25, 12, TrajectoryConfig(1.0, 1.5), goal_heading=math.pi)
    assert isinstance(ref, Reference)
    assert ref.t.shape == (13,) and ref.x.shape == (13, 3) and ref.u.shape == (12, 3)
    np.testing.assert_allclose(ref.t, 0.25 * np.arange(13))
    np.testing.assert_allclose(
        ref.x[:5], np.column_stack([np.arange(5) / 4, np.zeros(5), np.zeros(5)]), atol=1e-12
    )
    # At the corner it turns in place at the turn rate (ω = 1.5), then walks north facing π/2.
    np.testing.assert_allclose(ref.u[4:8], [[0, 0, 1.5]] * 4, atol=1e-12)
    np.testing.assert_allclose(ref.x[10:, 2], math.pi / 2)
    np.testing.assert_allclose(ref.u[9:], [[1, 0, 0]] * 3, atol=1e-12)


def test_inputs_reproduce_states_with_the_discrete_model() -> None:
    rng = np.random.default_rng(7)
    obstacles = np.column_stack(
        [rng.uniform(-4, 4, 6), rng.uniform(-3, 3, 6), rng.uniform(0.3, 0.8, 6)]
    )
    path = DAVGPlanner(DAVGConfig(n_sides=10)).plan((-6, 0, 2.5), (6, 1, -1.0), obstacles)
    for dt in (0.05, 0.25, 0.7):
        ref = sample_path(path.waypoints, 2.5, dt, 80, goal_heading=-1.0)
        np.testing.assert_allclose(rollout(ref.x[0], ref.u, dt), ref.x, atol=1e-9)


def test_holds_goal_after_end_and_unwraps_heading() -> None:
    wp = [[0, 0], [-1, 0.0]]
    ref = sample_path(wp, 3.0, 0.5, 20, goal_heading=-3.0)
    assert ref.x[-1, :2].tolist() == [-1.0, 0.0]
    np.testing.assert_allclose(ref.u[-3:], 0.0)
    # Headings continuous: 3.0 → π → 2π − 3.0 (i.e. -3.0 unwrapped), never jumping by 2π.
    assert np.max(np.abs(np.diff(ref.x[:, 2]))) < 1.0
    assert ref.x[-1, 2] == pytest.approx(2 * math.pi - 3.0)


def test_elapsed_offsets_the_samples() -> None:
    wp = [[0, 0], [4, 0]]
    late = sample_path(wp, 0.0, 0.5, 4, elapsed=1.0)
    np.testing.assert_allclose(late.x[:, 0], [1.0, 1.5, 2.0, 2.5, 3.0])
    np.testing.assert_allclose(late.t, [1.0, 1.5, 2.0, 2.5, 3.0])


def test_knots_skip_repeated_waypoints() -> None:
    times, poses = path_knots([[0, 0], [0, 0], [1, 0]], 0.0, TrajectoryConfig())
    assert times.tolist() == [0.0, 1.0] and poses.shape == (2, 3)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"waypoints": [[0, 0, 0]]}, "waypoints"),
        ({"waypoints": [[0, math.nan]]}, "waypoints"),
        ({"dt": 0.0}, "dt"),
        ({"n_steps": 0}, "n_steps"),
        ({"n_steps": 2.5}, "n_steps"),
        ({"start_heading": math.inf}, "start_heading"),
        ({"goal_heading": math.nan}, "goal_heading"),
        ({"elapsed": -1.0}, "elapsed"),
    ],
)
def test_bad_input(kwargs: dict, name: str) -> None:
    args = {"waypoints": [[0, 0], [1, 0]], "start_heading": 0.0, "dt": 0.1, "n_steps": 5} | kwargs
    with pytest.raises(ValueError, match=name):
        sample_path(**args)


# ------------------------------------------------------------------------------ speed profile
PROFILE = TrajectoryConfig(speed_profile=True, max_speed=2.0, max_accel=1.5, lateral_speed=0.6)


def test_profile_off_keeps_the_paper_timing_and_top_speed_names_the_mode() -> None:
    wp = [[0, 0], [2, 0], [2, 1]]
    plain = sample_path(wp, 0.0, 0.25, 20, TrajectoryConfig(1.2), start_speed=2.0)
    same = sample_path(wp, 0.0, 0.25, 20, TrajectoryConfig(1.2))
    np.testing.assert_array_equal(plain.x, same.x)  # the profile's arguments are ignored
    assert TrajectoryConfig(1.2).top_speed == 1.2 and PROFILE.top_speed == 2.0
    for name, bad in (("max_speed", 0.0), ("max_accel", -1.0), ("walk_turn", 4.0)):
        with pytest.raises(ValueError, match=name):
            TrajectoryConfig(speed_profile=True, **{name: bad})


def test_profile_accelerates_to_top_speed_and_stops_at_the_goal() -> None:
    dt = 0.05
    ref = sample_path([[0, 0], [8, 0]], 0.0, dt, 200, PROFILE)
    speed = ref.u[:, 0]
    assert speed.max() == pytest.approx(2.0)
    assert np.all(np.abs(np.diff(speed)) <= 1.5 * dt + 1e-9)  # |a| <= max_accel
    assert ref.x[-1, 0] == pytest.approx(8.0) and speed[-1] == 0.0
    assert np.all(np.diff(ref.x[:, 0]) >= -1e-12)  # never overshoots and comes back
    # Time: two ramps of 4/3 s and 4/3 m each, then 16/3 m at 2 m/s.
    assert path_duration([[0, 0], [8, 0]], 0.0, PROFILE) == pytest.approx(8 / 3 + 8 / 3)
    moving = sample_path([[0, 0], [8, 0]], 0.0, dt, 4, PROFILE, start_speed=2.0)
    np.testing.assert_allclose(moving.u[:, 0], 2.0)  # a walking robot keeps its speed


def test_profile_slows_for_corners_by_their_turn_and_turns_sharp_ones_on_the_spot() -> None:
    dt = 0.02

    def corner_speed(angle: float) -> float:
        wp = [[0, 0], [4, 0], [4 + 4 * math.cos(angle), 4 * math.sin(angle)]]
        ref = sample_path(wp, 0.0, dt, 600, PROFILE, start_speed=2.0)
        at = np.argmin(np.hypot(ref.x[:, 0] - 4.0, ref.x[:, 1]))
        return float(np.hypot(*(ref.x[at + 1, :2] - ref.x[at, :2])) / dt)

    gentle, medium, sharp = corner_speed(0.3), corner_speed(1.2), corner_speed(2.5)
    assert gentle > medium > 0.5 and sharp < 0.1
    assert medium <= 0.6 / math.sin(0.6) + 0.05  # the sideways part within lateral_speed
    wp = np.array([[0, 0], [4, 0], [4, 4]], dtype=float)
    ref = sample_path(wp, 0.0, dt, 600, PROFILE)
    assert np.all(np.abs(ref.u[:, 2]) <= PROFILE.turn_rate + 1e-9)


def test_profile_inputs_reproduce_states_and_caps_hold_at_waypoints() -> None:
    rng = np.random.default_rng(11)
    obstacles = np.column_stack(
        [rng.uniform(-4, 4, 6), rng.uniform(-3, 3, 6), rng.uniform(0.3, 0.8, 6)]
    )
    path = DAVGPlanner(DAVGConfig(n_sides=10)).plan((-6, 0, 0.3), (6, 1, 0.0), obstacles)
    for dt in (0.05, 0.25):
        ref = sample_path(path.waypoints, 0.3, dt, 120, PROFILE, start_speed=1.0)
        np.testing.assert_allclose(rollout(ref.x[0], ref.u, dt), ref.x, atol=1e-9)
    wp = np.array([[0, 0], [3, 0], [6, 0]], dtype=float)
    capped = sample_path(wp, 0.0, 0.02, 400, PROFILE, speed_limits=[np.inf, 0.8, np.inf])
    near = np.abs(capped.x[:-1, 0] - 3.0) < 0.02
    assert near.any() and np.all(capped.u[near, 0] <= math.sqrt(0.8**2 + 2 * 1.5 * 0.04))
    with pytest.raises(ValueError, match="speed_limits"):
        sample_path(wp, 0.0, 0.1, 5, PROFILE, speed_limits=[1.0, 1.0])


def _vertex_speeds_oracle(pts, start_heading, cfg, start_speed, caps):
    """The profile's vertex speeds as first written (numpy over the vertices), kept literal as
    the oracle of the plain-float :func:`vertex_speeds`."""
    pts, caps = np.asarray(pts, float), np.asarray(caps, float)
    d = np.diff(pts, axis=0)
    length = np.hypot(d[:, 0], d[:, 1])
    keep = length > 0.0
    vertex = np.concatenate(([True], keep))
    pts, caps = pts[vertex], caps[vertex]
    seg, length = d[keep], length[keep]
    n = len(length)
    phi = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.remainder(np.diff(np.concatenate(([start_heading], phi))) + np.pi, 2 * np.pi)
    turn -= np.pi
    in_place = np.abs(turn) > cfg.walk_turn
    if n:
        in_place[0] = abs(turn[0]) > cfg.walk_turn * min(1.0, start_speed / cfg.lateral_speed)
    v = np.minimum(np.full(n + 1, cfg.max_speed), caps)
    with np.errstate(divide="ignore"):
        lateral = cfg.lateral_speed / np.sin(0.5 * np.abs(turn))
        prev = np.concatenate((length[:1], length[:-1]))
        fit = cfg.turn_rate * np.minimum(length, prev) / np.abs(turn)
        start = min(start_speed, cfg.lateral_speed / abs(np.sin(turn[0]))) if n else 0.0
    v[:n] = np.minimum(v[:n], np.minimum(lateral, fit))
    v[0] = min(v[0], start)
    v[:n][in_place] = 0.0
    v[n] = 0.0
    for i in range(1, n + 1):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2 * cfg.max_accel * length[i - 1]))
    for i in range(n - 1, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2 * cfg.max_accel * length[i]))
    return pts, length, turn, in_place, v


def test_vertex_speeds_equal_the_numpy_oracle_on_random_paths() -> None:
    from planners.speed_profile import vertex_speeds

    rng = np.random.default_rng(5)
    for trial in range(300):
        m = int(rng.integers(1, 8))
        pts = rng.uniform(-5, 5, (m, 2))
        if m > 2 and trial % 5 == 0:
            pts[1] = pts[0]  # a repeated waypoint is dropped
        caps = np.where(rng.random(m) < 0.5, np.inf, rng.uniform(0.2, 2.5, m))
        heading, v0 = float(rng.uniform(-4, 4)), float(rng.uniform(0, 2.5))
        got = vertex_speeds(pts.tolist(), heading, PROFILE, v0, caps.tolist())
        want = _vertex_speeds_oracle(pts, heading, PROFILE, v0, caps)
        np.testing.assert_allclose(np.asarray(got[0]).reshape(-1, 2), want[0])
        for g, w in zip(got[1:5], want[1:], strict=True):
            np.testing.assert_allclose(np.asarray(g, float), np.asarray(w, float), atol=1e-12)
