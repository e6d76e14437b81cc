"""Pure planning and control algorithms: geometry, DAVG, trajectories, models, cf-MPC.

numpy/scipy/osqp only; nothing here imports ``soccer_env`` or ``agents``.
"""
