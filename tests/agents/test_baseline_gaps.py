"""Gap sweep (where the baseline goes through between two bodies) and the occlusion-aware
scoring of the active search's view poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

import agents
from agents.baseline import OLD_BASELINE
from agents.baseline.active_search import ActiveSearch, SearchParams, shadowed_from
from agents.baseline.seen_map import SeenMap, shadowed
from agents.baseline.sweep import format_sweep, gap_scene, run_gap


def test_gap_scene_leaves_the_requested_free_width():
    scene = gap_scene(0.9, radius=0.4)
    (a, b) = (h["position"] for h in scene["humans"])
    assert math.isclose(abs(a[1] - b[1]) - 2 * 0.4, 0.9)
    assert a[0] == b[0] == 0.0 and scene["ball"][1] == 0.0


def test_the_perception_margin_opens_a_gap_the_blanket_margin_closes():
    # 0.9 m free between two r = 0.4 m bodies: 0.15 m a side for a 0.6 m robot. The old margin
    # (0.10 + 0.05 plan inflation) detours; the perception-derived one (0.07 + 0.02) goes
    # through, without contact (4 of these 5 seeds through, 0 collisions).
    seeds = range(5)
    # With the old constant-speed reference: the profile's tracking needs more room (the sweep
    # with it: 0.9 m 5/5 through but 1 collision).
    old = run_gap(lambda: agents.make("davg_lmpc", **OLD_BASELINE), 0.9, seeds)
    new = run_gap(
        lambda: agents.make("davg_lmpc", **OLD_BASELINE, margin=0.07, plan_inflation=0.02),
        0.9,
        seeds,
    )
    assert old.passed == 0 and old.successes == 5
    assert new.passed >= 3 and new.collisions == 0 and new.successes == 5
    assert new.time_to_ball < old.time_to_ball
    text = format_sweep({"old": [old], "new": [new]})
    assert "0/5 through" in text and f"{new.passed}/5 through, 0 coll" in text


def test_shadows_from_many_origins_equal_the_single_origin_test():
    rng = np.random.default_rng(3)
    points = rng.uniform(-5, 5, (60, 2))
    origins = rng.uniform(-5, 5, (7, 2))
    bodies = np.column_stack((rng.uniform(-4, 4, (5, 2)), rng.uniform(0.2, 0.8, 5)))
    got = shadowed_from(points, origins, bodies)
    for o, origin in enumerate(origins):
        np.testing.assert_array_equal(got[o], shadowed(points, origin, bodies))
    assert got.any() and not got.all()
    assert not shadowed_from(points, origins, np.zeros((0, 3))).any()


def test_view_poses_behind_a_body_score_less_with_occlusion_and_the_bound_is_exact():
    def search(occlusion: bool) -> ActiveSearch:
        seen = SeenMap(14.0, 9.0, 0.5, math.radians(70.0), 6.5, 3)
        return ActiveSearch(seen, SearchParams(occlusion=occlusion))

    plain, occl = search(False), search(True)
    pose = np.array([-6.0, 0.0, 0.0])
    # A wall of bodies 1 m in front of the view position (-4.5, 0) facing +x.
    wall = np.array([[-3.5, y, 0.45] for y in np.arange(-1.5, 1.6, 0.75)])
    cand = plain.candidates
    at = (np.abs(cand[:, 0] + 4.5) < 0.8) & (np.abs(cand[:, 1]) < 0.8) & (np.abs(cand[:, 2]) < 1e-9)
    k = int(np.flatnonzero(at)[0])
    unseen = ~plain.map.seen
    every = occl._occluded_gains(unseen, wall).ravel()  # all positions, no bound
    free = plain._views @ unseen.astype(np.float32)
    assert every[k] < 0.6 * free[k]  # most of that wedge is behind the wall
    assert np.all(every <= free + 1e-6)  # occlusion only ever hides cells
    _, view_plain = plain._scores(pose, None, wall)
    _, view_occl = occl._scores(pose, None, wall)
    exact = np.where(free > 0, view_plain / np.where(free > 0, free, 1.0), 0.0) * every
    assert np.argmax(view_occl) == np.argmax(exact)  # branch and bound picks the true best
    assert view_occl.max() == pytest.approx(exact.max(), rel=1e-5)
    np.testing.assert_array_equal(
        plain._scores(pose, None, None)[1], occl._scores(pose, None, None)[1]
    )
