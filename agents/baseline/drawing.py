"""The baseline's Fig. 13 overlay: old path (blue), new path (red), MPC horizon (yellow),
keep-out circles (orange)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["HORIZON", "KEEP_OUT", "NEW_PATH", "OLD_PATH", "draw_plan"]

# Fig. 13's colours: red for the new path, blue for the old one; the MPC horizon in yellow.
NEW_PATH = (230, 40, 40)
OLD_PATH = (60, 110, 255)
HORIZON = (255, 220, 0)
KEEP_OUT = (255, 140, 0)


def draw_plan(
    overlay: Any,
    old_path: np.ndarray | None,
    path: np.ndarray | None,
    horizon: np.ndarray | None,
    keep_out: np.ndarray,
) -> None:
    """Draw the plan on top of what ``overlay`` holds (the caller clears it); ``horizon``: the
    MPC's predicted states (n, 3) or None."""
    if old_path is not None and len(old_path) >= 2:
        overlay.polyline(old_path, color=OLD_PATH, width=2)
        overlay.circles(old_path, 0.05, color=OLD_PATH)
    if path is not None and len(path) >= 2:
        overlay.polyline(path, color=NEW_PATH, width=3)
        overlay.circles(path, 0.06, color=NEW_PATH)
    if horizon is not None:
        overlay.polyline(horizon[:, :2], color=HORIZON, width=2)
        overlay.circles(horizon[:, :2], 0.03, color=HORIZON)
    if len(keep_out):
        overlay.circles(keep_out[:, :2], keep_out[:, 2], color=KEEP_OUT)
