"""Active search of the baseline: the seen map against a literal oracle, the greedy choice, the
lost-ball check, and in the env: faster first sight than the fixed pattern, deterministic."""

from __future__ import annotations

import math
import statistics

import gymnasium as gym
import numpy as np
import pytest

import agents
import soccer_env  # noqa: F401  (registers the envs)
from agents.baseline import BaselineConfig, DAVGMPCController
from agents.baseline.active_search import ActiveSearch, LostBall, SearchParams
from agents.baseline.seen_map import SeenMap, wedge_mask
from soccer_env.scenarios.families import draw_instance

FOV = math.radians(90.0)


def literal_visible(centres, pose, fov, view_range, bodies=()):
    """The wedge and the shadows cell by cell with angles (the oracle)."""
    out = []
    for cx, cy in centres:
        dx, dy = cx - pose[0], cy - pose[1]
        d = math.hypot(dx, dy)
        bearing = math.remainder(math.atan2(dy, dx) - pose[2], 2 * math.pi) if d > 0 else 0.0
        ok = d <= view_range and abs(bearing) <= fov / 2
        for bx, by, r in bodies:
            ex, ey = bx - pose[0], by - pose[1]
            db = math.hypot(ex, ey)
            between = math.remainder(math.atan2(dy, dx) - math.atan2(ey, ex), 2 * math.pi)
            if db < d and abs(between) < math.asin(min(1.0, r / db)):
                ok = False
        out.append(ok)
    return np.array(out)


def test_seen_map_cells_cover_the_pitch_centred():
    m = SeenMap(14.0, 9.0, 0.5)
    assert m.shape == (28, 18) and m.centres.shape == (504, 2)
    assert m.centres[:, 0].min() == pytest.approx(-6.75) and m.centres[:, 1].max() == 4.25
    assert not m.seen.any()


@pytest.mark.parametrize("fov", [math.radians(70.0), FOV, math.radians(200.0)])
def test_seen_map_marks_exactly_the_cells_inside_the_wedge_and_range(fov):
    rng = np.random.default_rng(3)
    m = SeenMap(14.0, 9.0, 0.5, fov, 4.0, looks=1)
    for _ in range(20):
        pose = rng.uniform([-7, -4.5, -4], [7, 4.5, 4])
        m.reset()
        m.mark(pose)
        expected = literal_visible(m.centres, pose, fov, 4.0)
        assert expected.any()
        np.testing.assert_array_equal(m.seen, expected)


def test_perceived_bodies_shadow_the_cells_behind_them():
    m = SeenMap(14.0, 9.0, 0.5, FOV, 7.0)
    pose = np.array([-5.01, 0.013, 0.002])  # off the cells' diagonals: no exact edge cases
    bodies = np.array([[-3.0, 0.0, 0.5], [-2.0, 2.0, 0.3], [np.nan, 0.0, 0.3]])
    vis = m.visible(pose, bodies)
    np.testing.assert_array_equal(vis, literal_visible(m.centres, pose, FOV, 7.0, bodies[:2]))
    behind = np.hypot(m.centres[:, 0] - 0.25, m.centres[:, 1] - 0.25) < 0.1
    assert not vis[behind].any() and m.visible(pose)[behind].all()  # (0.25, 0.25) is hidden


def test_a_cell_counts_as_seen_after_looks_ticks():
    m = SeenMap(14.0, 9.0, 0.5, FOV, 7.0, looks=3)
    pose = np.array([0.01, 0.02, 0.003])
    m.mark(pose)
    m.mark(pose)
    assert not m.seen.any()
    m.mark(pose)
    np.testing.assert_array_equal(m.seen, literal_visible(m.centres, pose, FOV, 7.0))


def test_turn_gains_count_the_unseen_cells_the_wedge_sweeps():
    search = ActiveSearch(SeenMap(14.0, 9.0, 0.5, FOV, 5.0))
    pose = np.array([1.0, -0.5, 0.4])
    unseen = np.ones(504, dtype=bool)
    unseen[::3] = False
    gains = search.turn_gains(pose, unseen)
    c = search.map.centres
    for turn, gain in zip(search._turns, gains, strict=True):
        count = 0
        for j in np.flatnonzero(unseen):
            dx, dy = c[j, 0] - pose[0], c[j, 1] - pose[1]
            if math.hypot(dx, dy) > 5.0:
                continue
            b = math.remainder(math.atan2(dy, dx) - pose[2], 2 * math.pi)
            swept = (b + FOV / 2) % (2 * math.pi) if turn > 0 else (FOV / 2 - b) % (2 * math.pi)
            count += FOV < swept <= abs(turn) + FOV
        assert gain == count
    assert len(search._turns) == 12  # +-45 .. +-270 degrees (a 90 degree view)


def test_a_ball_behind_is_looked_for_by_turning_first_then_by_walking():
    search = ActiveSearch(SeenMap(14.0, 9.0, 0.5, FOV, 6.5), SearchParams(speed=2.0))
    goal, omega = search.step(np.array([0.0, 0.0, 0.0]), 0.0)
    assert goal is None and abs(omega) == 2.0  # from the centre spot: turning is cheapest
    # Once the surroundings are seen, the best next view is somewhere to walk to.
    for k in range(40):
        search.map.mark(np.array([0.0, 0.0, k * np.pi / 20]))
    goal, _ = search.step(np.array([0.0, 0.0, 0.0]), 10.0)
    assert goal is not None and np.hypot(*goal) > 1.0


def test_walk_gain_adds_exactly_the_cells_swept_on_the_way_to_each_view():
    search = ActiveSearch(SeenMap(14.0, 9.0, 0.5, FOV, 6.5), SearchParams(walk_gain=True))
    pose = np.array([-5.0, 0.0, 0.0])
    unseen = ~search.map.seen
    gains = search._with_walk(pose, unseen)
    final = (search._views > 0).sum(axis=1)
    assert (gains >= final).all() and (gains > final).any()
    # The literal union for one candidate: its wedge, and the walk's wedges at half and end.
    c = int(np.argmax(gains - final))
    x, y, _ = search.candidates[c]
    way = np.arctan2(y - pose[1], x - pose[0])
    union = wedge_mask(search.map.centres, search.candidates[c], FOV, 6.5)
    for f in (0.5, 1.0):
        at = (pose[0] + f * (x - pose[0]), pose[1] + f * (y - pose[1]), way)
        union |= wedge_mask(search.map.centres, np.array(at), FOV, 6.5)
    assert gains[c] == union.sum()


def test_choice_keeps_its_goal_within_the_hysteresis_and_view_poses_avoid_keep_out():
    search = ActiveSearch(SeenMap(14.0, 9.0, 0.5, FOV, 6.5), SearchParams(period=0.5))
    pose = np.array([-6.0, -4.0, np.pi / 4])
    for k in range(40):
        search.map.mark(np.array([-6.0, -4.0, k * np.pi / 20]))
    goal, _ = search.step(pose, 0.0)
    assert goal is not None
    first, choices = search.goal, search.choices
    search.step(pose + np.array([0.05, 0.05, 0.0]), 0.6)  # re-chosen: the same view still wins
    assert search.goal == first and search.choices == choices
    blocked = np.array([[goal[0], goal[1], 0.8]])
    search.reset()
    for k in range(40):
        search.map.mark(np.array([-6.0, -4.0, k * np.pi / 20]))
    other, _ = search.step(pose, 0.0, keep_out=blocked)
    assert other is not None and np.hypot(*(other - goal)) > 0.8


def test_map_starts_over_when_everything_was_seen_without_the_ball():
    search = ActiveSearch(SeenMap(2.0, 2.0, 0.5, 2 * np.pi, 10.0, looks=1))
    search.map.mark(np.zeros(3))
    assert search.map.seen.all()
    search.step(np.zeros(3), 0.0)
    assert not search.map.seen.all()  # cleared: look again


def test_lost_ball_is_refuted_after_looks_ticks_in_view_unless_shadowed():
    lost = LostBall(FOV, 6.0, looks=3)
    ball = np.array([3.0, 0.0])
    facing, away = np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, np.pi])
    assert not lost.update(ball, True, facing)  # seen: fine
    assert not any(lost.update(ball, False, away) for _ in range(10))  # not looked at
    assert not lost.update(ball, False, facing) and not lost.update(ball, False, facing)
    assert lost.update(ball, False, facing)  # third look without a detection
    assert lost.update(ball, False, away)  # stays refuted while the estimate is the same
    assert not lost.update(ball + 0.5, False, away)  # a new estimate: believed again
    lost.reset()
    body = np.array([[1.5, 0.0, 0.3]])
    assert not any(lost.update(ball, False, facing, body) for _ in range(10))  # hidden
    assert not lost.update(None, False, facing)


def _info(x, y, th, target, visible, t=0.0):
    tgt = None if target is None else np.asarray(target, dtype=float)
    return {
        "estimate": {
            "pose": np.array([x, y, th]),
            "velocity": np.zeros(3),
            "ball": tgt,
            "ball_visible": visible,
            "ball_age": 0.0 if visible else 1.0,
            "obstacles": np.zeros((0, 3)),
            "obstacle_velocity": np.zeros((0, 2)),
        },
        "robot": {"radius": 0.3, "camera": {"fov": FOV, "max_range": 7.0}},
        "target": tgt,
        "time": t,
    }


def test_controller_searches_again_when_the_last_known_ball_is_not_there():
    ctrl = DAVGMPCController(search="active")
    ctrl.reset(0, _info(0.0, 0.0, 0.0, (3.0, 0.0), True))
    ctrl.act(None, _info(0.0, 0.0, 0.0, (3.0, 0.0), True))
    assert ctrl.stats.searching == 0 and ctrl._goals.is_ball
    for k in range(1, 4):  # looked at its place three times: it is gone
        ctrl.act(None, _info(0.0, 0.0, 0.0, (3.0, 0.0), False, 0.05 * k))
    assert ctrl.stats.searching == 1 and not ctrl._goals.is_ball
    ctrl.act(None, _info(0.0, 0.0, 0.0, (-2.0, 1.0), True, 0.25))  # seen elsewhere
    assert ctrl._goals.is_ball and ctrl.stats.searching == 1
    pattern = DAVGMPCController(search="pattern")  # the old behaviour: trusts the estimate
    pattern.reset(0, _info(0.0, 0.0, 0.0, (3.0, 0.0), True))
    for k in range(5):
        pattern.act(None, _info(0.0, 0.0, 0.0, (3.0, 0.0), False, 0.05 * k))
    assert pattern.stats.searching == 0


def test_search_config_is_validated():
    for bad in ({"search": "spiral"}, {"search_looks": 0}, {"search_cell": 0.0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            BaselineConfig(**bad)
    with pytest.raises(ValueError, match="search_turn_rate"):
        BaselineConfig(search_turn_rate=-1.0)


# ------------------------------------------------------------------------------ in the env
LIMIT = 20.0  # s of search counted at most (a miss counts as this)


def _hidden_ball_instances(n: int) -> list[int]:
    """open_field train instances whose ball starts behind the robot or beyond camera range."""
    out = []
    i = 0
    while len(out) < n:
        if draw_instance("open_field", "train", i).params["ball_place"] in ("behind", "far"):
            out.append(i)
        i += 1
    return out


def _first_sight(ctrl, index: int, actions: list | None = None) -> float:
    sc = draw_instance("open_field", "train", index).scenario
    env = gym.make(
        "soccer_env/GoToBall-v0",
        scenario=sc,
        perception="default",
        disable_env_checker=True,
        info_mode="full",
    )
    obs, info = env.reset(seed=index)
    ctrl.reset(index, info)
    while info["time"] < LIMIT:
        a = ctrl.act(obs, info)
        if actions is not None:
            actions.append(a)
        obs, _, term, trunc, info = env.step(a)
        if info["estimate"]["ball_visible"]:
            return float(info["time"])
        if term or trunc:
            break
    env.close()
    return LIMIT


def test_active_search_sees_a_hidden_ball_sooner_than_the_pattern():
    idx = _hidden_ball_instances(30)
    found = {}
    for kind in ("pattern", "active"):
        ctrl = agents.make("davg_lmpc", search=kind)
        found[kind] = [_first_sight(ctrl, i) for i in idx]
    med = {k: statistics.median(v) for k, v in found.items()}
    within = {k: sum(t <= 10.0 for t in v) / len(v) for k, v in found.items()}
    # Measured: medians 1.35 s (active) vs 3.9 s (pattern); within 10 s 97 % vs 93 %.
    assert med["active"] < 0.5 * med["pattern"], med
    assert within["active"] >= within["pattern"] and within["active"] >= 0.9, within
    faster = sum(a < p for a, p in zip(found["active"], found["pattern"], strict=True))
    assert faster >= 0.7 * len(idx), (faster, found)


def test_active_search_is_deterministic():
    i = _hidden_ball_instances(1)[0]
    runs = []
    for _ in range(2):
        acts: list = []
        t = _first_sight(agents.make("davg_lmpc", search="active"), i, acts)
        runs.append((t, np.array(acts)))
    assert runs[0][0] == runs[1][0]
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
