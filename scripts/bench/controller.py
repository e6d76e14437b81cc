"""controller: one baseline tick (perception -> DAVG -> trajectory -> cf-MPC), 8 obstacles.

A scene with 8 standing people between the robot and the ball is rolled out once with the LMPC
baseline (noise-free, full-view perception, so all 8 bodies are obstacles on every tick); the
world states and infos are kept. Each configuration then replays those ticks in order (so warm
starts and the replanning policy behave as in the loop) for several interleaved rounds; the median
round is reported per stage. Perception is timed separately: the ``default`` noisy model perceiving
the same world states. The paper runs its loop at ~400 Hz (LMPC) and 80-100 Hz (NMPC); the issue's
target is >= 1 kHz for the LMPC tick with 8 obstacles. The shield rows (issue 14) time
``agents.shield.SafetyShield`` alone on the same ticks, fed recorded proposals, beside the LMPC
tick of the same run (target: <= 0.5 ms per tick on an idle host).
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
        info_mode="full",  # the controller's structured info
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


def shield_rows(infos: list[dict[str, Any]], rounds: int) -> dict[str, dict[str, float]]:
    """Per-tick cost of :class:`agents.shield.SafetyShield` on the recorded ticks, for two
    proposal streams: the baseline's own (safe: the fast check passes) and the straight
    chaser's (walks at the people: the QP runs on many ticks)."""
    import agents
    from agents.base import Controller
    from agents.shield import SafetyShield

    class Replayed(Controller):
        """Returns recorded proposals in order (its own cost ~0): the shield's act time is
        the shield's cost alone."""

        def __init__(self, actions: list[np.ndarray]) -> None:
            self.actions, self.i = actions, 0

        def reset(self, seed: Any, info: Any) -> None:
            self.i = 0

        def act(self, observation: Any, info: Any) -> np.ndarray:
            self.i += 1
            return self.actions[self.i - 1]

    obs = np.zeros(51, np.float32)
    streams = {}
    for name in ("davg_lmpc", "straight_chaser"):
        ctrl = agents.make(name)
        ctrl.reset(0, infos[0])
        streams[name] = [np.asarray(ctrl.act(obs, i), np.float32) for i in infos]
    out = {}
    for name, actions in streams.items():
        shield = SafetyShield(Replayed(actions))
        times = []
        for _ in range(rounds + 1):  # the first round warms up
            shield.reset(0, infos[0])
            t0 = time.perf_counter()
            for info in infos:
                shield.act(obs, info)
            times.append((time.perf_counter() - t0) / len(infos))
        m = shield.shield_metrics()
        out[f"shield({name} proposals)"] = {
            "act": 1e3 * statistics.median(times[1:]),
            "qp_rate": m["qp_solves"] / max(1, m["ticks"]),
            "intervention_rate": m["intervention_rate"],
            "qp_failures": float(m["qp_failures"]),
        }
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
    lmpc = results.get("lmpc n_sides=10 every_tick", {}).get("act", float("nan"))
    head = f"{'act':>6s} {'/lmpc':>6s} {'QP rate':>8s} {'changed':>8s}"
    print(f"\n{'shield (agents.shield)':34s} {head}")
    for name, r in shield_rows(infos, args.rounds).items():
        results[name] = r
        print(
            f"{name:34s} {r['act']:6.3f} {r['act'] / lmpc:6.2f} {r['qp_rate']:8.2f} "
            f"{r['intervention_rate']:8.2f}  (QP failures {r['qp_failures']:.0f})"
        )
    return results
