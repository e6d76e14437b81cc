"""A cf-MPC safety shield around any controller (issue 14): ``SafetyShield(controller, config)``,
also ``agents.make("shield:<name>")``. See ``docs/shield.md``."""

from agents.shield.config import ShieldConfig
from agents.shield.shield import SafetyShield, ShieldStats

__all__ = ["SafetyShield", "ShieldConfig", "ShieldStats"]
