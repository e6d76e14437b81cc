"""Scripted opponents: registry, validation, limits, closed-loop behaviour, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from soccer_env.behaviours import (
    ROBOT_BEHAVIOURS,
    TIERS,
    Goalie,
    make_robot_behaviour,
    resolve_skill,
)
from soccer_env.behaviours.skill import OMEGA_MAX, VX_MAX, VX_MIN, VY_MAX, turn_and_run
from soccer_env.perception import NoisyPerception, PerceptionConfig, PerfectPerception
from tests.soccer_env.kinematic_world import KinematicWorld

DT = 0.05
REACH = 0.3 + 0.11 + 0.15
NAMES = ("ball_chaser", "interceptor", "marker", "goalie")


def cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def test_registered_under_their_names() -> None:
    for name in (*NAMES, "idle"):
        assert name in ROBOT_BEHAVIOURS
    with pytest.raises(ValueError, match=r"unknown robot behaviour 'ball_chaserr'.*'ball_chaser'"):
        make_robot_behaviour("ball_chaserr")


def test_tiers_and_overrides() -> None:
    assert set(TIERS) == {"easy", "medium", "hard"}
    assert TIERS["easy"].speed_fraction < TIERS["medium"].speed_fraction < 1.0
    assert TIERS["hard"].reaction_delay < TIERS["easy"].reaction_delay
    b = make_robot_behaviour("ball_chaser", tier="hard", speed_fraction=0.3)
    assert b.skill.speed_fraction == 0.3
    assert b.skill.reaction_delay == TIERS["hard"].reaction_delay
    assert resolve_skill("easy", aggressiveness=1.0).aggressiveness == 1.0


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"speed_fraction": 0.0}, r"speed_fraction: must be in \(0, 1\]"),
        ({"speed_fraction": 1.5}, r"speed_fraction: must be in \(0, 1\]"),
        ({"reaction_delay": -0.1}, r"reaction_delay: must be a finite number >= 0"),
        ({"reaction_delay": math.inf}, r"reaction_delay"),
        ({"aggressiveness": 1.2}, r"aggressiveness: must be in \[0, 1\]"),
        ({"aggressiveness": math.nan}, r"aggressiveness"),
        ({"tier": "legendary"}, r"tier: unknown tier 'legendary'.*'easy', 'medium', 'hard'"),
    ],
)
@pytest.mark.parametrize("name", NAMES)
def test_invalid_skill_names_the_field(name: str, params: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_robot_behaviour(name, **params)


def test_invalid_specific_params() -> None:
    with pytest.raises(ValueError, match="distance: must be a finite number > 0"):
        make_robot_behaviour("marker", distance=-1.0)
    with pytest.raises(ValueError, match="line_offset"):
        make_robot_behaviour("goalie", line_offset=-0.5)
    world = KinematicWorld([[0, 0, 0], [1, 1, 0]], ["blue", "red"])
    b = make_robot_behaviour("interceptor", target="blue_7")
    with pytest.raises(ValueError, match=r"target: no robot named 'blue_7'.*'blue_0', 'red_0'"):
        b.reset(1, world.state(), np.random.default_rng(0))


def run(world, behaviours, perception=None, steps=200, seed=0, external=None):
    """Closed loop: behaviours (index -> behaviour) act on their percepts; ``external`` maps an
    index to a function of the ground-truth state (a stand-in controller)."""
    perception = perception or PerfectPerception()
    state = world.state()
    rng = np.random.default_rng(seed)
    perception.reset(state, rng)
    for i, b in behaviours.items():
        b.reset(i, state, rng)
    states, commands = [state], []
    for _ in range(steps):
        percepts = perception.perceive(state)
        cmd = np.zeros((state.n_robots, 4))
        for i, b in behaviours.items():
            cmd[i] = b.act(i, state, percepts[i], DT)
        for i, f in (external or {}).items():
            cmd[i] = f(state)
        commands.append(cmd)
        state = world.step(cmd)
        states.append(state)
    return states, np.array(commands)


def scattered_world(poses, ball) -> KinematicWorld:
    return KinematicWorld(
        robot_pose=poses,
        robot_team=["blue", "blue", "red", "red"],
        human_position=[[0.0, 4.0]],
        ball=ball,
        dt=DT,
    )


coord = st.floats(-6.5, 6.5)
pose = st.tuples(coord, st.floats(-4.0, 4.0), st.floats(-math.pi, math.pi))


@settings(max_examples=25, deadline=None, derandomize=True)
@given(poses=st.lists(pose, min_size=4, max_size=4), ball=st.tuples(coord, st.floats(-4, 4)))
def test_commands_finite_and_inside_limits(poses, ball) -> None:
    world = scattered_world(poses, ball)
    behaviours = {
        0: make_robot_behaviour("marker", target="red_0", tier="hard"),
        1: make_robot_behaviour("goalie", tier="easy"),
        2: make_robot_behaviour("ball_chaser", tier="hard", aggressiveness=1.0),
        3: make_robot_behaviour("interceptor", target="blue_0", tier="medium"),
    }
    _, cmds = run(world, behaviours, NoisyPerception(PerceptionConfig.high(), dt=DT), steps=30)
    assert np.all(np.isfinite(cmds))
    assert np.all((cmds[..., 0] >= VX_MIN - 1e-12) & (cmds[..., 0] <= VX_MAX + 1e-12))
    assert np.all(np.abs(cmds[..., 1]) <= VY_MAX + 1e-12)
    assert np.all(np.abs(cmds[..., 2]) <= OMEGA_MAX + 1e-12)
    assert set(np.unique(cmds[..., 3])) <= {0.0, 1.0}


def test_speed_fraction_scales_the_limits() -> None:
    world = KinematicWorld([[-5, 0, 0.0], [5, 3, 0]], ["red", "blue"], ball=(4.0, 0.0), dt=DT)
    b = make_robot_behaviour("ball_chaser", speed_fraction=0.4, reaction_delay=0.0)
    _, cmds = run(world, {0: b}, steps=40)
    assert cmds[:, 0, 0].max() == pytest.approx(0.4 * VX_MAX)
    assert np.all(np.abs(cmds[:, 0, 2]) <= 0.4 * OMEGA_MAX + 1e-12)


@pytest.mark.parametrize("tier", ["easy", "hard"])
def test_ball_chaser_reaches_and_kicks_toward_the_goal(tier: str) -> None:
    # Red attacks -x; it starts beside the ball, facing away (the ball is outside its FOV).
    world = KinematicWorld(
        [[3.0, 2.0, math.pi / 2], [-5.0, -3.0, 0.0]], ["red", "blue"], ball=(1.0, 0.0), dt=DT
    )
    chaser = make_robot_behaviour("ball_chaser", tier=tier)
    states, _ = run(world, {0: chaser}, NoisyPerception(PerceptionConfig(), dt=DT), steps=300)
    d = [np.hypot(*(s.robot_pose[0, :2] - s.ball_position)) for s in states]
    # A kick moves the ball 0.2 m within the step it happens in, so recorded gaps stay above
    # the reach; the kick count is the evidence that it got there.
    assert d[0] > 2.0 and min(d) < REACH + 0.25
    assert world.kicks >= 1
    assert states[-1].ball_position[0] < 1.0 - 1.0  # the ball went toward the -x goal


def test_reaction_delay_postpones_the_response() -> None:
    def first_turn(delay: float) -> int:
        world = KinematicWorld([[0.0, 0.0, 0.0]], ["red"], ball=(3.0, 0.0), dt=DT)
        b = make_robot_behaviour("ball_chaser", reaction_delay=delay, speed_fraction=1.0)
        perception = PerfectPerception()
        state = world.state()
        perception.reset(state, np.random.default_rng(0))
        b.reset(0, state, np.random.default_rng(0))
        for k in range(30):
            if k == 5:
                world.ball[:] = [0.0, 3.0]  # the ball jumps to the robot's left
                state = world.state()
            cmd = b.act(0, state, perception.perceive(state)[0], DT)
            if cmd[2] > 0.5:
                return k
            world.pose[:] = [0.0, 0.0, 0.0]  # hold the robot still: only timing matters
            state = world.step(np.zeros((1, 4)))
        return -1

    assert first_turn(0.0) == 5
    assert first_turn(0.5) == 5 + 10


def straight_to_ball(index: int, speed: float = 1.5):
    return lambda s: turn_and_run(s.robot_pose[index], s.ball_position, speed, slow_radius=0.1)


def blocking_run(opponent: str, tier: str = "medium", seed: int = 0):
    world = KinematicWorld(
        [[-4.0, 0.0, 0.0], [1.0, 3.0, -math.pi / 2]], ["blue", "red"], ball=(3.0, 0.0), dt=DT
    )
    params = {"tier": tier, "target": "blue_0"} if opponent == "interceptor" else {}
    b = make_robot_behaviour(opponent, **params)
    states, _ = run(
        world,
        {1: b},
        NoisyPerception(PerceptionConfig(), dt=DT),
        steps=120,
        seed=seed,
        external={0: straight_to_ball(0)},
    )
    return states


def first_contact(states) -> tuple[int | None, float]:
    """First step at which red would collide with blue before blue reaches the ball."""
    closest = math.inf
    for k, s in enumerate(states):
        blue, red, ball = s.robot_pose[0, :2], s.robot_pose[1, :2], s.ball_position
        if np.hypot(*(blue - ball)) <= REACH:
            return None, closest
        gap = float(np.hypot(*(blue - red)))
        closest = min(closest, gap)
        if gap <= 0.6:
            return k, gap
    return None, closest


@pytest.mark.parametrize(("tier", "lateral"), [("medium", 0.5), ("hard", 0.2)])
@pytest.mark.parametrize("seed", [0, 1])
def test_interceptor_cuts_off_a_straight_line_robot(tier: str, lateral: float, seed: int) -> None:
    states = blocking_run("interceptor", tier, seed)
    k, _ = first_contact(states)
    assert k is not None, "the interceptor never got in the way"
    s = states[k]
    blue, red, ball = s.robot_pose[0, :2], s.robot_pose[1, :2], s.ball_position
    u = (ball - blue) / np.hypot(*(ball - blue))
    assert (red - blue) @ u > 0.3  # in front of blue, toward the ball: a block, not a graze
    assert abs(cross(u, red - blue)) < lateral  # hard: head-on; medium: arrives late, side-on


def test_easy_interceptor_still_closes_in_and_passive_does_not() -> None:
    # Easy (half speed, 0.4 s reaction) is too slow to cut this robot off, but it tries.
    _, easy = first_contact(blocking_run("interceptor", "easy"))
    _, passive = first_contact(blocking_run("idle"))
    assert easy < 1.2
    assert passive > 2.0


def test_interceptor_ends_up_between_target_and_ball() -> None:
    world = KinematicWorld(
        [[-3.0, 1.0, 0.0], [2.0, 3.0, math.pi]], ["blue", "red"], ball=(2.0, -1.0), dt=DT
    )
    b = make_robot_behaviour("interceptor", target="blue_0", tier="medium")
    states, _ = run(world, {1: b}, NoisyPerception(PerceptionConfig(), dt=DT), steps=200)
    blue, ball = np.array([-3.0, 1.0]), np.array([2.0, -1.0])
    seg = ball - blue
    for s in states[-40:]:
        red = s.robot_pose[1, :2]
        t = (red - blue) @ seg / (seg @ seg)
        lateral = abs(cross(seg, red - blue)) / np.hypot(*seg)
        assert 0.05 < t < 0.95
        assert lateral < 0.3


def test_marker_shadows_goal_side() -> None:
    world = KinematicWorld(
        [[0.0, 0.0, 0.0], [3.0, 2.0, math.pi]], ["blue", "red"], ball=(4.0, 0.0), dt=DT
    )
    m = make_robot_behaviour("marker", target="blue_0", distance=1.2, tier="hard")
    slow = lambda s: np.array([0.3, 0.1, 0.0, 0.0])  # noqa: E731
    states, _ = run(world, {1: m}, PerfectPerception(), steps=240, external={0: slow})
    for s in states[-60:]:
        blue, red = s.robot_pose[0, :2], s.robot_pose[1, :2]
        goal = s.field.own_goal("red")
        assert abs(np.hypot(*(red - blue)) - 1.2) < 0.25
        assert np.hypot(*(red - goal)) < np.hypot(*(blue - goal))


@pytest.mark.parametrize("ball", [(-3.0, 2.0), (-1.0, -3.5), (0.0, 0.5), (-6.0, 1.0)])
def test_goalie_stays_on_its_line_between_ball_and_goal(ball) -> None:
    world = KinematicWorld(
        [[-6.0, 0.0, 0.0], [4.0, 0.0, math.pi]], ["blue", "red"], ball=ball, dt=DT
    )
    g = make_robot_behaviour("goalie", line_offset=0.6, tier="medium")
    states, _ = run(world, {0: g}, NoisyPerception(PerceptionConfig.low(), dt=DT), steps=160)
    assert isinstance(g, Goalie)
    goal = states[0].field.own_goal("blue")
    x_line = goal[0] + 0.6
    for s in states[-40:]:
        p = s.robot_pose[0, :2]
        assert abs(p[0] - x_line) < 0.2
        assert abs(p[1]) <= s.field.goal_width / 2 + 0.2
        b = np.asarray(ball)
        if b[0] - goal[0] > 0.6 and abs(b[1]) * 0.6 / (b[0] - goal[0]) < 1.3:
            # On the segment goal centre -> ball: cross product ~ 0.
            seg = b - goal
            assert abs(cross(seg, p - goal)) / np.hypot(*seg) < 0.2
        # It faces the ball.
        to_ball = math.atan2(b[1] - p[1], b[0] - p[0])
        assert abs(math.remainder(to_ball - s.robot_pose[0, 2], 2 * math.pi)) < 0.35


def test_closed_loop_determinism_under_the_seed() -> None:
    def trajectory(seed: int) -> np.ndarray:
        world = scattered_world(
            [[-3, 0, 0], [-5, 2, 0], [2, 1, math.pi], [5, -1, math.pi]], (0.0, 0.5)
        )
        behaviours = {
            0: make_robot_behaviour("ball_chaser"),
            1: make_robot_behaviour("marker", target="red_0"),
            2: make_robot_behaviour("interceptor", target="blue_0", tier="hard"),
            3: make_robot_behaviour("goalie"),
        }
        noise = NoisyPerception(PerceptionConfig(), dt=DT)
        states, _ = run(world, behaviours, noise, steps=120, seed=seed)
        return np.array([s.robot_pose for s in states])

    a, b, c = trajectory(3), trajectory(3), trajectory(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
