"""The vector-safe info, episode metrics however an episode ends, the scenario's task and the
time-limit precedence, Gymnasium's vector envs and video wrapper (issue 15)."""

from __future__ import annotations

import math
import subprocess
import sys

import gymnasium
import numpy as np
import pytest

import agents
import soccer_env
from soccer_env.envs.info_vector import metric_keys

# crowded_ball: two handlers step on and off the pitch, so the perceived and the true bodies change.
CROWD = {"scenario": "crowded_ball", "perception": "default"}


def _signature(info: dict) -> dict:
    out = {}
    for k, v in info.items():
        assert isinstance(v, (bool, int, float, np.ndarray)), (k, type(v))
        if isinstance(v, np.ndarray):
            assert v.dtype in (np.float64, np.bool_), (k, v.dtype)
            assert np.all(np.isfinite(v)), k
        elif isinstance(v, float):
            assert math.isfinite(v), k
        out[k] = (type(v), np.shape(v))
    return out


def test_vector_info_has_one_fixed_signature_across_steps_episodes_and_agents():
    env = soccer_env.parallel_env(**CROWD)
    builder = env._vector_info
    first = None
    active_counts = set()
    for seed in (0, 1):
        _, infos = env.reset(seed=seed)
        for _ in range(120):
            for info in infos.values():
                sig = _signature(info)
                assert tuple(info) == builder.keys()
                first = first or sig
                assert sig == first
                active_counts.add(int(info["true_obstacle_mask"].sum()))
            if not env.agents:
                break
            actions = {a: env.action_space(a).sample() for a in env.agents}
            *_, infos = env.step(actions)
    assert len(active_counts) > 1  # people did come and go: the padding was exercised


@pytest.mark.parametrize("scenario", ["crowded_ball", "paper_fig10"])
def test_vector_info_is_the_full_info_padded(scenario):
    vec = soccer_env.parallel_env(scenario=scenario, perception="default")
    full = soccer_env.parallel_env(scenario=scenario, perception="default", info_mode="full")
    _, iv = vec.reset(seed=3)
    _, if_ = full.reset(seed=3)
    rng = np.random.default_rng(0)
    saw_unknown_ball = False
    for _ in range(60):
        for agent in iv:
            v, f = iv[agent], if_[agent]
            est = f["estimate"]
            np.testing.assert_array_equal(v["est_pose"], est["pose"])
            k = len(est["obstacles"])
            assert v["est_obstacle_count"] == k and v["est_obstacle_mask"].sum() == k
            np.testing.assert_array_equal(v["est_obstacles"][:k], est["obstacles"])
            assert not v["est_obstacles"][k:].any()
            assert v["est_ball_known"] == (est["ball"] is not None)
            saw_unknown_ball |= est["ball"] is None
            if est["ball"] is None:
                assert not v["est_ball"].any() and not v["target_known"]
            t = v["true_obstacle_mask"]
            np.testing.assert_array_equal(v["true_obstacles"][t], f["truth"]["obstacles"])
            assert v["reward_progress"] == f["rewards"]["progress"]
        if not vec.agents:
            break
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in vec.agents}
        *_, iv = vec.step(acts)
        *_, if_ = full.step(acts)
    if scenario == "paper_fig10":  # the ball starts out of view
        assert saw_unknown_ball  # the flag-and-zero path was checked


def test_too_many_perceived_bodies_keep_the_nearest():
    env = soccer_env.parallel_env(scenario="crowded_ball", info_max_obstacles=2)
    full = soccer_env.parallel_env(scenario="crowded_ball", info_mode="full")  # sees all 7
    _, iv = env.reset(seed=0)
    _, if_ = full.reset(seed=0)
    est = if_["blue_0"]["estimate"]
    v = iv["blue_0"]
    assert v["est_obstacles"].shape == (2, 3) and v["est_obstacle_count"] == len(est["obstacles"])
    d = np.hypot(*(est["obstacles"][:, :2] - est["pose"][:2]).T)
    nearest = est["obstacles"][np.sort(np.argsort(d)[:2])]
    np.testing.assert_array_equal(v["est_obstacles"], nearest)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"info_mode": "dict"}, "info_mode must be one of"),
        ({"max_cycles": 0}, r"max_cycles must be in \[1, 1e8\]"),
        ({"max_cycles": 2.5}, "max_cycles must be a whole number"),
        ({"info_max_obstacles": -1}, r"info_max_obstacles must be a whole number in \[0, 1000\]"),
    ],
)
def test_env_arguments_are_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        soccer_env.parallel_env(**kwargs)


def test_metrics_survive_truncation_by_a_wrapper():
    env = gymnasium.make("soccer_env/GoToBall-v0", max_episode_steps=6)
    _, info = env.reset(seed=0)
    for _ in range(6):
        _, _, term, trunc, info = env.step(env.action_space.sample())
    assert trunc and not term
    em = env.unwrapped.episode_metrics()
    assert info["metrics_path_length"] == em["path_length"] > 0
    assert info["metrics_collisions"] == em["collisions"]
    assert info["metrics_reached_ball"] is (em["time_to_ball"] is not None)
    assert set(metric_keys()) <= set(info)
    full = gymnasium.make("soccer_env/GoToBall-v0", max_episode_steps=6, info_mode="full")
    full.reset(seed=0)
    for _ in range(6):
        _, _, _, trunc, finfo = full.step(env.action_space.sample())
    assert trunc and "episode_metrics" not in finfo  # the env did not end it: ask the accessor
    assert full.unwrapped.episode_metrics()["time_to_ball_lower_bound"] > 0


def test_the_scenario_declares_its_task_and_explicit_arguments_win():
    env = soccer_env.parallel_env(scenario="match_default")
    assert env.config.task.kind == "match" and env.time_limit == 60.0
    assert len(env.possible_agents) == 4
    env = soccer_env.parallel_env(
        scenario="match_default", task={"kind": "match", "time_limit": 10}
    )
    assert env.time_limit == 10.0 and env.max_steps == 200
    assert soccer_env.parallel_env(scenario="match_default", task="gotoball").config.task.kind == (
        "gotoball"
    )
    assert soccer_env.parallel_env(scenario="match_default", max_cycles=7).max_steps == 7
    gym_env = gymnasium.make("soccer_env/Match-v0", task={"time_limit": 4.0})
    assert gym_env.unwrapped.par.time_limit == 4.0
    # The Gymnasium id fixes the kind, even for a TaskConfig whose kind is the default.
    gym_env = gymnasium.make(
        "soccer_env/GoToBall-v0", scenario="match_default", task=soccer_env.TaskConfig()
    )
    assert gym_env.unwrapped.par.config.task.kind == "gotoball"
    assert gym_env.unwrapped.par.time_limit == 60.0  # a default time limit is not a choice
    with pytest.raises(ValueError, match=r"scenario\.task must be one of"):
        soccer_env.scenarios.scenario_from_dict(
            {"name": "x", "task": "tennis", "robots": [{"team": "blue", "pose": [0, 0, 0]}]}
        )


def test_a_match_ends_for_every_robot_at_once():
    env = soccer_env.parallel_env(scenario="match_default", max_cycles=30)
    env.reset(seed=0)
    while env.agents:
        live = list(env.agents)
        _, _, term, trunc, _ = env.step({a: env.action_space(a).sample() for a in live})
        assert len({term[a] or trunc[a] for a in live}) == 1  # SuperSuit's requirement


def test_make_vec_sync_with_default_perception_and_people_coming_and_going():
    envs = gymnasium.make_vec(
        "soccer_env/GoToBall-v0", num_envs=2, vectorization_mode="sync", **CROWD
    )
    _, info = envs.reset(seed=0)
    for _ in range(80):
        _, _, _, _, info = envs.step(envs.action_space.sample())
    assert info["est_obstacles"].shape == (2, 11, 3)
    assert info["metrics_path_length"].shape == (2,)
    envs.close()


def test_make_vec_async_steps_and_closes():
    code = (
        "import gymnasium, soccer_env\n"
        "e = gymnasium.make_vec('soccer_env/GoToBall-v0', num_envs=2, "
        "vectorization_mode='async', scenario='crowded_ball', perception='default')\n"
        "e.reset(seed=0)\n"
        "for _ in range(40): o, r, te, tr, i = e.step(e.action_space.sample())\n"
        "assert i['true_obstacles'].shape == (2, 7, 3)\n"
        "e.close()\n"
        "print('closed')\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=240, check=False
    )
    assert out.returncode == 0 and "closed" in out.stdout, out.stderr[-2000:]


def test_record_video_writes_a_file(tmp_path):
    pytest.importorskip("moviepy")  # the video extra (in `all`); absent in the core-only venv
    env = gymnasium.make("soccer_env/GoToBall-v0", render_mode="rgb_array", max_episode_steps=4)
    env = gymnasium.wrappers.RecordVideo(env, str(tmp_path), disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    assert list(tmp_path.glob("*.mp4"))


@pytest.mark.parametrize("name", ["davg_lmpc", "straight_chaser", "potential_field"])
def test_planner_controllers_name_the_info_mode_they_need(name):
    env = gymnasium.make("soccer_env/GoToBall-v0")
    _, info = env.reset(seed=0)
    with pytest.raises(ValueError, match="info_mode='full'"):
        agents.make(name).reset(0, info)
