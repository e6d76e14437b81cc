"""The scalar hot paths (episode metrics, ghost placement, pose headings) against plain numpy
references of the same formulas: equal bit for bit, fixed seeds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import soccer_env
from soccer_env.perception import NoisyPerception, PerceptionConfig
from soccer_env.perception.detection import _GHOST_MIN_RANGE
from soccer_env.tasks.metrics import clearances


def test_metrics_update_equals_numpy_reference() -> None:
    env = soccer_env.parallel_env(scenario="crowded_ball", perception="default")
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    state = env.world_state
    ref_clear = clearances(state)
    ref_path = np.zeros(state.n_robots)
    prev = state.robot_pose[:, :2].copy()
    m = env._task.metrics
    for _ in range(150):
        if not env.agents:
            break
        env.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents})
        state = env.world_state
        xy = state.robot_pose[:, :2]
        d = xy - prev
        ref_path += np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        prev = xy.copy()
        ref_clear = np.minimum(ref_clear, clearances(state))
        b = xy - state.ball_position
        ref_gap = np.sqrt(b[:, 0] * b[:, 0] + b[:, 1] * b[:, 1]) - state.robot_radius - 0.11
        np.testing.assert_array_equal(m.path_length, ref_path)
        np.testing.assert_array_equal(m.min_clearance, ref_clear)
        np.testing.assert_array_equal(env._task.ball_gap, ref_gap)
    assert ref_path.min() > 0.0  # the robots moved: the comparison saw real values


def test_ghosts_equal_numpy_reference() -> None:
    config = replace(PerceptionConfig(), ghost_rate=40.0)  # ~2 ghosts per robot and step
    model = NoisyPerception(config, dt=0.05)
    env = soccer_env.parallel_env(scenario="match_default", task="match")
    env.reset(seed=1)
    state = env.world_state
    model.reset(state, np.random.default_rng(7))
    det = model._det
    seen = 0
    for _ in range(40):
        percepts = model.perceive(state)
        k = det._k - 1
        counts = det._ghost_counts[k]
        a, total = det._ghost_start[k], det._ghost_steps[k]
        u = det._ghost_u[a : a + total]
        owner = np.repeat(np.arange(state.n_robots), counts)
        bearing = (2.0 * u[:, 0] - 1.0) * (config.fov / 2.0)
        r = _GHOST_MIN_RANGE + u[:, 1] * max(0.0, min(config.max_range, 20.0) - _GHOST_MIN_RANGE)
        used = np.array([p.pose for p in percepts])  # the estimates detection placed them by
        ang = used[owner, 2] + bearing
        ref = np.column_stack(
            [
                used[owner, 0] + r * np.cos(ang),
                used[owner, 1] + r * np.sin(ang),
                np.full(total, config.ghost_radius),
            ]
        )
        got = model.last.ghosts
        if total:
            np.testing.assert_array_equal(np.concatenate(got), ref)
            assert [g.shape[0] for g in got] == counts.tolist()
            seen += total
    assert seen > 50


def test_noisy_perception_pickles_mid_episode_with_its_work_buffers() -> None:
    # The detection model keeps per-step work buffers and broadcast views of them; a pickled
    # copy must rebuild the views on its own buffers (not share or freeze the original's).
    import pickle

    env = soccer_env.parallel_env(scenario="crowded_ball", perception="default")
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(30):
        env.step({a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents})
    clone = pickle.loads(pickle.dumps(env))
    det, det_c = env._perception._det, clone._perception._det
    for buf, view in (("_cam", "_cam_j"), ("_camc", "_camc_k"), ("_dist", "_dist_j")):
        assert np.shares_memory(getattr(det_c, view), getattr(det_c, buf))
        assert not np.shares_memory(getattr(det_c, buf), getattr(det, buf))
    for _ in range(60):
        acts = {a: rng.uniform(-1, 1, 4).astype(np.float32) for a in env.agents}
        if not acts:
            break
        o1, *_ = env.step(acts)
        o2, *_ = clone.step(acts)
        for a in o1:
            np.testing.assert_array_equal(o1[a], o2[a])
        for p, q in zip(env.percepts, clone.percepts, strict=True):
            np.testing.assert_array_equal(p.obstacles, q.obstacles)
            np.testing.assert_array_equal(p.obstacle_ids, q.obstacle_ids)
            np.testing.assert_array_equal(p.pose, q.pose)
