"""Learning curves of trained models: timesteps vs eval return, success, collisions, time-to-ball.

Reads the ``evaluations.npz`` (SB3's EvalCallback: timesteps, per-episode returns) and
``eval_metrics.npz`` (:class:`agents.rl.callbacks.MetricsEvalCallback`) that
:func:`agents.rl.train.train` copies into each model folder, and draws one PNG per metric with a
line per model. Call :func:`plot_learning_curves` from the evaluation report.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

PANELS = (
    ("return", "eval return (mean, +-1 sd)"),
    ("success_rate", "success rate"),
    ("collisions", "collisions per episode"),
    ("time_to_ball", "time-to-ball, successful episodes (median, s)"),
)


def load_curves(model_dir: str | Path) -> dict[str, np.ndarray]:
    """The eval logs of one model folder as arrays keyed ``timesteps``, ``return``,
    ``return_std`` and (if logged) ``success_rate``, ``collisions``, ``time_to_ball``."""
    d = Path(model_dir)
    path = d / "evaluations.npz"
    if not path.exists():
        raise FileNotFoundError(f"{d} has no evaluations.npz (train with eval_freq > 0)")
    out: dict[str, np.ndarray] = {}
    with np.load(path) as ev:
        out["timesteps"] = np.asarray(ev["timesteps"], dtype=float)
        res = np.asarray(ev["results"], dtype=float)
        out["return"], out["return_std"] = res.mean(axis=1), res.std(axis=1)
    mpath = d / "eval_metrics.npz"
    if mpath.exists():
        with np.load(mpath) as m:
            if len(m["timesteps"]) == len(out["timesteps"]):
                for key in ("success_rate", "collisions", "time_to_ball"):
                    out[key] = np.asarray(m[key], dtype=float)
    return out


def plot_learning_curves(
    models: dict[str, str | Path], out_dir: str | Path, prefix: str = "learning_"
) -> list[Path]:
    """Write ``<prefix><metric>.png`` into ``out_dir`` for each metric, one line per model.

    :param models: label -> model folder (e.g. ``{"PPO": "models/gotoball_ppo"}``).
    :returns: the PNG paths written.
    """
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = {label: load_curves(path) for label, path in models.items()}
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for key, title in PANELS:
        fig, ax = plt.subplots(figsize=(5.5, 3.5), dpi=120)
        drawn = False
        for label, c in curves.items():
            if key not in c:
                continue
            t = c["timesteps"] / 1e3
            ax.plot(t, c[key], marker=".", label=label)
            if key == "return":
                ax.fill_between(t, c[key] - c["return_std"], c[key] + c["return_std"], alpha=0.2)
            drawn = True
        ax.set_xlabel("timesteps (thousands)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
        if drawn:
            ax.legend()
        fig.tight_layout()
        path = out / f"{prefix}{key}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    return written
