"""Learning curves of trained models: timesteps vs eval return, success, collisions, time-to-ball.

Reads the ``evaluations.npz`` (SB3's EvalCallback: timesteps, per-episode returns) and
``eval_metrics.npz`` (:class:`agents.rl.callbacks.MetricsEvalCallback`) that
:func:`agents.rl.train.train` copies into each model folder, and draws one PNG per metric with a
line per model. Call :func:`plot_learning_curves` from the evaluation report.
:func:`trend` is the convergence test the trained models are reported with: the least-squares
slope of each curve over a trailing window of evaluations, with its 95 % interval.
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
    ``return_std`` and (if logged) ``success_rate``, ``collisions``, ``time_to_ball``,
    ``wall_time`` (s of training at each evaluation)."""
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
                for key in ("success_rate", "collisions", "time_to_ball", "wall_time"):
                    if key in m:
                        out[key] = np.asarray(m[key], dtype=float)
    return out


def trend(
    curves: dict[str, np.ndarray], window: float, metrics: tuple[str, ...] = ("return",)
) -> dict[str, dict[str, float]]:
    """Linear trend of each metric over the evaluations of the last ``window`` timesteps.

    A curve has plateaued on that window when the 95 % interval of its slope contains 0 (no
    trend distinguishable from the evaluation noise); the slope is per million timesteps.

    :param curves: as returned by :func:`load_curves`.
    :param window: timesteps before the last evaluation that the fit covers (> 0).
    :returns: metric -> ``slope_per_m``, ``ci95`` (half-width), ``p_value``, ``mean``, ``n``,
        ``plateau`` (1.0 or 0.0).
    """
    from scipy import stats

    if not window > 0:
        raise ValueError(f"window must be > 0 timesteps, got {window!r}")
    t = np.asarray(curves["timesteps"], dtype=float)
    if t.size == 0:
        raise ValueError("curves has no evaluations")
    sel = t >= t[-1] - window
    out: dict[str, dict[str, float]] = {}
    for key in metrics:
        if key not in curves:
            raise ValueError(f"metric {key!r} is not in the curves; have {sorted(curves)}")
        y = np.asarray(curves[key], dtype=float)[sel]
        x = t[sel] / 1e6
        ok = np.isfinite(y)
        if ok.sum() < 3:
            raise ValueError(
                f"window {window:g} holds {int(ok.sum())} evaluations of {key!r}; need 3"
            )
        fit = stats.linregress(x[ok], y[ok])
        half = float(stats.t.ppf(0.975, ok.sum() - 2) * fit.stderr)
        out[key] = {
            "slope_per_m": float(fit.slope),
            "ci95": half,
            "p_value": float(fit.pvalue),
            "mean": float(y[ok].mean()),
            "n": float(ok.sum()),
            "plateau": float(abs(fit.slope) <= half),
        }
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
