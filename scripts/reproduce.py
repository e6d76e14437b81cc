"""Reproduce the paper's figures as PNGs.

Usage: ``python -m scripts.reproduce [FIG ...] [--out docs/figures]``; with no FIG, all of them.
Each figure module in ``scripts/figures/`` exposes ``FIGURES: dict[str, Callable[[Path], Path]]``
mapping a name (``fig10``, ``fig11a``, ...) to a function that writes the PNG into the folder and
returns its path.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from collections.abc import Callable
from pathlib import Path

import scripts.figures as figures_pkg


def registry() -> dict[str, Callable[[Path], Path]]:
    out: dict[str, Callable[[Path], Path]] = {}
    for info in pkgutil.iter_modules(figures_pkg.__path__):
        module = importlib.import_module(f"scripts.figures.{info.name}")
        out.update(getattr(module, "FIGURES", {}))
    return out


def main(argv: list[str] | None = None) -> None:
    figs = registry()
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("figures", nargs="*", choices=[[], *sorted(figs)], metavar="FIG")
    parser.add_argument("--out", type=Path, default=Path("docs/figures"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.figures or sorted(figs):
        print(f"{name}: {figs[name](args.out)}")


if __name__ == "__main__":
    main()
