"""controller: one baseline tick (perception -> DAVG -> trajectory -> cf-MPC), 8 obstacles.

A scene with 8 standing people between the robot and the ball is rolled out once with the LMPC
baseline (noise-free, full-view perception, so all 8 bodies are obstacles on every tick); the
world states and infos are kept. Each configuration then replays those ticks in order (so warm
starts and the replanning policy behave as in the loop) for several interleaved rounds; the median
round is reported per stage. Perception is timed separately: the ``default`` noisy model perceiving
the same world states. The paper runs its loop at ~400 Hz (LMPC) and 80-100 Hz (NMPC); the issue's
target is >= 1 kHz for the LMPC tick with 8 obstacles.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time
from typing import Any

import numpy as np

TARGET_HZ = 1000.0
STAGES = ("obstacles", "davg", "trajectory", "mpc")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ticks", type=int, default=200, help="recorded control ticks")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved replay rounds")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-nmpc", action="store_true", help="skip the NMPC rows")


def scene() -> dict[str, Any]:
    """8 standing people (radius 0.3-0.5 m) scattered between the robot and the ball."""
    people = [
        (-3.0, 0.4),
        (-2.0, -0.8),
        (-1.0, 0.9),
        (0.0, -0.2),
        (1.0, 1.2),
        (1.6, -1.0),
        (2.6, 0.3),
        (3.4, -0.9),
    ]
    radii = [0.45, 0.35, 0.5, 0.4, 0.3, 0.45, 0.35, 0.4]
    return {
        "name": "bench_8_obstacles",
        "robots": [{"team": "blue", "pose": [-5.0, 0.0, 0.0]}],
        "humans": [{"position": list(p), "radius": r} for p, r in zip(people, radii, strict=True)],
        "ball": [5.0, 0.2],
        "time_limit": 30.0,
    }


def record(ticks: int, seed: int) -> tuple[list[Any], list[dict[str, Any]]]:
    import gymnasium

    import agents
    import soccer_env  # noqa: F401
    from soccer_env.scenarios import scenario_from_dict

    env = gymnasium.make(
        "soccer_env/GoToBall-v0",
        scenario=scenario_from_dict(scene()),
        perception="none",
        disable_env_checker=True,
    )
    ctrl = agents.make("davg_lmpc")
    obs, info = env.reset(seed=seed)
    ctrl.reset(seed, info)
    states, infos = [], []
    while len(infos) < ticks:
        states.append(env.unwrapped.par.world_state)
        infos.append(copy.deepcopy(info))
        obs, _, term, trunc, info = env.step(ctrl.act(obs, info))
        if term or trunc:
            obs, info = env.reset(seed=seed + len(infos))
            ctrl.reset(seed, info)
    env.close()
    return states, infos


def time_perception(states: list[Any], seed: int) -> float:
    """Median per-tick seconds of the default noisy perception on the recorded states."""
    from soccer_env.perception import make_perception

    perc = make_perception("default", dt=0.05)
    perc.reset(states[0], np.random.default_rng(seed))
    t0 = time.perf_counter()
    for s in states:
        perc.perceive(s)
    return (time.perf_counter() - t0) / len(states)


def replay(ctrl: Any, infos: list[dict[str, Any]]) -> dict[str, float]:
    """Mean ms per stage over one replay (the controller's own stage timers) plus wall total."""
    ctrl.reset(0, infos[0])
    obs = np.zeros(51, np.float32)
    t0 = time.perf_counter()
    for info in infos:
        ctrl.act(obs, info)
    wall = (time.perf_counter() - t0) / len(infos)
    out = ctrl.stats.mean_ms()
    out["act"] = 1e3 * wall
    out["replan_rate"] = ctrl.stats.replans / max(1, ctrl.stats.timed_ticks)
    out["n_obstacles"] = float(np.mean([len(i["estimate"]["obstacles"]) for i in infos]))
    return out


def run(args: argparse.Namespace) -> dict[str, dict[str, float]]:
    from agents.baseline import DAVGMPCController
    from planners.davg import DAVGConfig

    states, infos = record(args.ticks, args.seed)
    configs: dict[str, DAVGMPCController] = {}
    for n_sides in (10, 6):
        for policy in ("every_tick", "on_invalidation"):
            configs[f"lmpc n_sides={n_sides:<2d} {policy}"] = DAVGMPCController(
                mpc_kind="linear", replan=policy, davg=DAVGConfig(n_sides=n_sides)
            )
    if not args.no_nmpc:
        configs["nmpc n_sides=10 every_tick"] = DAVGMPCController(mpc_kind="nonlinear")
    for c in configs.values():  # warm-up (imports, OSQP set-up, caches)
        replay(c, infos[: min(20, len(infos))])
    rounds: dict[str, list[dict[str, float]]] = {k: [] for k in configs}
    perc = []
    for _ in range(args.rounds):
        perc.append(time_perception(states, args.seed))
        for name, c in configs.items():
            rounds[name].append(replay(c, infos))
    perception_ms = 1e3 * statistics.median(perc)
    n_obs = statistics.mean(len(i["estimate"]["obstacles"]) for i in infos)
    print(
        f"{len(infos)} ticks, {n_obs:.1f} perceived obstacles per tick, median of {args.rounds} "
        f"rounds; perception (default noise) {perception_ms:.3f} ms/tick"
    )
    print(
        f"{'config':34s} {'obst':>6s} {'davg':>6s} {'traj':>6s} {'mpc':>6s} {'act':>6s} "
        f"{'+perc':>6s}  {'rate':>8s}  replans/tick"
    )
    results = {}
    for name, rs in rounds.items():
        med = {k: statistics.median(r[k] for r in rs) for k in rs[0]}
        tick = med["act"] + perception_ms
        hz = 1e3 / tick
        results[name] = {**med, "tick_ms": tick, "hz": hz}
        flag = "" if not name.startswith("lmpc") else (" >=1kHz" if hz >= TARGET_HZ else " <1kHz")
        print(
            f"{name:34s} {med['obstacles']:6.3f} {med['davg']:6.3f} {med['trajectory']:6.3f} "
            f"{med['mpc']:6.3f} {med['act']:6.3f} {tick:6.3f}  {hz:6.0f}Hz  "
            f"{med['replan_rate']:.2f}{flag}"
        )
    return results
