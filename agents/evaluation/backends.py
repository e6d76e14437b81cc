"""Where episodes run: in this process, on local worker processes, or on Ray.

Each backend yields records as episodes finish (in completion order; the caller sorts). Workers
keep an :class:`~agents.evaluation.episode.EpisodeRunner` (env + controller caches) for their
lifetime. Episodes are independent and seeded from their task alone, so the results do not depend
on the backend or the number of workers. Local worker processes exit as soon as the parent dies
(even by SIGKILL, mid-episode): a watchdog thread in each waits for it.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import multiprocessing.connection
import os
import threading
import time
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from agents.evaluation.episode import EpisodeRunner, EpisodeTask, RunSettings
from agents.evaluation.schema import EpisodeRecord

BACKENDS = ("local", "ray")
REPO_ROOT = str(Path(__file__).resolve().parents[2])

_WORKER: EpisodeRunner | None = None


def _watch_parent(parent_pid: int) -> None:
    """Exit this process when the parent ``parent_pid`` is gone: wait for the parent's sentinel
    (portable, no polling), then confirm on POSIX that we were re-parented (the sentinel also
    fires if the parent merely closed its end)."""
    parent = multiprocessing.parent_process()
    if parent is not None and parent.sentinel is not None:
        multiprocessing.connection.wait([parent.sentinel])
        if os.name == "nt":
            os._exit(1)
    while os.getppid() == parent_pid:
        time.sleep(0.25)
    os._exit(1)


def _init_worker(settings: RunSettings, parent_pid: int | None = None) -> None:
    global _WORKER
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    if parent_pid is not None:
        threading.Thread(
            target=_watch_parent, args=(parent_pid,), name="exit-with-parent", daemon=True
        ).start()
    _WORKER = EpisodeRunner(settings)


def _run_in_worker(task: EpisodeTask) -> EpisodeRecord:
    assert _WORKER is not None
    return _WORKER.run(task)


def run_serial(tasks: Sequence[EpisodeTask], settings: RunSettings) -> Iterator[EpisodeRecord]:
    runner = EpisodeRunner(settings)
    try:
        for task in tasks:
            yield runner.run(task)
    finally:
        runner.close()


def run_processes(
    tasks: Sequence[EpisodeTask], settings: RunSettings, workers: int
) -> Iterator[EpisodeRecord]:
    """``workers`` spawned processes (spawn, not fork: safe with threads in the parent, e.g. torch
    or an OSQP build using OpenMP), at most ``2 * workers`` tasks in flight."""
    ctx = multiprocessing.get_context("spawn")
    pending = list(reversed(tasks))
    init = (settings, os.getpid())
    with ProcessPoolExecutor(workers, ctx, initializer=_init_worker, initargs=init) as ex:
        futures: set[Future[EpisodeRecord]] = set()
        while pending or futures:
            while pending and len(futures) < 2 * workers:
                futures.add(ex.submit(_run_in_worker, pending.pop()))
            done, futures = wait(futures, return_when=FIRST_COMPLETED)
            for f in done:
                yield f.result()


def run_ray(
    tasks: Sequence[EpisodeTask],
    settings: RunSettings,
    workers: int,
    address: str | None = None,
) -> Iterator[EpisodeRecord]:
    """Ray tasks on a local single-node cluster (``address=None``: started here with
    ``num_cpus=workers`` and shut down at the end) or on the cluster at ``address`` (the code must
    be importable there). One actor per worker keeps the env/controller caches warm."""
    import ray

    started = False
    if not ray.is_initialized():
        if address is None:
            ray.init(
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"PYTHONPATH": REPO_ROOT, "SDL_VIDEODRIVER": "dummy"}},
            )
        else:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        started = True
    try:
        actor_cls = ray.remote(num_cpus=1)(_RayWorker)
        actors = [actor_cls.remote(settings) for _ in range(workers)]
        pending = list(reversed(tasks))
        in_flight: dict[Any, Any] = {}
        idle = list(actors)
        while pending or in_flight:
            while pending and idle:
                actor = idle.pop()
                # ray types a handle as ActorHandle[T] | type[T]; on the type[T] side an
                # undecorated method has no .remote (the handle's has).
                in_flight[actor.run.remote(pending.pop())] = actor  # type: ignore[union-attr]
            done, _ = ray.wait(list(in_flight), num_returns=1)
            for ref in done:
                idle.append(in_flight.pop(ref))
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()


class _RayWorker:
    def __init__(self, settings: RunSettings) -> None:
        _init_worker(settings)

    def run(self, task: EpisodeTask) -> EpisodeRecord:
        return _run_in_worker(task)


def run_tasks(
    tasks: Sequence[EpisodeTask],
    settings: RunSettings,
    *,
    backend: str = "local",
    workers: int = 1,
    ray_address: str | None = None,
) -> Iterator[EpisodeRecord]:
    """Records of ``tasks`` as they finish, on ``backend`` (``"local"``: this process when
    ``workers == 1``, else that many processes; ``"ray"``)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    # Workers may run in another directory (Ray): give them absolute scenario file paths.
    files = tuple(str(Path(f).resolve()) for f in settings.scenario_files)
    settings = dataclasses.replace(settings, scenario_files=files)
    if backend == "ray":
        return run_ray(tasks, settings, workers, ray_address)
    if workers == 1 or len(tasks) <= 1:
        return run_serial(tasks, settings)
    return run_processes(tasks, settings, min(workers, len(tasks)))
