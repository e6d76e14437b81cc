"""NMPC quality and time on random instances against CasADi + IPOPT, and the closed-loop ratio.

The NMPC is non-convex (each circle can be passed on either side, a heading turned either way), so
a local solver can return a KKT point that is not the best one. Instances (:func:`random_instance`):
a reference rolled out from random inputs, one to three circles (R = 0.2-0.6 m) centred within R
of a reference point (so the reference often runs through a circle), a start 5 cm / 0.05 rad off
the reference ("near") or anywhere within 2 m / 3 rad of it ("far", the stress set). Rows:

* quality, cold: a fresh solver per instance, against IPOPT (tol 1e-8) started from the rollout
  of the clipped ``u_ref``: share of instances whose cost is within 1e-3 and 5 % of IPOPT's (or
  lower), the worst cost ratio, solve-time percentiles (ms) and mean SQP iterations;
* quality, warm: one solver over all instances, so each is warm-started from an unrelated
  previous solve (a re-planned reference, a teleported robot);
* stress: "far" instances, warm, with ``time_budget`` = 50 ms (``--stress-budget``):
  percentiles, the share over the budget (wall clock, what the solver sees) and the worst time;
* closed loop: the Table II sequence of ``scripts.bench.mpc`` (N = 10), median ms per tick
  against IPOPT warm-started with primal and dual (same tolerance class), as a ratio (the least
  of three interleaved passes).

Each row is printed for the default configuration and for the previous default (one start: the
warm start, else the reference; 30 SQP iterations), in the same run. ``--clock cpu`` times each
solve by the calling thread's CPU time (IPOPT included: it runs in the calling thread): on a
shared machine the wall clock mostly measures the time spent descheduled.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planners.models import rollout
from planners.mpc import MPCConfig, NonlinearMPC
from scripts.bench.clock import CLOCKS, add_clock_argument
from scripts.bench.mpc import IpoptNMPC, scenario, time_ours

CONFIGS = {
    "default": {},
    "previous (1 start)": {"sqp_starts": ("warm",), "sqp_iter_budget": 30},
}


def random_instance(
    rng: np.random.Generator, horizon: int = 10, far: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(x0, x_ref, u_ref, obstacles)`` with 1-3 circles near the reference (module docstring)."""
    n = horizon
    u_ref = np.column_stack(
        [rng.uniform(0.3, 1.5, n), rng.uniform(-0.2, 0.2, n), rng.uniform(-0.6, 0.6, n)]
    )
    x_ref = rollout(np.array([0.0, 0.0, rng.uniform(-3.0, 3.0)]), u_ref, 0.25)
    if far:
        x0 = x_ref[0] + np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-3.0, 3.0)]
    else:
        x0 = x_ref[0] + rng.normal(0.0, 0.05, 3)
    k = int(rng.integers(1, 4))
    at = rng.integers(1, n + 1, k)
    th = x_ref[at, 2]
    normal = np.column_stack([-np.sin(th), np.cos(th)])
    radius = rng.uniform(0.2, 0.6, k)
    side = rng.uniform(-1.0, 1.0, k) * radius
    obstacles = np.column_stack([x_ref[at, :2] + normal * side[:, None], radius])
    return x0, x_ref, u_ref, obstacles


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--instances", type=int, default=200, help="random instances per set")
    parser.add_argument("--stress", type=int, default=300, help="far instances in the stress row")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ticks", type=int, default=60, help="closed-loop ticks (N = 10)")
    parser.add_argument(
        "--stress-budget", type=float, default=0.05, help="time_budget of the stress row [s]"
    )
    add_clock_argument(parser)


def _ipopt_costs(
    cfg: MPCConfig, problems: list, clock=time.perf_counter
) -> tuple[np.ndarray, np.ndarray]:
    """IPOPT from the reference (cold) on each problem: costs and times."""
    routes: dict[int, IpoptNMPC] = {}
    costs, times = [], []
    for p in problems:
        k = p[3].shape[0]
        if k not in routes:
            routes[k] = IpoptNMPC(cfg, k)
        routes[k].prev_u = None
        t0 = clock()
        costs.append(routes[k].solve(*p))
        times.append(clock() - t0)
    return np.array(costs), np.array(times)


def _ours(
    cfg: MPCConfig, problems: list, cold: bool, clock=time.perf_counter
) -> tuple[np.ndarray, ...]:
    """(costs, times by ``clock``, SQP iterations, wall-clock solve times)."""
    mpc = NonlinearMPC(cfg)
    costs, times, its, walls = [], [], [], []
    for p in problems:
        if cold:
            mpc.reset()
        t0 = clock()
        sol = mpc.solve(*p)
        times.append(clock() - t0)
        costs.append(sol.cost)
        walls.append(sol.solve_time)
        its.append(sol.iterations)
    return np.array(costs), np.array(times), np.array(its), np.array(walls)


def _row(name: str, ratio: np.ndarray, times: np.ndarray, its: np.ndarray | None = None) -> None:
    p50, p90, p99, worst = np.percentile(times, [50, 90, 99, 100]) * 1e3
    within = f"{np.mean(ratio <= 1.001):6.1%} {np.mean(ratio <= 1.05):6.1%} {ratio.max():6.2f}"
    its_s = f" {its.mean():6.1f}" if its is not None else f" {'-':>6}"
    print(f"  {name:<22}{within}  {p50:7.2f} {p90:7.2f} {p99:7.2f} {worst:7.2f}{its_s}")


def run(args: argparse.Namespace) -> None:
    base = MPCConfig(max_obstacles=4)
    rng = np.random.default_rng(args.seed)
    near = [random_instance(rng) for _ in range(args.instances)]
    far = [random_instance(rng, far=True) for _ in range(args.stress)]
    clock_name = getattr(args, "clock", "wall")
    clock = CLOCKS[clock_name]
    budget = float(getattr(args, "stress_budget", 0.05))
    c_ip, t_ip = _ipopt_costs(base, near, clock)
    head = f"  {'':<22}{'<=1e-3':>6} {'<=5%':>6} {'worst':>6}  {'p50':>7} {'p90':>7} {'p99':>7}"
    print(
        f"NMPC vs CasADi+IPOPT from the reference, {args.instances} random instances (N = 10, "
        "1-3 circles near the reference): share within 1e-3 / 5 % of IPOPT's cost, worst cost "
        f"ratio, ms per solve (p50 p90 p99 max; clock={clock_name}), mean SQP iterations"
    )
    print(head + f" {'max':>7} {'SQP it':>6}")
    _row("IPOPT (reference)", np.ones(len(near)), t_ip)
    for label, cold in (("cold", True), ("warm, unrelated", False)):
        for name, kw in CONFIGS.items():
            c, t, its, _ = _ours(MPCConfig(max_obstacles=4, **kw), near, cold, clock)
            _row(f"{label}: {name}"[:22], c / c_ip, t, its)
    ms = budget * 1e3
    print(
        f"stress: {args.stress} far instances (start within 2 m / 3 rad), warm, {ms:g} ms "
        f"budget (clock={clock_name}; over budget: by the wall clock)"
    )
    for name, kw in CONFIGS.items():
        cfg = MPCConfig(max_obstacles=4, time_budget=budget, **kw)
        c, t, its, wall = _ours(cfg, far, False, clock)
        over = float(np.mean(wall > budget))
        p50, p99, worst = np.percentile(t, [50, 99, 100]) * 1e3
        print(
            f"  {name:<22} p50 {p50:6.2f}  p99 {p99:6.2f}  max {worst:6.2f} ms, "
            f"{over:5.1%} over {ms:g} ms, {its.mean():5.1f} SQP iterations"
        )
    n = 10
    problems = scenario(n, args.ticks, MPCConfig(horizon=n, max_obstacles=2))
    # Three interleaved passes, the least median of each route: steadier on a shared machine.
    med: dict[str, float] = {}
    for _ in range(3):
        ip = IpoptNMPC(MPCConfig(horizon=n, max_obstacles=2), 2, tol=2e-4, warm_duals=True)
        t_ip = float(np.median([_timed(ip.solve, p, clock) for p in problems]))
        med["IPOPT"] = min(med.get("IPOPT", np.inf), t_ip)
        for name, kw in CONFIGS.items():
            mpc = NonlinearMPC(MPCConfig(horizon=n, max_obstacles=2, **kw))
            t = float(np.median(time_ours(mpc, problems, clock)[0]))
            med[name] = min(med.get(name, np.inf), t)
    print(
        f"closed loop (Table II sequence, N = 10, {args.ticks} ticks, least median of 3 "
        f"interleaved passes, clock={clock_name}): ms per tick, IPOPT / ours"
    )
    for name in CONFIGS:
        ours, ipopt = med[name] * 1e3, med["IPOPT"] * 1e3
        print(f"  {name:<22} {ours:7.3f} ms  IPOPT {ipopt:7.3f} ms  {ipopt / ours:5.1f}x")


def _timed(fn, p, clock=time.perf_counter) -> float:
    t0 = clock()
    fn(*p)
    return clock() - t0
