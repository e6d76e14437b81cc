"""``python -m scripts.rl_seeds``: across-seed aggregates and learning curves of RL recipes.

Example (records of one paired evaluation of every seed's model)::

    python -m scripts.rl_seeds --records results/rl_seeds_val.jsonl --suite generalisation \\
        --recipe ppo=sb3:models/gotoball_ppo_gen_s0,sb3:models/gotoball_ppo_gen_s1 \\
        --curves ppo=models/gotoball_ppo_gen_s0,models/gotoball_ppo_gen_s1 \\
        --out docs/rl_seeds.md --json results/rl_seeds.json --figures docs/figures
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path


def _pairs(text: str) -> tuple[str, list[str]]:
    label, sep, rest = text.partition("=")
    items = [s for s in rest.split(",") if s]
    if not sep or not label or not items:
        raise argparse.ArgumentTypeError(f"expected LABEL=ITEM[,ITEM...], got {text!r}")
    return label, items


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m scripts.rl_seeds", description=__doc__.split("\n")[0]
    )
    p.add_argument("--records", type=Path, help="evaluation records (JSONL) of every seed's model")
    p.add_argument("--suite", default="generalisation", help="suite of the records to aggregate")
    p.add_argument(
        "--recipe",
        type=_pairs,
        action="append",
        default=[],
        help="LABEL=CONTROLLER,CONTROLLER,...: one recipe and its seeds' controllers (repeat)",
    )
    p.add_argument(
        "--curves",
        type=_pairs,
        action="append",
        default=[],
        help="LABEL=MODEL_DIR,MODEL_DIR,...: learning curves across these runs (repeat)",
    )
    p.add_argument("--figures", type=Path, default=None, help="folder for the curve PNGs")
    p.add_argument("--out", type=Path, default=None, help="markdown file for the tables")
    p.add_argument("--json", type=Path, default=None, help="JSON file for the aggregates")
    p.add_argument("--reps", type=int, default=2000, help="bootstrap replicates")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.recipe and args.records is None:
        raise SystemExit("--recipe needs --records")
    if args.curves and args.figures is None:
        raise SystemExit("--curves needs --figures")
    if args.recipe:
        from agents.evaluation.records import read_records
        from agents.rl.seed_aggregate import seed_aggregate, seed_aggregate_markdown

        _, records = read_records(args.records)
        try:
            agg = seed_aggregate(records, args.suite, dict(args.recipe), reps=args.reps)
        except ValueError as exc:
            raise SystemExit(f"error: {exc}") from None
        text = seed_aggregate_markdown(agg)
        print(text)
        if args.out:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(text)
        if args.json:
            args.json.parent.mkdir(parents=True, exist_ok=True)
            args.json.write_text(json.dumps(agg, indent=2) + "\n")
    if args.curves:
        from agents.rl.seed_curves import plot_seed_curves

        for path in plot_seed_curves(dict(args.curves), args.figures, prefix="rl_seeds_"):
            print(f"wrote {path}")
    return 0
