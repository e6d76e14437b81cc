"""The tasks' batched per-step rewards equal the documented per-term formulas, bit for bit."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from soccer_env.config import make_config
from soccer_env.tasks import TASKS, BallCall, GoToBall, Match, make_task


def gotoball_terms(task, prev_gap, gap, new_collisions, reached_now):
    return {
        "progress": task.progress_weight * (prev_gap - gap),
        "collision": -task.collision_penalty * new_collisions,
        "time": -task.time_penalty,
        "success": task.success_bonus if reached_now else 0.0,
    }


def match_terms(task, team, goal_for, prev_ball_to_goal, ball_to_goal, new_collisions):
    goal = 0.0
    if goal_for is not None:
        goal = task.goal_reward if goal_for == team else -task.goal_reward
    return {
        "goal": goal,
        "ball_progress": task.ball_progress_weight * (prev_ball_to_goal - ball_to_goal),
        "collision": -task.collision_penalty * new_collisions,
        "time": -task.time_penalty,
    }


def test_the_registry_builds_each_kind():
    for kind, cls in TASKS.items():
        task = make_task(make_config(task=kind), ("blue", "red"))
        assert type(task) is cls and task.kind == kind
        assert list(task.zero_terms()) == list(task.reward_terms)


def test_gotoball_rewards_match_terms_and_sum():
    rng = np.random.default_rng(0)
    task = make_task(make_config(), ("blue", "blue", "red", "red"))
    assert isinstance(task, GoToBall) and task.targets is None
    agents, idx = ["blue_0", "red_0", "red_1"], [0, 2, 3]
    for _ in range(100):
        prev, gap = rng.normal(size=4).tolist(), rng.normal(size=4).tolist()
        coll = rng.integers(0, 3, 4).tolist()
        reached = (rng.random(4) < 0.3).tolist()
        task.ball_gap, task.reached = prev, list(reached)
        ctx = SimpleNamespace(agents=agents, robots=idx, ball=BallCall())
        out = task._outcome(ctx, gap, coll)  # type: ignore[arg-type]
        for n, (a, i) in enumerate(zip(agents, idx, strict=True)):
            now = gap[i] <= task.reach and not reached[i]
            want = gotoball_terms(task.config, prev[i], gap[i], coll[i], now)
            assert out.reward_terms[n] == want and list(out.reward_terms[n]) == list(want)
            assert out.rewards[a] == float(sum(want.values()))
            assert out.terminated[a] == (reached[i] or now)


def test_match_rewards_match_terms_and_sum():
    rng = np.random.default_rng(1)
    teams = ("blue", "blue", "red")
    task = make_task(make_config(task="match"), teams)
    assert isinstance(task, Match) and task.targets is not None
    agents, idx = ["blue_0", "blue_1", "red_0"], [0, 1, 2]
    for goal_for in (None, "blue", "red"):
        prev = rng.uniform(0, 9, 3).tolist()
        ball = rng.uniform(-3, 3, 2)
        cur = task._ball_to_goal(*ball.tolist())
        coll = rng.integers(0, 3, 3).tolist()
        task._ball_goal = prev
        state = SimpleNamespace(ball_position=ball)
        ctx = SimpleNamespace(agents=agents, robots=idx, state=state, ball=BallCall(goal_for))
        out = task._outcome(ctx, [0.0] * 3, coll)  # type: ignore[arg-type]
        for n, (a, i) in enumerate(zip(agents, idx, strict=True)):
            want = match_terms(task.config, teams[i], goal_for, prev[i], cur[i], coll[i])
            assert out.reward_terms[n] == want and list(out.reward_terms[n]) == list(want)
            assert out.rewards[a] == float(sum(want.values()))
            assert out.terminated[a] == (goal_for is not None)
