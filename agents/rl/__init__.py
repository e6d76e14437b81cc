"""RL agents with Stable-Baselines3: training (PPO, SAC), trained models as controllers.

- :mod:`agents.rl.config`: ``TrainConfig`` and its CLI.
- :mod:`agents.rl.envs`: training scenarios, vectorised + normalised envs, observation signature.
- :mod:`agents.rl.train`: ``train(cfg)`` (eval, checkpoints, TensorBoard, resume, export).
- :mod:`agents.rl.policy`: ``load_sb3_controller(path)`` (what ``agents.make("sb3:PATH")`` uses).
- :mod:`agents.rl.multiagent`: parameter sharing over the parallel env.
- :mod:`agents.rl.curriculum`: opponent-tier / noise curriculum.
- :mod:`agents.rl.curves`: learning-curve PNGs for the report.

Submodules are imported on demand so ``import agents`` stays free of torch.
"""
