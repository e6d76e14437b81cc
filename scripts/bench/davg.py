"""DAVG solving time (Table I layout) against pyvisgraph and the literal oracle.

For each cell (N_obs ∈ {2, 4, 6, 8} × N_arc ∈ {4, 10, 18}) the same random scenes are solved by
``planners.davg`` (turn cost on, active region on), by pyvisgraph (build + shortest_path on the same
polygons; no turn cost) and by the literal Algorithms 1–2 oracle in ``tests/planners``. Median
milliseconds per scene; the paper's published Table I row is printed for reference (its hardware and
language differ: i7-12700T, unspecified implementation), so only the same-run ratios are comparable.

The scaling row (``--scaling-bodies``, default 50 200 500) times DAVG alone on many bodies: on the
field (:func:`random_scene`, the pitch crowded) and spread (:func:`spread_scene`, the same density
of bodies as 8 on the field, on a pitch grown to fit them), with the median active obstacle count.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from planners.davg import DAVGConfig, DAVGPlanner
from scripts.bench.clock import CLOCKS, add_clock_argument

FIELD = (14.0, 9.0)  # m, the RoboCup adult-size field of the paper
PAPER_ROW = {
    (2, 4): 0.33,
    (2, 10): 1.1,
    (4, 4): 0.53,
    (4, 10): 2.1,
    (6, 4): 0.77,
    (6, 10): 4.3,
    (8, 4): 1.41,
    (8, 10): 8.0,
}  # ms, Table I


def random_scene(
    rng: np.random.Generator, n_obs: int
) -> tuple[tuple[float, float, float], tuple[float, float], np.ndarray]:
    """Start near one end of the field, goal near the other, ``n_obs`` circles in between.

    Obstacles: centres uniform in the middle 10 m × 8 m, radii uniform in [0.3, 0.8] m (robots and
    people), overlaps allowed. Start/goal at x = ∓6.5 m so neither is ever covered.
    """
    half_x, half_y = FIELD[0] / 2, FIELD[1] / 2
    start = (-half_x + 0.5, float(rng.uniform(-3.0, 3.0)), float(rng.uniform(-np.pi, np.pi)))
    goal = (half_x - 0.5, float(rng.uniform(-3.0, 3.0)))
    obstacles = np.column_stack(
        [
            rng.uniform(-5.0, 5.0, n_obs),
            rng.uniform(-half_y + 0.5, half_y - 0.5, n_obs),
            rng.uniform(0.3, 0.8, n_obs),
        ]
    )
    return start, goal, obstacles


def spread_scene(
    rng: np.random.Generator, n_obs: int
) -> tuple[tuple[float, float, float], tuple[float, float], np.ndarray]:
    """:func:`random_scene` on a pitch scaled by ``sqrt(n_obs / 8)`` in both directions: ``n_obs``
    bodies at the density of 8 on the real pitch, start and goal at its two ends."""
    scale = max(1.0, math.sqrt(n_obs / 8.0))
    half_x, half_y = scale * FIELD[0] / 2, scale * FIELD[1] / 2
    start = (
        -half_x + 0.5,
        float(rng.uniform(-3.0, 3.0) * scale),
        float(rng.uniform(-np.pi, np.pi)),
    )
    goal = (half_x - 0.5, float(rng.uniform(-3.0, 3.0) * scale))
    obstacles = np.column_stack(
        [
            rng.uniform(-5.0 * scale, 5.0 * scale, n_obs),
            rng.uniform(-half_y + 0.5, half_y - 0.5, n_obs),
            rng.uniform(0.3, 0.8, n_obs),
        ]
    )
    return start, goal, obstacles


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=100, help="random scenes per cell (≥100)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the scene generator")
    parser.add_argument("--turn-weight", type=float, default=0.5, help="DAVG turn weight [m/rad]")
    parser.add_argument("--n-obs", type=int, nargs="+", default=[2, 4, 6, 8], help="N_obs values")
    parser.add_argument("--n-arc", type=int, nargs="+", default=[4, 10, 18], help="N_arc values")
    parser.add_argument(
        "--oracle-scenes",
        type=int,
        default=None,
        help="scenes per cell for the (slow) oracle; default: same as --scenes",
    )
    parser.add_argument(
        "--scaling-bodies",
        type=int,
        nargs="*",
        default=[50, 200, 500],
        help="body counts of the scaling row (none: skip it)",
    )
    parser.add_argument(
        "--scaling-scenes", type=int, default=20, help="random scenes per scaling cell"
    )
    add_clock_argument(parser)


def _median_ms(fn, scenes, clock=time.perf_counter) -> float:
    times = []
    for scene in scenes:
        t0 = clock()
        fn(*scene)
        times.append((clock() - t0) * 1e3)
    return statistics.median(times)


def run(args: argparse.Namespace) -> None:
    import pyvisgraph as vg

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from tests.planners.davg_oracle import oracle_plan

    if args.scenes < 1:
        raise ValueError(f"--scenes must be >= 1, got {args.scenes}")
    oracle_n = args.oracle_scenes or args.scenes
    clock_name = getattr(args, "clock", "wall")
    clock = CLOCKS[clock_name]
    print(
        f"DAVG solving time, median ms over {args.scenes} scenes/cell "
        f"(oracle: {oracle_n}), turn_weight={args.turn_weight}, seed={args.seed}, "
        f"clock={clock_name}"
    )
    header = f"{'N_obs':>5} {'N_arc':>5} | {'paper':>6} {'DAVG':>7} {'pyvisgraph':>10} "
    header += f"{'oracle':>8} | {'vs pyvg':>7} {'vs oracle':>9}"
    print(header)
    for n_obs in args.n_obs:
        for n_arc in args.n_arc:
            rng = np.random.default_rng([args.seed, n_obs, n_arc])
            scenes = [random_scene(rng, n_obs) for _ in range(args.scenes)]
            planner = DAVGPlanner(DAVGConfig(n_sides=n_arc, turn_weight=args.turn_weight))
            planner.plan(*scenes[0])  # warm-up

            def pyvg(start, goal, obstacles, n_arc=n_arc):
                polys = planner_polygons(obstacles, n_arc)
                graph = vg.VisGraph()
                graph.build([[vg.Point(x, y) for x, y in poly] for poly in polys], status=False)
                graph.shortest_path(vg.Point(start[0], start[1]), vg.Point(goal[0], goal[1]))

            def oracle(start, goal, obstacles, n_arc=n_arc):
                oracle_plan(start, goal, obstacles.tolist(), n_arc, args.turn_weight)

            davg_ms = _median_ms(planner.plan, scenes, clock)
            pyvg_ms = _median_ms(pyvg, scenes, clock)
            oracle_ms = _median_ms(oracle, scenes[:oracle_n], clock)
            paper = PAPER_ROW.get((n_obs, n_arc))
            paper_s = f"{paper:6.2f}" if paper is not None else f"{'-':>6}"
            print(
                f"{n_obs:>5} {n_arc:>5} | {paper_s} {davg_ms:7.3f} {pyvg_ms:10.2f} "
                f"{oracle_ms:8.2f} | {pyvg_ms / davg_ms:6.1f}x {oracle_ms / davg_ms:8.1f}x"
            )
    print(
        "paper Table I (ms): "
        + " ".join(f"{v:g}" for v in PAPER_ROW.values())
        + "  [N_obs 2,4,6,8 x N_arc 4,10]"
    )
    bodies = getattr(args, "scaling_bodies", [])
    if bodies:
        scaling(bodies, getattr(args, "scaling_scenes", 20), args, clock)


def scaling(bodies: list[int], n_scenes: int, args: argparse.Namespace, clock) -> None:
    """The scaling row: DAVG median ms (and active obstacles) on many bodies, N_arc = 10."""
    if n_scenes < 1:
        raise ValueError(f"--scaling-scenes must be >= 1, got {n_scenes}")
    print(f"\nDAVG scaling, N_arc=10, median over {n_scenes} scenes: ms (active obstacles)")
    print(f"{'bodies':>6} | {'field':>16} | {'spread':>16}")
    planner = DAVGPlanner(DAVGConfig(n_sides=10, turn_weight=args.turn_weight))
    for n in bodies:
        cells = []
        for gen in (random_scene, spread_scene):
            rng = np.random.default_rng([args.seed, n, 1])
            scenes = [gen(rng, n) for _ in range(n_scenes)]
            planner.plan(*scenes[0])  # warm-up
            times, active = [], []
            for scene in scenes:
                t0 = clock()
                path = planner.plan(*scene)
                times.append((clock() - t0) * 1e3)
                active.append(path.active_obstacles.size)
            cells.append(f"{statistics.median(times):8.2f} ({statistics.median(active):5.0f})")
        print(f"{n:>6} | {cells[0]:>16} | {cells[1]:>16}")


def planner_polygons(obstacles: np.ndarray, n_arc: int) -> np.ndarray:
    """(K, n, 2) polygon vertices exactly as DAVG builds them (for pyvisgraph)."""
    from planners.geometry import regular_polygons

    return regular_polygons(obstacles, n_arc).vertices
