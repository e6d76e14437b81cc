"""The NMPC's budgets: the wall-clock ``time_budget`` (on a fake clock, so the test is exact and
independent of the machine's load), the SQP iteration budget, and the multi-start search."""

from __future__ import annotations

import numpy as np
import pytest

import planners.mpc.base as mpc_base
import planners.mpc.nonlinear as mpc_nonlinear
import planners.mpc.sqp as mpc_sqp
from planners.models import rollout
from planners.mpc import MPCConfig, MPCStatus, NonlinearMPC
from scripts.bench.nmpc import random_instance


class _FakeClock:
    """``perf_counter`` advancing ``tick`` seconds on every call."""

    def __init__(self, tick: float) -> None:
        self.now, self.tick = 0.0, tick

    def perf_counter(self) -> float:
        self.now += self.tick
        return self.now


@pytest.fixture
def clock(monkeypatch):
    fake = _FakeClock(1e-4)
    for module in (mpc_base, mpc_nonlinear, mpc_sqp):
        monkeypatch.setattr(module, "time", fake)
    return fake


def _far(i: int):
    return random_instance(np.random.default_rng(2000 + i), far=True)


def _check_feasible_plan(cfg: MPCConfig, x0: np.ndarray, sol) -> None:
    assert np.all(sol.u >= np.array(cfg.u_min)) and np.all(sol.u <= np.array(cfg.u_max))
    np.testing.assert_allclose(sol.x, rollout(x0, sol.u, cfg.dt), atol=1e-12)
    assert np.all(np.nan_to_num(sol.slack) >= 0.0) and np.isfinite(sol.cost)


def test_time_budget_returns_the_best_iterate_before_the_deadline(clock):
    free_cfg = MPCConfig(max_obstacles=4)
    cfg = MPCConfig(max_obstacles=4, time_budget=0.0012)  # 12 clock readings
    limited = 0
    for i in range(6):
        x0, x_ref, u_ref, obs = _far(i)
        free = NonlinearMPC(free_cfg).solve(x0, x_ref, u_ref, obs)
        t0 = clock.now
        sol = NonlinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
        # Stopped before the next iteration would overrun: a few readings past it at most.
        assert clock.now - t0 <= cfg.time_budget + 10 * clock.tick
        assert sol.ok
        _check_feasible_plan(cfg, x0, sol)
        if sol.status is MPCStatus.TIME_LIMIT:
            limited += 1
            assert sol.iterations < free.iterations
    assert limited >= 3  # the budget really cut these solves short


def test_no_time_budget_never_reads_the_clock_to_stop(clock):
    """time_budget None (the default): the same result on any machine, fast or loaded."""
    x0, x_ref, u_ref, obs = _far(0)
    slow = _FakeClock(10.0)  # every reading 10 s later
    a = NonlinearMPC(MPCConfig(max_obstacles=4)).solve(x0, x_ref, u_ref, obs)
    clock.tick = slow.tick
    b = NonlinearMPC(MPCConfig(max_obstacles=4)).solve(x0, x_ref, u_ref, obs)
    np.testing.assert_array_equal(a.u, b.u)
    assert b.status is a.status is not MPCStatus.TIME_LIMIT


def test_iteration_budget_bounds_the_work_of_every_solve():
    cfg = MPCConfig(max_obstacles=4, sqp_iter_budget=8)
    mpc = NonlinearMPC(cfg)
    for i in range(10):
        x0, x_ref, u_ref, obs = _far(i)
        sol = mpc.solve(x0, x_ref, u_ref, obs)
        assert sol.ok and 1 <= sol.iterations <= cfg.sqp_iter_budget
        _check_feasible_plan(cfg, x0, sol)


def test_a_continued_tick_runs_only_the_warm_start(monkeypatch):
    """On a tick that continues the previous one (x0 where it was predicted, the data shifted by a
    step) the shifted previous best is the only start; a new situation tries every start."""
    runs: list[int] = []
    original = NonlinearMPC._sqp

    def counted(self, *args):
        runs.append(1)
        return original(self, *args)

    monkeypatch.setattr(NonlinearMPC, "_sqp", counted)
    u_ref = np.tile([0.8, 0.0, 0.1], (30, 1))
    x_ref = rollout(np.zeros(3), u_ref, 0.25)
    obs = np.array([[2.0, 0.35, 0.4]])  # centred near the reference: an active circle
    mpc = NonlinearMPC(MPCConfig(max_obstacles=2))
    x = np.zeros(3)
    per_tick = []
    for t in range(6):
        runs.clear()
        sol = mpc.solve(x, x_ref[t : t + 11], u_ref[t : t + 10], obs)
        per_tick.append(len(runs))
        x = sol.x[1]
    assert per_tick[0] == 2  # cold: the reference and the stop start
    assert per_tick[1:] == [1] * 5
    runs.clear()
    mpc.solve(x + np.array([0.5, 0.0, 0.0]), x_ref[6:17], u_ref[6:16], obs)  # a push
    assert len(runs) == 3


def test_the_lmpc_start_can_find_the_better_optimum():
    """An instance where the convex LMPC's solution leads the SQP to a cheaper optimum (7 %) than
    the reference and the stop starts; with it among the starts, that optimum is returned."""
    x0, x_ref, u_ref, obs = random_instance(np.random.default_rng(1057))
    costs = {
        starts: NonlinearMPC(MPCConfig(max_obstacles=4, sqp_starts=starts))
        .solve(x0, x_ref, u_ref, obs)
        .cost
        for starts in (("reference", "stop"), ("lmpc",), ("reference", "stop", "lmpc"))
    }
    assert costs[("lmpc",)] < 0.95 * costs[("reference", "stop")]
    assert costs[("reference", "stop", "lmpc")] == pytest.approx(costs[("lmpc",)], rel=1e-4)


def test_time_budget_keeps_a_reserve_for_the_wrap_up(clock):
    """The deadline is 90 % of the budget, so the whole solve, wrap-up included, ends within
    the budget on the fake clock (the reserve covers the readings after the last check)."""
    cfg = MPCConfig(max_obstacles=4, time_budget=0.004)  # 40 clock readings
    for i in range(6):
        x0, x_ref, u_ref, obs = _far(i)
        t0 = clock.now
        sol = NonlinearMPC(cfg).solve(x0, x_ref, u_ref, obs)
        assert clock.now - t0 <= cfg.time_budget
        assert sol.ok
        _check_feasible_plan(cfg, x0, sol)


def test_a_line_search_at_the_deadline_keeps_the_accepted_iterate(monkeypatch):
    """A backtracking search that reaches the deadline rejects the step and ends the solve
    instead of running on; the plan is still a feasible rollout."""
    stopped = 0
    for i in range(6):
        x0, x_ref, u_ref, obs = _far(i)
        mpc = NonlinearMPC(MPCConfig(max_obstacles=4, time_budget=10.0))
        search = mpc._line_search
        seen: list[bool] = []

        def at_deadline(*args, search=search, seen=seen):
            out = search(*args[:-1], -np.inf)  # the deadline is always past
            seen.append(out[-1])
            return out

        monkeypatch.setattr(mpc, "_line_search", at_deadline)
        sol = mpc.solve(x0, x_ref, u_ref, obs)
        assert sol.ok
        _check_feasible_plan(mpc.config, x0, sol)
        if False in seen:  # a step needed backtracking: the search stopped there (the best
            # result may still be an earlier start's, with its own status)
            assert seen.count(False) == 1 and seen[-1] is False  # nothing ran after it
            stopped += 1
    assert stopped >= 1
