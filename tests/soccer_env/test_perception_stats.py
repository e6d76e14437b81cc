"""Statistical and geometric properties of NoisyPerception, fixed seeds throughout."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from soccer_env.behaviours.base import HumanCommand
from soccer_env.perception import NoisyPerception, PerceptionConfig, PerfectPerception
from soccer_env.state import Percept, WorldState
from tests.soccer_env.kinematic_world import KinematicWorld

DT = 0.05
Z99 = 2.5758  # two-sided 99% normal quantile
QUIET = PerceptionConfig.noise_free()


def moving_world() -> KinematicWorld:
    """Four robots walking circles of different sizes, two humans pacing, one inactive later."""
    return KinematicWorld(
        robot_pose=[[-3.0, 0.0, 0.0], [-1.0, 2.0, 1.0], [2.0, -1.0, 3.0], [4.0, 1.5, -2.0]],
        robot_team=["blue", "blue", "red", "red"],
        human_position=[[0.0, 3.5], [1.0, -3.0]],
        ball=(0.5, 0.3),
        dt=DT,
    )


COMMANDS = np.array([[1.0, 0.0, 0.4, 0], [0.8, 0.2, -0.6, 0], [1.2, 0.0, 0.9, 0], [0.5, 0, 1.5, 0]])


def rollout(
    config: PerceptionConfig | None, seed: int, steps: int, world: KinematicWorld | None = None
) -> list[tuple[WorldState, list[Percept], list[np.ndarray]]]:
    world = world or moving_world()
    model = NoisyPerception(config, dt=DT) if config is not None else PerfectPerception()
    state = world.state()
    model.reset(state, np.random.default_rng(seed))
    out = []
    for k in range(steps):
        percepts = model.perceive(state)
        fresh = getattr(model, "last_fresh", [])
        out.append((state, percepts, fresh))
        humans = [
            HumanCommand(velocity=np.array([0.5 * math.cos(0.3 * k * DT), 0.0])),
            HumanCommand(velocity=np.zeros(2), active=(k // 40) % 2 == 0),
        ]
        state = world.step(COMMANDS, humans)
    return out


def test_zero_noise_equals_ground_truth() -> None:
    noisy = rollout(QUIET, seed=1, steps=120)
    perfect = rollout(None, seed=1, steps=120)
    assert any(not s.human_active.all() for s, _, _ in noisy)  # inactive humans exercised
    for (state, pn, _), (_, pp, _) in zip(noisy, perfect, strict=True):
        for a, b in zip(pn, pp, strict=True):
            np.testing.assert_array_equal(a.pose[:2], b.pose[:2])
            assert abs(math.remainder(a.pose[2] - b.pose[2], 2 * math.pi)) < 1e-12
            np.testing.assert_array_equal(a.velocity, b.velocity)
            np.testing.assert_array_equal(a.ball, state.ball_position)
            assert a.ball_visible and a.ball_age == 0.0
            np.testing.assert_array_equal(a.obstacle_ids, b.obstacle_ids)
            np.testing.assert_array_equal(a.obstacles, b.obstacles)
            np.testing.assert_array_equal(a.obstacle_velocity, b.obstacle_velocity)
            np.testing.assert_array_equal(a.obstacle_age, np.zeros(len(a.obstacle_ids)))
            np.testing.assert_array_equal(b.obstacle_age, a.obstacle_age)


def lateral_and_heading_error(state: WorldState, percepts: list[Percept]) -> np.ndarray:
    """(n_r, 2): estimate error in each robot's true body frame (lateral) and heading."""
    est = np.array([p.pose for p in percepts])
    d = est[:, :2] - state.robot_pose[:, :2]
    th = state.robot_pose[:, 2]
    lateral = -np.sin(th) * d[:, 0] + np.cos(th) * d[:, 1]
    heading = (est[:, 2] - th + np.pi) % (2 * np.pi) - np.pi
    return np.column_stack([lateral, heading])


@pytest.mark.parametrize("frequency", [2.0, 1.3])
def test_sway_frequency_recovered_by_fft(frequency: float) -> None:
    cfg = replace(PerceptionConfig(), step_frequency=frequency, latency_steps=0)
    steps = 2048
    errs = np.array([lateral_and_heading_error(s, p) for s, p, _ in rollout(cfg, 3, steps)])
    freqs = np.fft.rfftfreq(steps, DT)
    band = freqs > 0.5  # above the slow bias drift
    for robot in range(errs.shape[1]):
        for comp in range(2):
            x = errs[:, robot, comp]
            spectrum = np.abs(np.fft.rfft(x - x.mean()))
            peak = freqs[band][np.argmax(spectrum[band])]
            assert abs(peak - frequency) / frequency < 0.10, (robot, comp, peak)


def binomial_ok(k: int, n: int, p: float) -> bool:
    return abs(k - n * p) <= Z99 * math.sqrt(n * p * (1 - p)) + 1.0


def test_dropout_rate_within_binomial_interval() -> None:
    p = 0.2
    cfg = replace(QUIET, p_miss=p, p_miss_ball=0.3)
    runs = rollout(cfg, seed=5, steps=600)
    trials = misses = ball_trials = ball_misses = 0
    for state, percepts, fresh in runs:
        active = state.body_active()
        for i, (perc, fr) in enumerate(zip(percepts, fresh, strict=True)):
            candidates = int(active.sum()) - 1  # full view: every other active body
            detected = int(fr.sum())
            trials += candidates
            misses += candidates - detected
            ball_trials += 1
            ball_misses += not perc.ball_visible
            assert i not in perc.obstacle_ids
    assert trials > 10_000
    assert binomial_ok(misses, trials, p), misses / trials
    assert binomial_ok(ball_misses, ball_trials, 0.3), ball_misses / ball_trials


def test_ghost_rate_within_poisson_interval_and_inside_fov() -> None:
    rate = 3.0  # per second per robot
    cfg = replace(QUIET, ghost_rate=rate, fov=math.radians(90.0), max_range=6.0)
    runs = rollout(cfg, seed=7, steps=800)
    count = 0
    for state, percepts, _ in runs:
        for i, perc in enumerate(percepts):
            ghosts = perc.obstacles[perc.obstacle_ids == -1]
            count += len(ghosts)
            rel = ghosts[:, :2] - state.robot_pose[i, :2]
            bearing = np.arctan2(rel[:, 1], rel[:, 0]) - state.robot_pose[i, 2]
            bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
            assert np.all(np.abs(bearing) <= math.radians(45.0) + 1e-9)
            r = np.hypot(rel[:, 0], rel[:, 1])
            assert np.all((r >= 0.5 - 1e-9) & (r <= 6.0 + 1e-9))
            np.testing.assert_allclose(ghosts[:, 2], cfg.ghost_radius)
    expected = rate * DT * 800 * 4
    assert abs(count - expected) <= Z99 * math.sqrt(expected) + 1.0, (count, expected)


def test_flicker_transitions_match_the_markov_chain() -> None:
    p_off, p_on = 0.1, 0.3
    cfg = replace(QUIET, p_flicker_off=p_off, p_flicker_on=p_on)
    world = moving_world()
    model = NoisyPerception(cfg, dt=DT)
    state = world.state()
    model.reset(state, np.random.default_rng(11))
    prev = None
    n_on = k_off = n_off = k_on = 0
    for _ in range(800):
        model.perceive(state)
        # Full view, no misses: a robot-robot pair is detected exactly when its chain is on.
        cur = model.last.fresh[:, :4] | np.eye(4, dtype=bool)
        if prev is not None:
            mask = ~np.eye(4, dtype=bool)
            n_on += int((prev & mask).sum())
            k_off += int((prev & ~cur & mask).sum())
            n_off += int((~prev & mask).sum())
            k_on += int((~prev & cur & mask).sum())
        prev = cur
        state = world.step(COMMANDS)
    assert binomial_ok(k_off, n_on, p_off), k_off / n_on
    assert binomial_ok(k_on, n_off, p_on), k_on / n_off
    # Stationary off fraction p_off / (p_off + p_on) = 0.25 (loose: samples are correlated).
    assert 0.2 < n_off / (n_on + n_off) < 0.3


@pytest.mark.parametrize("memory", [0.0, 0.5])
def test_nothing_outside_the_fov_is_ever_detected(memory: float) -> None:
    cfg = replace(PerceptionConfig(), memory=memory, max_range=5.0)
    half = cfg.fov / 2
    fresh_total = inside_total = 0
    for state, percepts, fresh in rollout(cfg, seed=13, steps=400):
        bodies = state.bodies()
        for i, (perc, fr) in enumerate(zip(percepts, fresh, strict=True)):
            ids = perc.obstacle_ids[fr & (perc.obstacle_ids >= 0)]
            if memory == 0.0:  # without memory, every reported body is a fresh detection
                assert np.all(fr | (perc.obstacle_ids < 0))
            rel = bodies[ids, :2] - state.robot_pose[i, :2]
            bearing = np.arctan2(rel[:, 1], rel[:, 0]) - state.robot_pose[i, 2]
            bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
            assert np.all(np.abs(bearing) <= half + 1e-12)
            assert np.all(np.hypot(rel[:, 0], rel[:, 1]) <= 5.0 + 1e-12)
            assert np.all(state.body_active()[ids])
            fresh_total += len(ids)
            rel_all = bodies[:, :2] - state.robot_pose[i, :2]
            b_all = np.arctan2(rel_all[:, 1], rel_all[:, 0]) - state.robot_pose[i, 2]
            b_all = (b_all + np.pi) % (2 * np.pi) - np.pi
            inside_total += int(np.sum(np.abs(b_all) <= half))
    assert fresh_total > 300  # not vacuous
    assert fresh_total < inside_total


def test_occluded_body_is_never_detected() -> None:
    world = KinematicWorld(
        robot_pose=[[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [4.0, 0.05, 0.0]],
        robot_team=["blue", "red", "red"],
        ball=(5.0, 0.0),
        dt=DT,
    )
    for occlusion, expect in ((True, False), (False, True)):
        cfg = replace(QUIET, occlusion=occlusion, fov=math.radians(90.0))
        model = NoisyPerception(cfg, dt=DT)
        model.reset(world.state(), np.random.default_rng(0))
        percept = model.perceive(world.state())[0]
        assert (2 in percept.obstacle_ids) is expect
        assert 1 in percept.obstacle_ids
        assert percept.ball_visible is expect  # the ball is behind both


def test_track_memory_reports_then_forgets_with_growing_radius() -> None:
    world = KinematicWorld(
        robot_pose=[[0.0, 0.0, 0.0]],
        robot_team=["blue"],
        human_position=[[2.0, 0.0]],
        ball=(1.0, 1.0),
        dt=DT,
    )
    cfg = replace(QUIET, memory=0.5, memory_inflation=0.4, fov=math.radians(90.0))
    model = NoisyPerception(cfg, dt=DT)
    state = world.state()
    model.reset(state, np.random.default_rng(0))
    model.perceive(state)
    state = world.step(None, [HumanCommand(velocity=np.zeros(2), active=False)])
    radii, ages = [], []
    for _ in range(20):
        p = model.perceive(state)[0]
        if 1 in p.obstacle_ids:
            j = list(p.obstacle_ids).index(1)
            radii.append(p.obstacles[j, 2])
            ages.append(p.obstacle_age[j])
            np.testing.assert_allclose(p.obstacles[0, :2], [2.0, 0.0])
            np.testing.assert_allclose(p.obstacle_velocity[0], 0.0)
        assert not model.last_fresh[0].any()
        state = world.step(None, [HumanCommand(velocity=np.zeros(2), active=False)])
    assert len(radii) == round(0.5 / DT)  # ages dt .. memory
    np.testing.assert_allclose(radii, 0.25 + 0.4 * DT * np.arange(1, len(radii) + 1))
    np.testing.assert_allclose(ages, DT * np.arange(1, len(radii) + 1))


def test_obstacle_age_is_zero_when_fresh_and_the_time_since_the_echoed_detection() -> None:
    # Full default noise: flicker, misses, ghosts and a 0.5 s track memory. A row of age 0 is a
    # fresh detection; any other row echoes, unchanged in position, the observer's last fresh
    # detection of that body, made exactly `age` seconds earlier, within the memory.
    memory = PerceptionConfig().memory
    last: dict[tuple[int, int], tuple[float, np.ndarray]] = {}
    echoes = 0
    for state, percepts, fresh in rollout(PerceptionConfig(), seed=3, steps=400):
        for i, (p, f) in enumerate(zip(percepts, fresh, strict=True)):
            assert p.obstacle_age.shape == p.obstacle_ids.shape
            np.testing.assert_array_equal(p.obstacle_age == 0.0, f)
            for body, age, row in zip(p.obstacle_ids, p.obstacle_age, p.obstacles, strict=True):
                if age == 0.0:
                    if body >= 0:
                        last[(i, int(body))] = (state.time, row[:2].copy())
                    continue
                echoes += 1
                seen_at, where = last[(i, int(body))]
                assert 0.0 < age <= memory + 1e-9
                assert age == pytest.approx(state.time - seen_at, abs=1e-9)
                np.testing.assert_array_equal(row[:2], where)
    assert echoes > 100  # the memory was exercised


def test_ball_memory_and_age() -> None:
    world = KinematicWorld(robot_pose=[[0.0, 0.0, 0.0]], robot_team=["blue"], ball=(-2, 0), dt=DT)
    cfg = replace(QUIET, fov=math.radians(90.0))
    model = NoisyPerception(cfg, dt=DT)
    state = world.state()
    model.reset(state, np.random.default_rng(0))
    p = model.perceive(state)[0]
    assert not p.ball_visible and math.isinf(p.ball_age) and np.all(np.isnan(p.ball))
    turn = np.array([[0.0, 0.0, 2.0, 0.0]])
    for _ in range(40):
        state = world.step(turn)
        p = model.perceive(state)[0]
        if p.ball_visible:
            break
    assert p.ball_visible
    np.testing.assert_allclose(p.ball, [-2.0, 0.0])
    for k in range(1, 6):
        state = world.step(np.array([[0.0, 0.0, 0.0, 0.0]]))
        world.pose[0, 2] = 0.0  # look away
        p = model.perceive(world.state())[0]
        assert not p.ball_visible
        assert p.ball_age == pytest.approx(k * DT)
        np.testing.assert_allclose(p.ball, [-2.0, 0.0])


def test_latency_delays_the_estimate_by_k_steps() -> None:
    cfg = replace(QUIET, latency_steps=3)
    runs = rollout(cfg, seed=0, steps=30)
    for k in range(3, 30):
        est = np.array([p.pose for p in runs[k][1]])
        truth = runs[k - 3][0].robot_pose
        np.testing.assert_allclose(est, truth, atol=1e-12)
        vel = np.array([p.velocity for p in runs[k][1]])
        np.testing.assert_allclose(vel, runs[k - 3][0].robot_velocity, atol=1e-12)
    np.testing.assert_allclose(runs[1][1][0].pose, runs[0][0].robot_pose[0])


def test_detections_are_expressed_in_the_estimated_frame() -> None:
    # Sway only: the pose error is deterministic given the phase, and detections are noise-free.
    cfg = replace(QUIET, sway_lateral=0.05, sway_heading=0.08)
    for state, percepts, _ in rollout(cfg, seed=2, steps=40):
        bodies = state.bodies()
        for i, perc in enumerate(percepts):
            x, y, th = state.robot_pose[i]
            xe, ye, the = perc.pose
            d = the - th
            c, s = math.cos(d), math.sin(d)
            rel = bodies[perc.obstacle_ids, :2] - [x, y]
            expect = np.column_stack(
                [xe + c * rel[:, 0] - s * rel[:, 1], ye + s * rel[:, 0] + c * rel[:, 1]]
            )
            np.testing.assert_allclose(perc.obstacles[:, :2], expect, atol=1e-12)


def test_relocalisation_jump_rate_within_poisson_interval() -> None:
    cfg = replace(QUIET, relocalisation_rate=1.0, relocalisation_jump_xy=0.3)
    world = moving_world()
    model = NoisyPerception(cfg, dt=DT)
    state = world.state()
    model.reset(state, np.random.default_rng(4))
    jumps_seen = 0
    prev = None
    for _ in range(1000):
        perc = model.perceive(state)
        err = np.array([p.pose[:2] for p in perc]) - state.robot_pose[:, :2]
        if prev is not None:
            jumps_seen += int((np.hypot(*(err - prev).T) > 1e-6).sum())
        prev = err
        state = world.step(COMMANDS)
    expected = 4 * 1000 * -math.expm1(-1.0 * DT)
    assert abs(model._pose.jumps - expected) <= Z99 * math.sqrt(expected) + 1
    # Each jump shows in the estimate (bias otherwise decays smoothly: tiny steps).
    assert jumps_seen >= model._pose.jumps - 4


def percept_arrays(runs) -> list[np.ndarray]:
    out = []
    for _, percepts, _ in runs:
        for p in percepts:
            out += [p.pose, p.velocity, p.ball, p.obstacles, p.obstacle_ids, [p.ball_age]]
    return out


def test_same_seed_identical_different_seed_different() -> None:
    cfg = PerceptionConfig.high()
    a = percept_arrays(rollout(cfg, seed=21, steps=150))
    b = percept_arrays(rollout(cfg, seed=21, steps=150))
    c = percept_arrays(rollout(cfg, seed=22, steps=150))
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert len(a) != len(c) or any(
        np.shape(x) != np.shape(y) or not np.array_equal(x, y, equal_nan=True)
        for x, y in zip(a, c, strict=True)
    )


def test_reset_with_the_same_seed_replays_the_episode() -> None:
    model = NoisyPerception(PerceptionConfig(), dt=DT)
    traces = []
    for _ in range(2):
        w = moving_world()
        state = w.state()
        model.reset(state, np.random.default_rng(99))
        trace = []
        for _ in range(60):
            trace += [p.obstacles.copy() for p in model.perceive(state)]
            state = w.step(COMMANDS)
        traces.append(trace)
    for a, b in zip(*traces, strict=True):
        np.testing.assert_array_equal(a, b)


def test_default_noise_is_plausible() -> None:
    errs = []
    for state, percepts, _ in rollout(PerceptionConfig(), seed=8, steps=400):
        est = np.array([p.pose for p in percepts])
        errs.append(np.hypot(*(est[:, :2] - state.robot_pose[:, :2]).T))
        for p in percepts:
            assert np.all(np.isfinite(p.obstacles)) and np.all(np.isfinite(p.pose))
            assert p.obstacles.shape[0] == p.obstacle_velocity.shape[0] == p.obstacle_ids.shape[0]
    errs = np.concatenate(errs)
    assert 0.01 < np.median(errs) < 0.2  # centimetres to a decimetre, not metres


def test_vectorised_flicker_chain_equals_the_step_by_step_chain() -> None:
    # The detection model runs the flicker chains a block of steps ahead in one vectorised pass;
    # it must be the same chain as stepping on -> stay[k], off -> turn[k] one step at a time.
    from soccer_env.perception.detection import run_flicker

    rng = np.random.default_rng(0)
    for trial in range(60):
        steps = int(rng.integers(1, 200))
        shape = (int(rng.integers(1, 5)), int(rng.integers(1, 8)))
        p_off, p_on = (0.03, 0.3) if trial % 3 == 0 else (rng.random(), rng.random())
        stay = rng.random((steps, *shape)) >= p_off
        turn = rng.random((steps, *shape)) < p_on
        on = start = rng.random(shape) < 0.5
        expected = np.empty((steps, *shape), dtype=bool)
        for k in range(steps):
            on = expected[k] = np.where(on, stay[k], turn[k])
        np.testing.assert_array_equal(run_flicker(start, stay, turn), expected)
