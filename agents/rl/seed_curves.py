"""Learning curves across training seeds: the mean over seeds with a 95 % bootstrap CI, against
environment steps or wall-clock time, for runs of the same recipe (``models/NAME_seed{k}``).

Each run's curve (:func:`agents.rl.curves.load_curves`) is interpolated linearly onto a common
grid that stops at the shortest run (no extrapolation). At every grid point the seeds are the
samples: the CI is rliable's percentile bootstrap over seeds (``get_interval_estimates`` on a
``(seeds, 1)`` score matrix, :data:`REPS` replicates, seeded as in
:mod:`agents.evaluation.aggregate`), so curves and the evaluation report use one estimator.
With fewer than 2 seeds the interval is the point itself.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from agents.rl.curves import load_curves

AXES = ("timesteps", "wall_time")
METRICS = ("return", "success_rate", "collisions", "time_to_ball")
REPS = 1000


def seed_curve(
    runs: Sequence[str | Path | Mapping[str, np.ndarray]],
    metric: str = "return",
    axis: str = "timesteps",
    points: int = 50,
) -> dict[str, np.ndarray]:
    """``{"x", "mean", "low", "high", "seeds"}`` of ``metric`` against ``axis`` over ``runs``
    (model folders, or curves as :func:`~agents.rl.curves.load_curves` returns them).

    :raises ValueError: an unknown metric or axis, a run without it, or no overlap.
    """
    if axis not in AXES:
        raise ValueError(f"axis must be one of {list(AXES)}, got {axis!r}")
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {list(METRICS)}, got {metric!r}")
    if not runs:
        raise ValueError("runs must name at least one run")
    curves = [r if isinstance(r, Mapping) else load_curves(r) for r in runs]
    xs, ys = [], []
    for i, c in enumerate(curves):
        for key in (axis, metric):
            if key not in c or not np.isfinite(np.asarray(c[key], float)).any():
                raise ValueError(f"run {i} has no {key!r} values (old logs lack wall_time)")
        x, y = np.asarray(c[axis], float), np.asarray(c[metric], float)
        ok = np.isfinite(x) & np.isfinite(y)
        xs.append(x[ok])
        ys.append(y[ok])
    lo, hi = max(x[0] for x in xs), min(x[-1] for x in xs)
    if not lo <= hi:
        raise ValueError(f"the runs' {axis} ranges do not overlap")
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([lo])
    samples = np.stack([np.interp(grid, x, y) for x, y in zip(xs, ys, strict=True)])
    mean = samples.mean(axis=0)
    if len(curves) < 2:
        low = high = mean.copy()
    else:
        low, high = _bootstrap(samples, metric, axis)
    return {"x": grid, "mean": mean, "low": low, "high": high, "seeds": np.array(len(curves))}


def _bootstrap(samples: np.ndarray, metric: str, axis: str) -> tuple[np.ndarray, np.ndarray]:
    from agents.evaluation.aggregate import _global_seed, _rliable, _seed

    library, metrics = _rliable()
    low, high = np.empty(samples.shape[1]), np.empty(samples.shape[1])
    for j in range(samples.shape[1]):
        with _global_seed(_seed("seed_curve", metric, axis, str(j))):
            _, ci = library.get_interval_estimates(
                {"x": samples[:, j : j + 1]}, metrics.aggregate_mean, reps=REPS
            )
        low[j], high[j] = np.asarray(ci["x"], float).ravel()[:2]
    return low, high


def plot_seed_curves(
    recipes: Mapping[str, Sequence[str | Path]],
    out_dir: str | Path,
    prefix: str = "seeds_",
    metrics: Sequence[str] = METRICS,
) -> list[Path]:
    """One PNG per metric with two panels (vs steps, vs wall-clock): per recipe (label -> its
    seeds' model folders) the mean over seeds and its 95 % CI band."""
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for metric in metrics:
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), dpi=120)
        for ax, axis in zip(axes, AXES, strict=True):
            for label, runs in recipes.items():
                try:
                    c = seed_curve(runs, metric, axis)
                except ValueError:
                    continue  # e.g. no wall_time in old logs
                scale = 1e6 if axis == "timesteps" else 60.0
                n = int(c["seeds"])
                ax.plot(c["x"] / scale, c["mean"], label=f"{label} ({n} seed{'s' * (n > 1)})")
                ax.fill_between(c["x"] / scale, c["low"], c["high"], alpha=0.2)
            ax.set_xlabel("env steps (M)" if axis == "timesteps" else "wall-clock (min)")
            ax.set_title(metric.replace("_", " "))
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"{prefix}{metric}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    return written
