"""Env behaviour: determinism, info layout, rewards, episode ends and metrics."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import soccer_env
from soccer_env.behaviours import HUMAN_BEHAVIOURS, ROBOT_BEHAVIOURS, HumanCommand
from soccer_env.envs.actions import command_to_action
from soccer_env.envs.observation import observation_size
from soccer_env.perception import PerfectPerception
from soccer_env.scenarios import HumanSpec, RobotSpec, Scenario


def straight_action(info: dict, robot_cfg: soccer_env.RobotConfig) -> np.ndarray:
    """Turn toward the target and walk at it (avoids nothing): drives the reward tests."""
    pose = info["estimate"]["pose"]
    target = info["target"]
    if target is None:  # ball never seen yet: turn on the spot to look for it
        return command_to_action(np.array([0.0, 0.0, robot_cfg.omega_max, 0.0]), robot_cfg)
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    bearing = (math.atan2(dy, dx) - pose[2] + math.pi) % (2 * math.pi) - math.pi
    speed = robot_cfg.vx_max * max(0.0, math.cos(bearing)) ** 2
    return command_to_action(np.array([speed, 0.0, 2.5 * bearing, 1.0]), robot_cfg)


def rollout(env, seed, steps=60, action_seed=0):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    traj = [np.concatenate([obs[a] for a in sorted(obs)])]
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents}
        obs, *_ = env.step(acts)
        traj.append(np.concatenate([obs[a] for a in sorted(obs)]))
    return np.array(traj), env.state()


def test_same_seed_same_trajectory_different_seed_different_start():
    t1, s1 = rollout(soccer_env.parallel_env(info_mode="full", task="match"), seed=7)
    t2, s2 = rollout(soccer_env.parallel_env(info_mode="full", task="match"), seed=7)
    np.testing.assert_array_equal(t1, t2)
    np.testing.assert_array_equal(s1, s2)
    t3, _ = rollout(soccer_env.parallel_env(info_mode="full", task="match"), seed=8, steps=0)
    assert not np.array_equal(t1[0], t3[0])


def test_unseeded_resets_continue_the_seeded_stream():
    e1, e2 = soccer_env.parallel_env(info_mode="full"), soccer_env.parallel_env(info_mode="full")
    e1.reset(seed=3)
    e2.reset(seed=3)
    o1, _ = e1.reset()
    o2, _ = e2.reset()
    np.testing.assert_array_equal(o1["blue_0"], o2["blue_0"])
    o3, _ = soccer_env.parallel_env(info_mode="full").reset(seed=3)
    assert not np.array_equal(o1["blue_0"], o3["blue_0"])


class RandomWalker:
    """Test behaviour: draws from its generator every step."""

    def __init__(self) -> None:
        self.draws: list[float] = []

    def reset(self, index, state, rng):
        self.rng = rng
        self.draws = []

    def act(self, index, state, percept, dt):
        x = float(self.rng.uniform())
        self.draws.append(x)
        return np.array([x, 0.0, 0.0, 0.0])


class Teleporter:
    def reset(self, index, state, rng):
        self.t = 0

    def act(self, index, state, dt):
        self.t += 1
        if self.t == 3:
            return HumanCommand(velocity=np.zeros(2), active=True, teleport=np.array([1.0, 1.0]))
        return HumanCommand(velocity=np.array([0.5, 0.0]), active=self.t >= 3)


def scenario_with(humans=()):
    return Scenario(
        name="t",
        robots=(
            RobotSpec(team="blue", pose=(-3.0, 0.0, 0.0)),
            RobotSpec(team="red", pose=(3.0, 0.0, math.pi), behaviour="test_random"),
        ),
        humans=tuple(humans),
        ball=(0.0, 2.0),
    )


def test_consumers_get_independent_streams(monkeypatch):
    monkeypatch.setitem(ROBOT_BEHAVIOURS, "test_random", RandomWalker)
    monkeypatch.setitem(HUMAN_BEHAVIOURS, "test_teleport", Teleporter)
    draws = []
    for humans in ((), (HumanSpec(position=(0.0, 5.0), behaviour="test_teleport"),)):
        env = soccer_env.parallel_env(info_mode="full", scenario=scenario_with(humans))
        env.reset(seed=11)
        for _ in range(5):
            env.step({"blue_0": np.zeros(4, np.float32)})
        draws.append(env._robot_behaviours[1].draws)
    assert draws[0] == draws[1]  # adding a human consumer did not shift the robot's stream
    assert len(set(draws[0])) == 5


def test_human_commands_move_teleport_and_deactivate(monkeypatch):
    monkeypatch.setitem(ROBOT_BEHAVIOURS, "test_random", RandomWalker)
    monkeypatch.setitem(HUMAN_BEHAVIOURS, "test_teleport", Teleporter)
    env = soccer_env.parallel_env(
        info_mode="full",
        scenario=scenario_with((HumanSpec(position=(0.0, 5.0), behaviour="test_teleport"),)),
    )
    _, infos = env.reset(seed=0)
    n_bodies = len(infos["blue_0"]["truth"]["obstacles"])
    _, _, _, _, infos = env.step({"blue_0": np.zeros(4, np.float32)})
    assert not env.world_state.human_active[0]
    assert len(infos["blue_0"]["truth"]["obstacles"]) == n_bodies - 1
    assert len(infos["blue_0"]["estimate"]["obstacles"]) == n_bodies - 1
    env.step({"blue_0": np.zeros(4, np.float32)})
    env.step({"blue_0": np.zeros(4, np.float32)})
    assert env.world_state.human_active[0]
    np.testing.assert_allclose(env.world_state.human_position[0], [1.0, 1.0], atol=1e-9)


def test_info_layout():
    env = soccer_env.parallel_env(info_mode="full", task="match")
    obs, infos = env.reset(seed=0)
    info = infos["red_0"]
    est, truth = info["estimate"], info["truth"]
    assert est["pose"].shape == (3,) and est["velocity"].shape == (3,)
    assert est["ball"].shape == (2,) and isinstance(est["ball_visible"], bool)
    assert est["obstacles"].shape == (5, 3) and est["obstacle_velocity"].shape == (5, 2)
    np.testing.assert_array_equal(est["obstacle_age"], np.zeros(5))  # ground truth: all fresh
    assert truth["obstacles"].shape == (5, 3) and truth["ball_velocity"].shape == (2,)
    assert info["robot"]["team"] == "red" and info["robot"]["radius"] == 0.3
    assert info["robot"]["limits"]["vx_min"] == -0.6
    np.testing.assert_array_equal(info["target"], [-7.0, 0.0])  # red attacks -x
    assert info["time"] == 0.0
    assert obs["red_0"].shape == (observation_size(6),) and obs["red_0"].dtype == np.float32
    # red_0's own row is excluded; everybody else is there (ground-truth perception).
    own = truth["pose"][:2]
    assert not np.any(np.all(np.isclose(truth["obstacles"][:, :2], own), axis=1))


@pytest.mark.parametrize("preset", [None, "high"])
def test_info_robot_publishes_the_perception_camera(preset):
    from soccer_env.perception import PerceptionConfig

    env = soccer_env.parallel_env(info_mode="full", perception=preset)
    _, infos = env.reset(seed=0)
    cam = infos[env.agents[0]]["robot"]["camera"]
    if preset is None:  # ground truth sees everything
        assert cam == {"fov": 2 * math.pi, "max_range": math.inf}
    else:
        cfg = PerceptionConfig.preset(preset)
        assert cam == {"fov": cfg.fov, "max_range": cfg.max_range}
        assert cam["fov"] < PerceptionConfig().fov  # the high preset narrows the view
    cam["fov"] = 0.0  # a copy: the next info is unaffected
    _, _, _, _, infos = env.step({a: np.zeros(4, np.float32) for a in env.agents})
    assert infos[env.agents[0]]["robot"]["camera"]["fov"] > 0


def literal_perfect_percepts(state):
    """The ground-truth percepts written plainly from the state's own fields (the oracle)."""
    bodies, vel, active = state.bodies(), state.body_velocities(), state.body_active()
    out = []
    for i in range(state.n_robots):
        mask = active.copy()
        mask[i] = False
        ids = np.flatnonzero(mask)
        out.append(
            dict(
                pose=state.robot_pose[i],
                velocity=state.robot_velocity[i],
                ball=state.ball_position,
                obstacles=bodies[ids],
                obstacle_velocity=vel[ids],
                obstacle_ids=ids,
                obstacle_age=np.zeros(len(ids)),
            )
        )
    return out


@pytest.mark.parametrize("scenario", ["match_default", "sudden_obstacle"])
def test_perfect_perception_equals_the_literal_oracle(scenario):
    env = soccer_env.parallel_env(info_mode="full", scenario=scenario)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    perception = PerfectPerception()
    inactive_seen = False
    for _ in range(40):
        if not env.agents:
            break
        env.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents})
        state = env.world_state
        inactive_seen |= not state.human_active.all()
        # the env's percepts, and the state without the world's body rows (built on demand)
        bare = dataclasses.replace(state, rows=None)
        for percepts in (env.percepts, perception.perceive(bare)):
            for got, want in zip(percepts, literal_perfect_percepts(state), strict=True):
                for field, value in want.items():
                    np.testing.assert_array_equal(getattr(got, field), value)
                assert got.ball_visible and got.ball_age == 0.0
        rows = state.body_rows()
        assert not any(np.shares_memory(p.obstacles, rows.xyr) for p in env.percepts)
    assert inactive_seen or scenario == "match_default"


def reference_observation(p, target, team, time_left, k=6):
    """Literal numpy version of the documented table."""
    c, s = np.cos(p.pose[2]), np.sin(p.pose[2])
    rot = np.array([[c, s], [-s, c]])  # world -> body
    out = [p.pose[0] / 7, p.pose[1] / 4.5, c, s]
    vb = rot @ p.velocity[:2]
    out += [vb[0] / 2.0, vb[1] / 0.6, p.velocity[2] / 2.0]
    out += list(rot @ (p.ball - p.pose[:2]) / 7)
    out += [float(p.ball_visible), min(p.ball_age / 5, 1)]
    rel = p.obstacles[:, :2] - p.pose[:2]
    order = np.argsort(np.linalg.norm(rel, axis=1), kind="stable")[:k]
    for j in range(k):
        if j < len(order):
            o = order[j]
            out += [*list(rot @ rel[o] / 7), p.obstacles[o, 2]]
            out += [*list(rot @ (p.obstacle_velocity[o] - p.velocity[:2]) / 2), 1.0]
        else:
            out += [0.0] * 6
    out += [*list(rot @ (target - p.pose[:2]) / 7), team, time_left]
    return np.clip(np.array(out), -1, 1)


def test_observation_matches_reference():
    env = soccer_env.parallel_env(info_mode="full", task="match")
    env.reset(seed=4)
    rng = np.random.default_rng(1)
    for _ in range(30):
        obs, *_ = env.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents})
    for a in env.agents:
        i = env.robot_names.index(a)
        p = env.percepts[i]
        team = 1.0 if a.startswith("blue") else -1.0
        ref = reference_observation(p, env._task.targets[i], team, 1 - 30 / env.max_steps)
        np.testing.assert_allclose(obs[a], ref, atol=1e-5)


def test_gotoball_straight_controller_succeeds_with_metrics():
    env = soccer_env.parallel_env(
        info_mode="full",
        scenario=Scenario(
            name="open", robots=(RobotSpec(team="blue", pose=(-4, -1, 0.0)),), ball=(2.0, 1.0)
        ),
    )
    _, infos = env.reset(seed=0)
    total, terms_sum, steps = 0.0, 0.0, 0
    while env.agents:
        act = {"blue_0": straight_action(infos["blue_0"], env.config.robot)}
        _, rew, term, trunc, infos = env.step(act)
        total += rew["blue_0"]
        terms_sum += sum(infos["blue_0"]["rewards"].values())
        steps += 1
    m = infos["blue_0"]["episode_metrics"]
    assert term["blue_0"] and not trunc["blue_0"]
    assert m["success"] and m["collisions"] == 0 and m["goals"] == 0
    dist = math.hypot(6.0, 2.0) - 0.3 - 0.11 - 0.15
    assert dist <= m["path_length"] < dist + 0.6
    assert dist / 2.0 < m["time_to_ball"] < dist / 2.0 + 3.0
    assert m["time_to_ball"] == pytest.approx(steps * 0.05)
    assert total == pytest.approx(terms_sum)
    # progress telescopes to the distance covered toward the ball; plus bonus, minus time
    assert total == pytest.approx(math.hypot(6.0, 2.0) - 0.41 - 0.15 + 10 - 0.01 * steps, abs=0.2)


def test_truncation_reports_metrics_with_collision():
    sc = Scenario(
        name="wall",
        robots=(RobotSpec(team="blue", pose=(6.0, 0.0, 0.0)),),
        ball=(-5.0, 0.0),
        time_limit=2.0,
    )
    env = soccer_env.parallel_env(info_mode="full", scenario=sc)
    env.reset(seed=0)
    for _ in range(40):
        _, rew, term, trunc, infos = env.step({"blue_0": np.array([1, 0, 0, 0], np.float32)})
        if infos["blue_0"]["rewards"]["collision"]:
            assert rew["blue_0"] < 0
    assert trunc["blue_0"] and not term["blue_0"] and env.agents == []
    m = infos["blue_0"]["episode_metrics"]
    assert m["collisions"] == 1 and m["collisions_by_type"] == {"robot": 0, "human": 0, "wall": 1}
    assert m["time_to_ball"] is None and not m["success"] and m["min_clearance"] is None


def test_match_goal_terminates_and_scores():
    env = soccer_env.parallel_env(info_mode="full", task="match")
    env.reset(seed=0)
    env.world.place_ball(np.array([7.0, 0.3]))
    env.world.ball_body.velocity = (3.0, 0.0)
    zero = {a: np.zeros(4, np.float32) for a in env.agents}
    _, rew, term, _, infos = env.step(zero)
    assert all(term.values())
    assert infos["blue_0"]["rewards"]["goal"] == 10.0 and infos["red_1"]["rewards"]["goal"] == -10
    assert rew["blue_0"] > 0 > rew["red_0"]
    assert infos["blue_1"]["episode_metrics"]["goals"] == 1
    assert infos["blue_1"]["episode_metrics"]["success"]
    assert infos["red_0"]["episode_metrics"]["goals_conceded"] == 1


def test_ball_out_is_dropped_back_in():
    env = soccer_env.parallel_env(info_mode="full", task="match")
    env.reset(seed=0)
    env.world.place_ball(np.array([0.0, 4.55]))
    env.world.ball_body.velocity = (0.0, 3.0)
    env.step({a: np.zeros(4, np.float32) for a in env.agents})
    assert abs(env.world_state.ball_position[1]) <= 4.5 - 0.3 + 1e-9
    assert env.agents  # not an episode end


def test_noise_and_behaviours_are_deterministic_under_the_seed():
    def run(seed):
        env = soccer_env.parallel_env(info_mode="full", scenario="crowded_ball", perception="high")
        traj, state = rollout(env, seed=seed, steps=80)
        return traj, state, env.percepts[0].obstacles.copy()

    a, b, c = run(5), run(5), run(6)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[2], b[2])
    assert not np.array_equal(a[1], c[1])


def test_noisy_env_pickles():
    import pickle

    env = soccer_env.parallel_env(info_mode="full", scenario="crowded_ball", perception="default")
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    a = {"blue_0": np.array([1.0, 0, 0.3, 0], np.float32)}
    for _ in range(10):
        o1, *_ = env.step(a)
        o2, *_ = clone.step(a)
    np.testing.assert_array_equal(o1["blue_0"], o2["blue_0"])


def test_ball_out_can_end_the_episode():
    env = soccer_env.parallel_env(info_mode="full", task={"kind": "match", "ball_out": "end"})
    env.reset(seed=0)
    env.world.place_ball(np.array([0.0, 4.55]))
    env.world.ball_body.velocity = (0.0, 3.0)
    _, _, term, _, infos = env.step({a: np.zeros(4, np.float32) for a in env.agents})
    assert all(term.values()) and env.agents == []
    assert "episode_metrics" in infos["blue_0"]
    with pytest.raises(ValueError, match=r"task\.ball_out must be one of"):
        soccer_env.parallel_env(info_mode="full", task={"ball_out": "bounce"})
