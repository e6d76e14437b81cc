"""Summary statistics with 95% bootstrap confidence intervals (``scipy.stats.bootstrap``).

Time-to-ball (like time to first sight and approach time) is right-censored: an episode that
times out only says "more than T". Its median is the Kaplan–Meier median (:func:`km_survival`,
the arithmetic of ``scipy.stats.ecdf`` on ``scipy.stats.CensoredData``): the first time the
survival function drops to 0.5 or below; infinite when fewer than half the episodes reached the
ball. Its CI bootstraps that estimator over episodes (percentile method; BCa needs a finite
jackknife, which a median that may be infinite does not give).

Means use BCa; degenerate samples (all equal: e.g. zero collisions everywhere) get the point
interval [v, v] instead of BCa's NaN. Every bootstrap draws from a generator seeded by a fixed
seed so that a summary is a pure function of its records.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 2000
N_RESAMPLES_KM = 1000
SEED = 20240613


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95% CI (NaN when undefined, inf for an unbounded KM median)."""

    value: float
    low: float
    high: float
    n: int

    def as_dict(self) -> dict[str, float | int | None]:
        def clean(v: float) -> float | None:
            return None if math.isnan(v) else v

        return {
            "value": clean(self.value),
            "low": clean(self.low),
            "high": clean(self.high),
            "n": self.n,
        }


def mean_ci(values: np.ndarray | list[float], seed: int = SEED) -> Estimate:
    """Sample mean and its 95% BCa bootstrap CI."""
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    m = float(x.mean())
    if n == 1 or np.all(x == x[0]):
        return Estimate(m, m, m, n) if n > 1 else Estimate(m, math.nan, math.nan, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = stats.bootstrap(
            (x,),
            np.mean,
            confidence_level=CONFIDENCE,
            n_resamples=N_RESAMPLES,
            method="BCa",
            vectorized=True,
            rng=np.random.default_rng(seed),
        )
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    if not (math.isfinite(lo) and math.isfinite(hi)):  # BCa failed (near-degenerate): percentile
        draws = res.bootstrap_distribution
        lo, hi = (float(v) for v in np.quantile(draws, [0.025, 0.975]))
    return Estimate(m, lo, hi, n)


def km_survival(times: np.ndarray, reached: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Kaplan–Meier product-limit survival function at the distinct times: ``(t, S(t))``
    with S = prod over t_i <= t of (n_i - d_i) / n_i (n_i at risk, d_i events at t_i). The same
    floating-point arithmetic as ``scipy.stats.ecdf(CensoredData(...)).sf`` (which, without
    censoring, computes 1 - cumulative share instead of the product), without its per-call
    overhead: the bootstrap evaluates it a thousand times per cell."""
    t = np.asarray(times, dtype=float)
    e = np.asarray(reached).astype(bool)
    u, inverse, counts = np.unique(t, return_inverse=True, return_counts=True)
    if e.all():
        return u, 1 - np.cumsum(counts) / t.size
    at_risk = t.size - np.searchsorted(np.sort(t), u, side="left")
    events = np.bincount(inverse.ravel(), weights=e.ravel(), minlength=u.size).astype(int)
    return u, np.cumprod((at_risk - events) / at_risk)


def km_median(times: np.ndarray, reached: np.ndarray) -> float:
    """Kaplan–Meier median of right-censored times: ``times`` (n,) [s] are the event times where
    ``reached`` is true and the censoring times (time limits) elsewhere. ``inf`` when the
    survival function never drops to 0.5, NaN for no data."""
    t = np.asarray(times, dtype=float)
    e = np.asarray(reached).astype(bool)
    if t.size == 0:
        return math.nan
    if not e.any():
        return math.inf
    u, sf = km_survival(t, e)
    below = np.flatnonzero(sf <= 0.5)
    return float(u[below[0]]) if below.size else math.inf


def km_median_ci(times: np.ndarray, reached: np.ndarray, seed: int = SEED) -> Estimate:
    """KM median time and its 95% percentile-bootstrap CI (episodes resampled with their
    censoring flags)."""
    t = np.asarray(times, dtype=float)
    e = np.asarray(reached).astype(float)
    n = int(t.size)
    med = km_median(t, e)
    if n < 2 or not (e.any()):
        return Estimate(med, math.nan if n < 2 else math.inf, math.nan if n < 2 else math.inf, n)
    if np.all(e == 1) and np.all(t == t[0]):
        return Estimate(med, med, med, n)

    def stat(tt: np.ndarray, ee: np.ndarray) -> float:
        return km_median(tt, ee)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = stats.bootstrap(
            (t, e),
            stat,
            paired=True,
            vectorized=False,
            confidence_level=CONFIDENCE,
            n_resamples=N_RESAMPLES_KM,
            method="percentile",
            rng=np.random.default_rng(seed),
        )
    return Estimate(med, float(res.confidence_interval.low), float(res.confidence_interval.high), n)


def km_curve(times: np.ndarray, reached: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Step points (t, S(t)) of the KM survival function, starting at (0, 1), for plotting."""
    t = np.asarray(times, dtype=float)
    e = np.asarray(reached).astype(bool)
    if not e.any():
        return np.array([0.0, float(t.max()) if t.size else 0.0]), np.array([1.0, 1.0])
    sf = stats.ecdf(stats.CensoredData(uncensored=t[e], right=t[~e])).sf
    return np.concatenate(([0.0], sf.quantiles)), np.concatenate(([1.0], sf.probabilities))
