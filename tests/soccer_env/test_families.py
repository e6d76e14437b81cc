"""Scenario families: each covers its stated range, placements are valid, splits are disjoint,
the same (family, split, index) gives the same instance."""

from __future__ import annotations

import math
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import soccer_env  # noqa: F401  (registers the Gymnasium ids)
from soccer_env.config import FieldConfig
from soccer_env.scenarios.families import (
    SPLITS,
    draw_instance,
    family_names,
    get_family,
    instance_seed,
    make_instance,
)
from soccer_env.scenarios.families.layout import BALL_RADIUS, ROBOT_RADIUS, wrap
from soccer_env.scenarios.families.opponents import pushes_to_robot
from soccer_env.scenarios.spec import check_scenario_fits, check_start_overlaps

N = 150  # instances per family in the property tests
FAMILIES = (
    "open_field",
    "static_clutter",
    "crowd",
    "sudden",
    "inside",
    "adversarial",
    "contested_ball",
    "mixed",
)
KEEP_OUT_MARGIN = 0.10  # m: the baseline's keep-out is r + robot radius + this


def draws(family: str, n: int = N, split: str = "train"):
    return [draw_instance(family, split, i) for i in range(n)]


def bearing_to_ball(sc) -> float:
    x, y, th = sc.robots[0].pose
    return wrap(math.atan2(sc.ball[1] - y, sc.ball[0] - x) - th)


def dist_to_ball(sc) -> float:
    x, y, _ = sc.robots[0].pose
    return math.hypot(sc.ball[0] - x, sc.ball[1] - y)


def active_bodies(sc):
    """(x, y, r) of every body present at the start besides blue_0."""
    out = [(r.pose[0], r.pose[1], ROBOT_RADIUS) for r in sc.robots[1:]]
    out += [(h.position[0], h.position[1], h.radius) for h in sc.humans if h.active]
    return out


def test_the_eight_families_are_registered():
    assert family_names() == FAMILIES
    for f in FAMILIES:
        assert get_family(f).description


@pytest.mark.parametrize("family", FAMILIES)
def test_placements_are_valid_and_on_the_pitch(family):
    field = FieldConfig()
    for inst in draws(family):
        sc = inst.scenario
        check_scenario_fits(sc, field)
        check_start_overlaps(sc, ROBOT_RADIUS, BALL_RADIUS)
        assert sc.robots[0].external and sc.robots[0].team == "blue"
        assert all(not r.external for r in sc.robots[1:])
        assert sc.ball_region is None and all(r.region is None for r in sc.robots)
        bx, by = sc.ball
        for x, y, r in [*active_bodies(sc), (*sc.robots[0].pose[:2], ROBOT_RADIUS)]:
            assert math.hypot(bx - x, by - y) > r + BALL_RADIUS  # the ball outside every body
        assert sc.time_limit == pytest.approx(40.0)


@pytest.mark.parametrize("family", FAMILIES)
def test_no_family_favours_a_heading_or_a_side(family):
    """Robot anywhere with any heading, the ball in any direction: a policy that always heads
    the same way cannot win."""
    scs = [i.scenario for i in draws(family)]
    start_x = np.array([s.robots[0].pose[0] for s in scs])
    heading = np.array([s.robots[0].pose[2] for s in scs])
    ball_dir = np.array([bearing_to_ball(s) + s.robots[0].pose[2] for s in scs])
    rel = np.array([bearing_to_ball(s) for s in scs])
    assert 0.3 < np.mean(start_x > 0) < 0.7
    for angles in (heading, ball_dir):
        quadrant = np.floor((angles + math.pi) / (math.pi / 2)).astype(int) % 4
        assert np.bincount(quadrant, minlength=4).min() >= 0.12 * N
    assert np.mean(np.abs(rel) > math.pi / 2) >= 0.25  # the ball behind the robot, often


def test_open_field_covers_behind_corners_walls_and_beyond_range():
    insts = draws("open_field", 300)
    scs = [i.scenario for i in insts]
    hl, hw = 7.0, 4.5
    behind = np.mean([abs(bearing_to_ball(s)) > 2 * math.pi / 3 for s in scs])
    corner = np.mean([abs(s.ball[0]) > hl - 1.2 and abs(s.ball[1]) > hw - 1.2 for s in scs])
    wall = np.mean([min(hl - abs(s.ball[0]), hw - abs(s.ball[1])) < 0.4 for s in scs])
    far = np.mean([dist_to_ball(s) > 7.5 for s in scs])
    assert behind >= 0.2 and corner >= 0.1 and wall >= 0.2 and far >= 0.1
    assert all(not s.humans and len(s.robots) == 1 for s in scs)
    places = {i.params["ball_place"] for i in insts}
    assert places == {"anywhere", "behind", "corner", "wall", "far"}
    # the whole pitch is used by the robot's start
    xs = np.array([s.robots[0].pose[0] for s in scs])
    assert xs.min() < -5.5 and xs.max() > 5.5


def test_static_clutter_spans_gap_widths_on_and_off_the_line():
    insts = draws("static_clutter", 300)
    widths, on_line = [], []
    for inst in insts:
        sc = inst.scenario
        assert 3 <= len(sc.humans) <= 10 and all(h.behaviour == "standing" for h in sc.humans)
        assert 3 <= inst.params["count"] <= 10
        gate = inst.params.get("gate")
        if gate is None:
            continue
        a, b = (sc.humans[j] for j in gate["members"])
        free = math.hypot(a.position[0] - b.position[0], a.position[1] - b.position[1])
        free -= a.radius + b.radius
        assert free == pytest.approx(gate["width"], abs=0.01)  # the geometry is what params say
        widths.append(free)
        on_line.append(gate["on_line"])
        x, y, _ = sc.robots[0].pose
        d = np.array(sc.ball) - np.array([x, y])
        c = np.array(gate["centre"]) - np.array([x, y])
        lateral = abs(d[0] * c[1] - d[1] * c[0]) / np.hypot(*d)
        assert lateral < 1e-2 if gate["on_line"] else lateral > 1.1
    widths = np.array(widths)
    diameter = 2 * ROBOT_RADIUS
    assert len(widths) >= 0.5 * len(insts)
    assert widths.min() < diameter  # just under the robot's diameter: closed
    assert widths.max() > diameter + 0.9  # ~1 m over it
    assert np.mean(widths < diameter + 0.3) > 0.2  # narrow passable gaps are common
    assert 0.3 < np.mean(on_line) < 0.7


def test_crowd_has_standing_referees_and_handlers():
    insts = draws("crowd", 100)
    kinds = set()
    for inst in insts:
        sc = inst.scenario
        assert 6 <= len(sc.humans) <= 14
        for h in sc.humans:
            kinds.add(h.behaviour)
            if h.behaviour == "handler":
                assert not h.active  # steps on later
                p = h.params
                assert 0 <= p["entry_time"] < p["exit_time"]
                assert abs(p["position"][0]) <= 7.0 and abs(p["position"][1]) <= 4.5
            if h.behaviour == "referee":
                assert 2 <= len(h.params["waypoints"]) <= 4
                assert 0.5 <= h.params["speed"] <= 1.5
    assert kinds == {"standing", "referee", "handler"}


def test_sudden_bodies_appear_at_varied_distances_and_times():
    insts = draws("sudden", 150)
    dist, when, counts = [], [], []
    for inst in insts:
        sudden = [h for h in inst.scenario.humans if h.behaviour == "sudden"]
        counts.append(len(sudden))
        for h in sudden:
            assert not h.active and h.params["target"] == "blue_0"
            dist.append(h.params["distance"])
            when.append(h.params["time"])
    assert set(counts) == {1, 2}
    assert min(dist) < 1.0 and max(dist) > 2.2 and all(0.8 <= d <= 2.5 for d in dist)
    assert min(when) < 1.0 and max(when) > 4.5


def test_inside_puts_start_or_ball_in_a_keep_out_zone():
    insts = draws("inside", 150)
    variants = set()
    for inst in insts:
        sc = inst.scenario
        v = inst.params["variant"]
        variants.add(v)
        x, y, _ = sc.robots[0].pose
        bodies = active_bodies(sc)
        robot_gap = min(math.hypot(x - bx, y - by) - r - ROBOT_RADIUS for bx, by, r in bodies)
        # the ball's centre inside a body's keep-out (r + robot radius + margin)
        ball_in = min(
            math.hypot(sc.ball[0] - bx, sc.ball[1] - by) - (r + ROBOT_RADIUS + KEEP_OUT_MARGIN)
            for bx, by, r in bodies
        )
        if v in ("start", "both"):
            assert 0 < robot_gap < KEEP_OUT_MARGIN + 0.05
        if v in ("goal", "both"):
            assert ball_in < 0
    assert variants == {"start", "goal", "both"}


def test_adversarial_kinds_tiers_sides_and_no_ball_delivery():
    insts = draws("adversarial", 200)
    seen = set()
    for inst in insts:
        sc = inst.scenario
        opponents = sc.robots[1:]
        assert 1 <= len(opponents) <= 3 and all(r.team == "red" for r in opponents)
        for r, p in zip(opponents, inst.params["opponents"], strict=True):
            seen.add((r.behaviour, r.params["tier"], p["side"]))
            assert not pushes_to_robot(r.behaviour, r.pose[:2], sc.robots[0].pose, sc.ball)
            gap = math.hypot(r.pose[0] - sc.ball[0], r.pose[1] - sc.ball[1])
            assert gap - ROBOT_RADIUS - BALL_RADIUS >= 0.8
    kinds = {k for k, _, _ in seen}
    assert kinds == {"ball_chaser", "interceptor", "marker", "goalie"}
    assert {t for _, t, _ in seen} == {"easy", "medium", "hard"}
    assert {s for _, _, s in seen} == {"near", "far"}


def test_push_rule_catches_a_chaser_behind_the_ball():
    robot, ball = (-3.0, 0.0, 0.0), (0.0, 0.0)
    assert pushes_to_robot("marker", (1.5, 0.2), robot, ball)  # in the corridor
    assert not pushes_to_robot("marker", (1.5, 2.0), robot, ball)
    # a red chaser kicks toward -x, i.e. at this robot: it must start farther than the robot
    assert pushes_to_robot("ball_chaser", (0.0, 2.5), robot, ball)
    assert not pushes_to_robot("ball_chaser", (0.0, 3.5), robot, ball)


def test_contested_ball_has_an_opponent_at_the_ball():
    insts = draws("contested_ball", 150)
    modes = set()
    for inst in insts:
        sc = inst.scenario
        gaps = [
            math.hypot(r.pose[0] - sc.ball[0], r.pose[1] - sc.ball[1]) - ROBOT_RADIUS - BALL_RADIUS
            for r in sc.robots[1:]
        ]
        assert 0.0 < min(gaps) <= 0.5
        modes |= {p["mode"] for p in inst.params["opponents"]}
    assert modes == {"at", "converging"}


def test_mixed_draws_perception_per_instance_and_mixes_everything():
    insts = draws("mixed", 150)
    noise = [i.scenario.perception["noise_scale"] for i in insts]
    flicker = [i.scenario.perception["flicker"] for i in insts]
    assert min(noise) < 0.6 and max(noise) > 1.4 and min(flicker) < 0.1 and max(flicker) > 0.9
    behaviours = {h.behaviour for i in insts for h in i.scenario.humans}
    behaviours |= {r.behaviour for i in insts for r in i.scenario.robots[1:]}
    assert {"standing", "referee", "handler", "sudden", "ball_chaser", "interceptor"} <= behaviours
    assert any(i.params.get("gate") for i in insts)


def test_splits_are_disjoint_and_instances_deterministic():
    seeds = {}
    for f in FAMILIES:
        for s in SPLITS:
            for i in range(400):
                seeds.setdefault(instance_seed(f, s, i), []).append((f, s, i))
    assert all(len(v) == 1 for v in seeds.values())
    for f in FAMILIES:
        scs = {s: make_instance(f, s, 3) for s in SPLITS}
        assert len({repr((sc.robots, sc.humans, sc.ball)) for sc in scs.values()}) == 3
        assert make_instance(f, "test", 3) == scs["test"]
        assert scs["test"].name == f"{f}-test-3"


def test_instances_are_identical_in_another_process():
    code = (
        "from soccer_env.scenarios.families import make_instance, family_names\n"
        "print(repr([make_instance(f, 'validation', 7) for f in family_names()]))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    here = repr([make_instance(f, "validation", 7) for f in FAMILIES])
    assert out.stdout.strip() == here


def test_bad_family_split_and_index_are_rejected():
    with pytest.raises(ValueError, match="Did you mean 'crowd'"):
        make_instance("crowds", "train", 0)
    with pytest.raises(ValueError, match="Did you mean 'validation'"):
        make_instance("crowd", "valid", 0)
    with pytest.raises(ValueError, match="index must be an integer >= 0"):
        make_instance("crowd", "train", -1)
    with pytest.raises(ValueError, match="index must be an integer >= 0"):
        make_instance("crowd", "train", 1.5)


def test_overlapping_fixed_placements_are_rejected_naming_both_bodies():
    sc = make_instance("static_clutter", "train", 0)
    h = sc.humans[0]
    bad = type(sc)(name="bad", robots=sc.robots, humans=sc.humans, ball=h.position)
    with pytest.raises(ValueError, match=r"human 0 at .* overlaps the ball"):
        check_start_overlaps(bad, ROBOT_RADIUS, BALL_RADIUS)


@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_runs_in_the_env(family):
    for i in range(3):
        env = gymnasium.make(
            "soccer_env/GoToBall-v0",
            scenario=make_instance(family, "validation", i),
            perception="default",
            disable_env_checker=True,
            info_mode="full",
        )
        obs, info = env.reset(seed=i)
        assert env.observation_space.contains(obs)
        start = info["truth"]["pose"]
        assert np.allclose(start[:2], env.unwrapped.par.scenario.robots[0].pose[:2], atol=0.02)
        for _ in range(60):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert np.isfinite(reward) and env.observation_space.contains(obs)
            if terminated or truncated:
                break
        env.close()


def test_the_env_rejects_a_ball_inside_a_person():
    with pytest.raises(ValueError, match=r"scenario 'bad': human 0 .* overlaps the ball"):
        gymnasium.make(
            "soccer_env/GoToBall-v0",
            scenario={
                "name": "bad",
                "ball": [1.0, 0.0],
                "robots": [{"team": "blue", "pose": [-3.0, 0.0, 0.0]}],
                "humans": [{"position": [1.2, 0.0], "radius": 0.3}],
            },
        )


def test_families_gym_env_passes_the_checker_and_replays_its_draws():
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("soccer_env/GoToBallFamilies-v0", split="validation", perception=None)
    check_env(env.unwrapped, skip_render_check=True)
    names = []
    for seed in (4, 4, 5):
        env.reset(seed=seed)
        names.append(env.unwrapped.instance)
    assert names[0] == names[1] != names[2] and "-validation-" in names[0]
    assert int(names[0].rsplit("-", 1)[1]) < 50  # the fixed evaluation pool
    with pytest.raises(ValueError, match="Did you mean 'crowd'"):
        gymnasium.make("soccer_env/GoToBallFamilies-v0", families=["crowds"])
    with pytest.raises(ValueError, match="split must be one of"):
        gymnasium.make("soccer_env/GoToBallFamilies-v0", split="tset")
    env.close()
