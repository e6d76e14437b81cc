"""Smoke test of ``scripts/benchmark.py mpc`` with a tiny budget (timings are not asserted)."""

from __future__ import annotations

import argparse
import math
import re

from scripts.bench import mpc

# The bench prints agreements with ``{:.1e}``; ``nan``/``inf`` must be caught, not skipped.
_NUMBER = re.compile(r"^[-+]?(?:\d+(?:\.\d*)?(?:e[-+]?\d+)?|nan|inf)$", re.IGNORECASE)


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
    # The routes solve the same problems: every printed cost agreement is finite and small.
    line = out.split("agreement:", 1)[1].splitlines()[0]
    tokens = [tok.strip(",;()") for tok in line.split()]
    values = [float(tok) for tok in tokens if _NUMBER.match(tok)]
    assert len(values) == 2, line  # one horizon: one LMPC and one NMPC agreement
    assert all(math.isfinite(v) and v < 1e-2 for v in values), line
