"""Configuration of the DAVG planner."""

from __future__ import annotations

import math
from dataclasses import dataclass

from planners.geometry import DEFAULT_TOL


@dataclass(frozen=True)
class DAVGConfig:
    """DAVG planner settings (paper section II).

    :ivar n_sides: sides of the regular polygon standing for each circular obstacle (paper's
        N_arc; Table I uses 4 and 10, Fig. 10 uses 18). Integer ≥ 3.
    :ivar turn_weight: weight on turning in the augmented graph, cost = length + turn_weight ·
        Σ|Δheading| [m/rad]; 0 gives the plain visibility graph. ≥ 0.
    :ivar inflation: margin added to every obstacle radius before building the polygon [m]. ≥ 0.
    :ivar phase: rotation of vertex 0 of every polygon [rad]; vertex k is at phase + 2πk/n.
    :ivar active_region: restrict the graph to the active obstacles of section II-A (exact, see
        :mod:`planners.davg.active_region`); False builds the graph on all obstacles.
    :ivar prune_tangents: drop edges not tangent at both polygon ends (exact, see
        :mod:`planners.davg.visibility`); False keeps every visible edge.
    :ivar tolerance: depth below which a point or segment is considered on a polygon's boundary
        rather than inside it [m]. In (0, 1e-3].
    """

    n_sides: int = 10
    turn_weight: float = 0.5  # m/rad
    inflation: float = 0.0  # m
    phase: float = 0.0  # rad
    active_region: bool = True
    prune_tangents: bool = True
    tolerance: float = DEFAULT_TOL  # m

    def __post_init__(self) -> None:
        if isinstance(self.n_sides, bool) or not isinstance(self.n_sides, int) or self.n_sides < 3:
            raise ValueError(f"n_sides must be an integer >= 3, got {self.n_sides!r}")
        for name in ("turn_weight", "inflation"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if not isinstance(self.phase, (int, float)) or not math.isfinite(self.phase):
            raise ValueError(f"phase must be a finite number [rad], got {self.phase!r}")
        tol = self.tolerance
        if not isinstance(tol, (int, float)) or not math.isfinite(tol) or not 0 < tol <= 1e-3:
            raise ValueError(f"tolerance must be in (0, 1e-3] m, got {tol!r}")
        for name in ("active_region", "prune_tangents"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be a bool, got {getattr(self, name)!r}")
