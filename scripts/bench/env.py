"""env: soccer_env parallel-API steps/s beside PettingZoo MPE2 simple_tag (4 agents), same run.

Both envs step with random actions drawn beforehand from their own action spaces (so the figure is
env throughput, not action sampling), no rendering, resetting when an episode ends. Rounds of the
two envs are interleaved and the median per env is reported, which keeps the ratio meaningful on a
shared, noisy machine.
"""

from __future__ import annotations

import argparse
import operator
import statistics
import time
from collections.abc import Callable
from typing import Any

from scripts.bench.clock import CLOCKS, add_clock_argument

TARGET_RATIO = 1.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=2000, help="env steps per round")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds per env")
    parser.add_argument("--scenario", default="match_default", help="soccer_env scenario")
    parser.add_argument("--task", default="match", choices=["gotoball", "match"])
    parser.add_argument(
        "--perception",
        nargs="+",
        default=["truth", "default"],
        help="perception settings to measure, each 'truth' (ground truth) or a preset name",
    )
    parser.add_argument("--seed", type=int, default=0)
    add_clock_argument(parser)
    parser.add_argument(
        "--breakdown",
        action="store_true",
        help="also print where a soccer_env step goes (us per step per stage, CPU time)",
    )


def _stepper(
    env: Any, seed: int, pool_size: int = 256, clock: Callable[[], float] = time.perf_counter
) -> Callable[[int], float]:
    """A function running ``n`` parallel-API steps of ``env`` and returning the seconds taken
    (by ``clock``)."""
    env.reset(seed=seed)
    agents = list(env.possible_agents)
    pool = []
    for a in agents:
        env.action_space(a).seed(seed)
    for _ in range(pool_size):
        pool.append({a: env.action_space(a).sample() for a in agents})

    def run(n: int) -> float:
        t0 = clock()
        for k in range(n):
            live = env.agents
            if not live:
                env.reset()
                live = env.agents
            acts = pool[k % pool_size]
            env.step({a: acts[a] for a in live})
        return clock() - t0

    return run


def make_soccer(args: argparse.Namespace, perception: str) -> Any:
    """The measured env; ``perception`` is "truth" (ground truth) or a perception preset name."""
    import soccer_env

    return soccer_env.parallel_env(
        scenario=args.scenario,
        task=args.task,
        perception=None if perception == "truth" else perception,
    )


def make_mpe() -> Any:
    from mpe2 import simple_tag_v3

    return simple_tag_v3.parallel_env(num_good=1, num_adversaries=3, num_obstacles=2, max_cycles=25)


def run(args: argparse.Namespace) -> dict[str, float]:
    envs = {f"soccer_env[{p}]": make_soccer(args, p) for p in args.perception}
    mpe = make_mpe()
    clock = CLOCKS[args.clock]
    runners = {name: _stepper(env, args.seed, clock=clock) for name, env in envs.items()}
    runners["mpe2"] = _stepper(mpe, args.seed, clock=clock)
    for r in runners.values():
        r(min(200, args.steps))  # warm-up
    rates: dict[str, list[float]] = {k: [] for k in runners}
    for _ in range(args.rounds):
        for name, r in runners.items():
            rates[name].append(args.steps / r(args.steps))
    med = {k: statistics.median(v) for k, v in rates.items()}
    first = next(iter(envs.values()))
    sc = first.scenario
    print(
        f"env suite: parallel API, random actions, no rendering; {args.steps} steps x "
        f"{args.rounds} interleaved rounds, median steps/s ({args.clock} clock)"
    )
    print(
        f"  soccer_env {args.task} '{sc.name}': {len(sc.robots)} robots "
        f"({len(first.possible_agents)} agents), {len(sc.humans)} humans, ball, "
        f"{first.config.physics.physics_hz:g} Hz physics / {first.config.physics.control_hz:g} Hz"
    )
    print(f"  mpe2 simple_tag_v3 (3 adversaries + 1 good agent, 2 obstacles): {med['mpe2']:8.0f}")
    out = {"mpe2": med["mpe2"]}
    for name in envs:
        ratio = med[name] / med["mpe2"]
        verdict = "meets" if ratio >= TARGET_RATIO else "BELOW"
        print(
            f"  {name:28s} {med[name]:8.0f}  ratio {ratio:.2f}x "
            f"({verdict} the {TARGET_RATIO}x target)"
        )
        out[name] = med[name]
        out[f"{name}/ratio"] = ratio
    if args.breakdown:
        for name, env in envs.items():
            stages, total = breakdown(env, args.steps, args.seed)
            parts = ", ".join(f"{k} {v:.0f}" for k, v in stages.items())
            print(f"  {name} us/step (CPU): total {total:.0f} = {parts}")
            out.update({f"{name}/us/{k}": v for k, v in stages.items()})
    for env in envs.values():
        env.close()
    mpe.close()
    return out


# Stages timed by :func:`breakdown`: label -> (object path from the env, method names; the first
# one the object has is timed: the batched builders, else the per-agent ones of older versions).
_STAGES = {
    "physics": ("world", ("step",)),
    "snapshot": ("world", ("state",)),
    "perception": ("_perception", ("perceive",)),
    "metrics": ("_task.metrics", ("update",)),
    "observations": ("", ("_observe_agents", "_observe")),
    "infos": ("", ("_infos", "_info")),
}


def breakdown(env: Any, steps: int, seed: int) -> tuple[dict[str, float], float]:
    """CPU microseconds per step spent in each stage of ``env.step`` (and the rest), measured by
    wrapping the stage methods on this env instance for ``steps`` steps (then unwrapped).

    CPU time of this thread (``time.thread_time``), so time the OS gives to other processes on a
    shared machine is not counted; the wrappers add well under a microsecond per stage call."""
    clock = time.thread_time
    spent = dict.fromkeys(_STAGES, 0.0)
    wrapped = []
    for label, (path, methods) in _STAGES.items():
        obj = operator.attrgetter(path)(env) if path else env
        method = next((m for m in methods if hasattr(obj, m)), None)
        if obj is None or method is None:
            continue
        inner = getattr(obj, method)

        def timed(*a: Any, _inner: Any = inner, _label: str = label, **k: Any) -> Any:
            t0 = clock()
            try:
                return _inner(*a, **k)
            finally:
                spent[_label] += clock() - t0

        setattr(obj, method, timed)
        wrapped.append((obj, method))
    try:
        run = _stepper(env, seed)
        run(min(200, steps))  # warm-up (also resets)
        for label in spent:
            spent[label] = 0.0
        t0 = clock()
        run(steps)
        total = clock() - t0
    finally:
        for obj, method in wrapped:
            delattr(obj, method)  # drop the instance attribute: the class method again
    stages = {k: v / steps * 1e6 for k, v in spent.items()}
    stages["rest"] = total / steps * 1e6 - sum(stages.values())
    return stages, total / steps * 1e6
