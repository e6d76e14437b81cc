"""Benchmarks, each side by side with its named peer in the same run; results printed as ratios.

Usage: ``python -m scripts.benchmark {env,davg,mpc,nmpc,controller,all} [options]``. Each subcommand
lives in ``scripts/bench/<name>.py`` and exposes ``add_arguments(parser)`` and ``run(args)``.
"""

from __future__ import annotations

import argparse
import importlib

SUITES = ("env", "davg", "mpc", "nmpc", "controller")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    sub = parser.add_subparsers(dest="suite", required=True)
    modules = {}
    for name in SUITES:
        try:
            modules[name] = importlib.import_module(f"scripts.bench.{name}")
        except ModuleNotFoundError as exc:  # a suite not written yet
            if exc.name != f"scripts.bench.{name}":
                raise
            continue
        p = sub.add_parser(name, help=(modules[name].__doc__ or "").strip().splitlines()[0])
        modules[name].add_arguments(p)
    sub.add_parser("all", help="every suite with its default options")
    args = parser.parse_args(argv)
    if args.suite == "all":
        for name, module in modules.items():
            print(f"\n=== {name} ===")
            p = argparse.ArgumentParser()
            module.add_arguments(p)
            module.run(p.parse_args([]))
    else:
        modules[args.suite].run(args)


if __name__ == "__main__":
    main()
