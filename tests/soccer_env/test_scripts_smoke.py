"""The env's command-line front ends run with tiny budgets."""

from __future__ import annotations

import argparse

from scripts import evaluate
from scripts.bench import env as bench_env


def test_evaluate_prints_metrics_table(capsys):
    evaluate.main(["--seed", "0"])
    out = capsys.readouterr().out
    assert "time_to_ball" in out and "blue_0" in out
    assert "True" in out  # the straight-line walker reaches the ball in the default scenario


def test_env_benchmark_prints_ratio(capsys):
    parser = argparse.ArgumentParser()
    bench_env.add_arguments(parser)
    result = bench_env.run(parser.parse_args(["--steps", "20", "--rounds", "1"]))
    out = capsys.readouterr().out
    assert "mpe2 simple_tag" in out and "soccer_env[truth]" in out and "ratio" in out
    assert result["soccer_env[truth]"] > 0 and result["soccer_env[default]"] > 0
    assert result["mpe2"] > 0
