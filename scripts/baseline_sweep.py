"""Gap-width sweep of the baseline (:mod:`agents.baseline.sweep`): where it starts to go
through a gap between two bodies, per controller setting.

Usage::

    python -m scripts.baseline_sweep --widths 0.6,0.7,0.8,0.9,1.0 --seeds 3 \\
        --controllers davg_lmpc,straight_chaser \\
        --controller-kwargs '{"davg_lmpc": {"margin": 0.055, "margin_per_m": 0.045}}'
"""

from __future__ import annotations

import argparse
import json

import agents
from agents.baseline.sweep import format_sweep, gap_sweep


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--widths", default="0.6,0.7,0.8,0.9,1.0", help="free widths [m], comma-separated"
    )
    p.add_argument("--seeds", type=int, default=3, help="episodes per width (seeds 0..N-1)")
    p.add_argument("--controllers", default="davg_lmpc,straight_chaser")
    p.add_argument("--controller-kwargs", default="{}", help='JSON {"label": {kwargs}}')
    p.add_argument("--perception", default="default")
    p.add_argument("--radius", type=float, default=0.4, help="body radius [m]")
    args = p.parse_args(argv)
    widths = [float(w) for w in args.widths.split(",")]
    kwargs = json.loads(args.controller_kwargs)
    rows = {}
    for label in args.controllers.split(","):
        kw = kwargs.get(label, {})
        rows[label] = gap_sweep(
            lambda label=label, kw=kw: agents.make(label, **kw),
            widths,
            range(args.seeds),
            args.perception,
            args.radius,
        )
    print(format_sweep(rows))


if __name__ == "__main__":
    main()
