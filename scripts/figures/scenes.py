"""The planner-level scene of the paper's Figs. 10 and 11 (start pose, goal pose, obstacle
circles ``(x, y, r)`` in m), shared by the DAVG and the MPC figures."""

import numpy as np

FIG10_START = (-6.0, -0.5, 0.3)
FIG10_GOAL = (6.0, 0.8, 0.0)
FIG10_OBSTACLES = np.array(
    [
        [-3.4, -0.3, 0.8],
        [-1.2, 1.0, 0.5],
        [0.4, -0.5, 1.1],
        [2.6, 0.9, 0.7],
        [3.2, -1.4, 0.45],
        [-1.4, -2.4, 0.6],
    ]
)
