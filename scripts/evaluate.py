"""Evaluate controllers with paired seeds on the scenario library, the generalisation families
(``--suite generalisation --split validation``) and scenario files (the README's main job).

``python -m scripts.evaluate --help`` lists the options; the logic lives in
:mod:`agents.evaluation.cli`.
"""

from agents.evaluation.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
