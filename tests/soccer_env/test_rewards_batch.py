"""The batched per-step reward helpers equal the per-agent term functions, bit for bit."""

from __future__ import annotations

import numpy as np

from soccer_env.config import TaskConfig
from soccer_env.rewards import gotoball_step, gotoball_terms, match_step, match_terms


def test_gotoball_step_matches_terms_and_sum():
    rng = np.random.default_rng(0)
    task = TaskConfig()
    agents, idx = ["blue_0", "red_0", "red_1"], [0, 2, 3]
    for _ in range(100):
        prev, gap = rng.normal(size=4).tolist(), rng.normal(size=4).tolist()
        coll = rng.integers(0, 3, 4).tolist()
        reached = (rng.random(4) < 0.3).tolist()
        rewards, terms = gotoball_step(task, agents, idx, prev, gap, coll, reached)
        for n, (a, i) in enumerate(zip(agents, idx, strict=True)):
            want = gotoball_terms(task, prev[i], gap[i], coll[i], reached[i])
            assert terms[n] == want and list(terms[n]) == list(want)
            assert rewards[a] == float(sum(want.values()))


def test_match_step_matches_terms_and_sum():
    rng = np.random.default_rng(1)
    task = TaskConfig(kind="match")
    agents, idx, teams = ["blue_0", "blue_1", "red_0"], [0, 1, 2], ("blue", "blue", "red")
    for goal_for in (None, "blue", "red"):
        prev, cur = rng.uniform(0, 9, 3).tolist(), rng.uniform(0, 9, 3).tolist()
        coll = rng.integers(0, 3, 3).tolist()
        rewards, terms = match_step(task, agents, idx, teams, goal_for, prev, cur, coll)
        for n, (a, i) in enumerate(zip(agents, idx, strict=True)):
            want = match_terms(task, teams[i], goal_for, prev[i], cur[i], coll[i])
            assert terms[n] == want and list(terms[n]) == list(want)
            assert rewards[a] == float(sum(want.values()))
