"""Train an SB3 agent on soccer_env (PPO by default, SAC or RecurrentPPO); see ``docs/rl.md``.

Usage: ``python -m scripts.train [--algo ppo|sac|recurrent_ppo] [--total-timesteps N] ...``
(``--help`` lists every option; ``--config FILE.json`` loads values, the CLI overrides them;
``--resume`` continues from the last checkpoint in ``--log-dir``; ``--export-best`` copies the
best evaluation's model into ``--out-dir`` at the end).
"""

from __future__ import annotations

import sys

from agents.rl.config import parse_config
from agents.rl.train import export_best, summarise, train


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    best = "--export-best" in argv
    if best:
        argv.remove("--export-best")
    cfg = parse_config(argv)
    result = train(cfg)
    print(summarise(result))
    if best:
        try:
            steps = export_best(cfg.log_dir, cfg.out_dir)
            print(f"exported the best evaluation's model ({steps} steps) to {cfg.out_dir}")
        except FileNotFoundError as exc:
            print(f"--export-best: {exc}; kept the final model")
    print(f"model: {result.out_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
