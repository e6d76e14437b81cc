"""Smoke test of ``scripts/benchmark.py mpc`` with a tiny budget (timings are not asserted)."""

from __future__ import annotations

import argparse

from scripts.bench import mpc


def test_mpc_benchmark_prints_table_ii_layout(capsys):
    parser = argparse.ArgumentParser()
    mpc.add_arguments(parser)
    mpc.run(parser.parse_args(["--horizons", "5", "--ticks", "4", "--repeats", "1"]))
    out = capsys.readouterr().out
    for row in (
        "LMPC ours (OSQP)",
        "LMPC cvxpy+OSQP",
        "LMPC paper",
        "NMPC ours (SQP",
        "NMPC CasADi+IPOPT",
        "NMPC paper",
        "speed-up vs cvxpy",
        "agreement",
    ):
        assert row in out
    # The routes solve the same problems: the printed cost agreement is small.
    agreement = out.split("agreement:")[1]
    values = [float(tok.strip(",;")) for tok in agreement.split() if "e-" in tok]
    assert values and max(values) < 1e-2
