"""Smoke tests of the DAVG benchmark suite and figure scripts (tiny budgets, no timing checks)."""

from __future__ import annotations

import os

import numpy as np

from scripts import benchmark
from scripts.bench.davg import random_scene
from scripts.figures.davg_figs import FIGURES

os.environ.setdefault("MPLBACKEND", "Agg")


def test_benchmark_suite_prints_table(capsys) -> None:
    benchmark.main(["davg", "--scenes", "2", "--n-obs", "2", "--n-arc", "4"])
    out = capsys.readouterr().out
    assert "pyvisgraph" in out and "0.33 1.1 0.53 2.1 0.77 4.3 1.41 8" in out
    row = next(line for line in out.splitlines() if line.split()[:2] == ["2", "4"])
    assert row.count("x") == 2  # both ratios printed


def test_random_scene_is_seeded_and_on_field() -> None:
    a = random_scene(np.random.default_rng(1), 8)
    b = random_scene(np.random.default_rng(1), 8)
    assert a[0] == b[0] and a[1] == b[1] and np.array_equal(a[2], b[2])
    obs = a[2]
    assert obs.shape == (8, 3) and np.all((obs[:, 2] >= 0.3) & (obs[:, 2] <= 0.8))
    assert np.all(np.abs(obs[:, 0]) <= 7) and np.all(np.abs(obs[:, 1]) <= 4.5)


def test_figures_are_written(tmp_path) -> None:
    assert sorted(FIGURES) == ["fig10", "fig11a", "fig11b", "fig11c", "fig11d"]
    for name, make in FIGURES.items():
        target = make(tmp_path)
        assert target.name == f"{name}.png" and target.stat().st_size > 10_000
