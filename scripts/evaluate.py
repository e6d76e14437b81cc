"""Evaluate controllers on the scenario library with paired seeds (the README's main job).

``python -m scripts.evaluate --help`` lists the options; the logic lives in
:mod:`agents.evaluation.cli`.
"""

from agents.evaluation.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
