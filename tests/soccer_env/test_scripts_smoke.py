"""The env benchmark runs with a tiny budget."""

from __future__ import annotations

import argparse

from scripts.bench import env as bench_env


def test_env_benchmark_prints_ratio(capsys):
    parser = argparse.ArgumentParser()
    bench_env.add_arguments(parser)
    result = bench_env.run(parser.parse_args(["--steps", "20", "--rounds", "1"]))
    out = capsys.readouterr().out
    assert "mpe2 simple_tag" in out and "soccer_env[truth]" in out and "ratio" in out
    assert result["soccer_env[truth]"] > 0 and result["soccer_env[default]"] > 0
    assert result["mpe2"] > 0
