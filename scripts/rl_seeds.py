"""Across-seed aggregates (rliable IQM, stratified-bootstrap CIs) and learning curves of RL
recipes; the logic lives in :mod:`agents.rl.seed_cli`."""

from agents.rl.seed_cli import main

if __name__ == "__main__":
    raise SystemExit(main())
