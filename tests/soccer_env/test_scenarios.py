"""Scenario library: TOML data, registry, validation, random generator, env integration."""

from __future__ import annotations

import dataclasses

import gymnasium
import numpy as np
import pytest

import soccer_env
from soccer_env.scenarios import (
    RobotSpec,
    Scenario,
    available_scenarios,
    get_scenario,
    load_scenario,
    random_scenario,
    register_scenario,
    sample_start,
)

NAMED = (
    "paper_fig10",
    "start_inside_obstacle",
    "goal_inside_obstacle",
    "sudden_obstacle",
    "opponent_crossing",
    "crowded_ball",
    "gotoball_default",
    "match_default",
)


def test_all_named_scenarios_are_registered():
    assert set(NAMED) <= set(available_scenarios())


@pytest.mark.parametrize("name", NAMED)
def test_named_scenario_resets_and_runs_200_steps(name):
    task = "match" if name == "match_default" else "gotoball"
    env = soccer_env.parallel_env(info_mode="full", scenario=name, task=task)
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        if not env.agents:
            obs, _ = env.reset()
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents}
        obs, *_ = env.step(acts)
        for a, o in obs.items():
            assert env.observation_space(a).contains(o)


def test_unknown_scenario_lists_available():
    with pytest.raises(ValueError) as err:
        get_scenario("paper_fig11")
    msg = str(err.value)
    assert "Did you mean 'paper_fig10'" in msg
    for name in NAMED:
        assert name in msg
    with pytest.raises(ValueError, match="Available"):
        gymnasium.make("soccer_env/GoToBall-v0", info_mode="full", scenario="nope")


def test_paper_fig10_geometry():
    sc = get_scenario("paper_fig10")
    radii = sorted(h.radius for h in sc.humans)
    assert len(radii) == 6 and len(set(radii)) == 6  # six obstacles of varied size
    start, ball = np.array(sc.robots[0].pose[:2]), np.array(sc.ball)
    for h in sc.humans:  # all between robot and ball along x
        assert start[0] < h.position[0] < ball[0]


def test_inside_obstacle_scenarios_are_within_planner_margins():
    sc = get_scenario("start_inside_obstacle")
    d = np.hypot(*(np.array(sc.robots[0].pose[:2]) - sc.humans[0].position))
    gap = d - 0.3 - sc.humans[0].radius
    assert 0.0 < gap <= 0.1  # touching-close, inside any inflated constraint
    sc = get_scenario("goal_inside_obstacle")
    gap = np.hypot(*(np.array(sc.ball) - sc.humans[0].position)) - 0.11 - sc.humans[0].radius
    assert 0.0 < gap <= 0.1


def test_toml_roundtrip_and_typo(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text(
        'name = "mine"\nball = [1.0, 0.0]\n[[robots]]\nteam = "blue"\npose = [-2.0, 0.0, 0.0]\n'
        "[[humans]]\nregion = [-1.0, 1.0, 1.0, 2.0]\nradius = 0.4\n"
    )
    sc = load_scenario(path)
    assert sc.robot_names() == ("blue_0",) and sc.humans[0].radius == 0.4
    register_scenario(dataclasses.replace(sc, name="test_mine_registered"), overwrite=True)
    env = soccer_env.parallel_env(info_mode="full", scenario="test_mine_registered")
    _, infos = env.reset(seed=0)
    assert infos["blue_0"]["truth"]["obstacles"].shape == (1, 3)
    with pytest.raises(ValueError, match="already registered"):
        register_scenario(dataclasses.replace(sc, name="test_mine_registered"))
    path.write_text('name = "x"\n[[robots]]\nteam = "blue"\nposes = [0.0, 0.0, 0.0]\n')
    with pytest.raises(ValueError, match="Did you mean 'pose'"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"team": "green", "pose": (0, 0, 0)}, "robot.team must be one of"),
        ({"team": "blue"}, "exactly one of 'pose' or 'region'"),
        ({"team": "blue", "region": (1, 0, 0, 1)}, "min <= max"),
        ({"team": "blue", "pose": (0, 0)}, "robot.pose must be 3 finite numbers"),
    ],
)
def test_robot_spec_validation(kwargs, needle):
    with pytest.raises(ValueError) as err:
        RobotSpec(**kwargs)
    assert needle in str(err.value)


def test_unknown_behaviour_name_is_an_error():
    sc = Scenario(
        name="b",
        robots=(
            RobotSpec(team="blue", pose=(-2, 0, 0)),
            RobotSpec(team="red", pose=(2, 0, 0), behaviour="idel"),
        ),
    )
    with pytest.raises(ValueError, match="Did you mean 'idle'"):
        soccer_env.parallel_env(info_mode="full", scenario=sc)


def test_spawn_regions_do_not_overlap():
    sc = get_scenario("match_default")
    for seed in range(20):
        poses, humans, ball = sample_start(sc, np.random.default_rng(seed), 0.3, 0.11)
        xy = np.vstack([poses[:, :2], humans, ball])
        r = np.array([0.3] * 4 + [0.3, 0.3, 0.11])
        d = np.linalg.norm(xy[:, None] - xy[None], axis=2) - r[:, None] - r[None]
        np.fill_diagonal(d, np.inf)
        assert d.min() >= 0.05


def test_random_generator_knobs():
    a = random_scenario(3, count=6, speed=0.9, noise=0.5, flicker=0.2)
    b = random_scenario(3, count=6, speed=0.9, noise=0.5, flicker=0.2)
    assert a == b
    assert len(a.robots) - 1 + len(a.humans) == 6
    assert all(r.params.get("tier") == "hard" for r in a.robots[1:])
    assert a.perception == {"noise_scale": 0.5, "flicker": 0.2}
    assert random_scenario(0, count=2, noise=0.0, flicker=0.0).perception is None
    with pytest.raises(ValueError, match="speed must be in \\[0, 1\\]"):
        random_scenario(0, speed=1.5)
    with pytest.raises(ValueError, match="count must be an int in \\[0, 12\\]"):
        random_scenario(0, count=-1)


def test_gym_make_accepts_scenario_object_and_others():
    sc = get_scenario("match_default")
    env = gymnasium.make("soccer_env/Match-v0", info_mode="full", scenario=sc, agent="red_1")
    _obs, info = env.reset(seed=0)
    assert info["robot"]["team"] == "red"
    assert env.unwrapped.par.possible_agents == ["red_1"]
    with pytest.raises(ValueError, match="external robots"):
        gymnasium.make("soccer_env/GoToBall-v0", info_mode="full", agent="red_0")


def test_gym_others_defaults_and_mapping():
    env = gymnasium.make("soccer_env/Match-v0", info_mode="full")
    robots = env.unwrapped.par.scenario.robots
    assert [r.behaviour for r in robots] == ["external", "idle", "ball_chaser", "ball_chaser"]
    env = gymnasium.make(
        "soccer_env/Match-v0",
        others={"blue_1": "idle", "red_0": ("goalie", {}), "red_1": ("marker", {"tier": "hard"})},
    )
    robots = env.unwrapped.par.scenario.robots
    assert [r.behaviour for r in robots] == ["external", "idle", "goalie", "marker"]
    assert robots[3].params == {"tier": "hard"}
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    with pytest.raises(ValueError, match="no behaviour for external robot 'red_1'"):
        gymnasium.make(
            "soccer_env/Match-v0", info_mode="full", others={"blue_1": "idle", "red_0": "idle"}
        )


def test_random_scenario_runs_in_the_env_with_noise():
    sc = random_scenario(np.random.default_rng(4), count=5, speed=0.6, noise=0.5, flicker=0.5)
    env = soccer_env.parallel_env(info_mode="full", scenario=sc)
    assert env.possible_agents == ["blue_0"]
    env.reset(seed=0)
    for _ in range(60):
        if not env.agents:
            env.reset()
        obs, *_ = env.step({"blue_0": np.array([0.5, 0.0, 0.2, 0.0], np.float32)})
        assert env.observation_space("blue_0").contains(obs["blue_0"])
    assert type(env._perception).__name__ != "PerfectPerception"


def _one_robot(**robot):
    return {"name": "edge_case", "robots": [{"team": "blue", **robot}]}


@pytest.mark.parametrize(
    ("scenario", "entry"),
    [
        (_one_robot(pose=(7.5, 0.0, 0.0)), r"robot blue_0 pose must lie inside the field lines"),
        (_one_robot(region=(-8.0, -6.0, -1.0, 1.0)), r"robot blue_0 region must lie inside"),
        ({**_one_robot(pose=(0.0, 0.0, 0.0)), "ball": (0.0, 4.7)}, r"ball position must lie"),
        (
            {**_one_robot(pose=(0.0, 0.0, 0.0)), "humans": [{"position": (0.0, 5.4)}]},
            r"human 0 position must lie inside the walls",
        ),
    ],
)
def test_placements_off_the_pitch_are_rejected_when_the_env_is_built(scenario, entry):
    with pytest.raises(ValueError, match=rf"scenario 'edge_case': {entry}.*x in \[") as err:
        soccer_env.parallel_env(info_mode="full", scenario=scenario)
    assert "got x" in str(err.value)


def test_placements_on_the_lines_and_parked_humans_are_accepted():
    from soccer_env.behaviours.humans import parking_spot

    park = parking_spot(soccer_env.FieldConfig().geometry, 0).tolist()
    scenario = {
        "name": "edge_ok",
        "robots": [{"team": "blue", "pose": (7.0, -4.5, 0.0)}],
        "ball": (-7.0, 4.5),
        "humans": [{"position": park, "radius": 0.3}, {"position": (0.0, 5.4), "active": False}],
    }
    env = soccer_env.parallel_env(info_mode="full", scenario=scenario)
    env.reset(seed=0)
    # A larger field moves the allowed range with it.
    wide = {**_one_robot(pose=(7.5, 0.0, 0.0))}
    soccer_env.parallel_env(info_mode="full", scenario=wide, field={"length": 16.0})


def test_crowded_region_raises_instead_of_overlapping():
    crowded = {
        "name": "too_crowded",
        "ball": (3.0, 0.0),
        "robots": [{"team": "blue", "region": (0.0, 0.2, 0.0, 0.2)} for _ in range(3)],
    }
    env = soccer_env.parallel_env(info_mode="full", scenario=crowded)
    with pytest.raises(ValueError, match=r"scenario 'too_crowded': no start for robot blue_1"):
        env.reset(seed=0)


def test_every_named_scenario_samples_clear_starts():
    for name in available_scenarios():
        env = soccer_env.parallel_env(info_mode="full", scenario=name)
        for seed in range(50):
            env.reset(seed=seed)  # raises if some body found no clear spot


def test_with_tier_sets_every_scripted_robot_and_keeps_the_controlled_ones():
    sc = get_scenario("opponent_crossing")
    hard = sc.with_tier("hard")
    for old, new in zip(sc.robots, hard.robots, strict=True):
        if old.external:
            assert new == old
        else:
            assert new.params == {**old.params, "tier": "hard"} and new.behaviour == old.behaviour
    assert any(not r.external for r in sc.robots)
    assert sc.robots == get_scenario("opponent_crossing").robots  # the original is untouched
