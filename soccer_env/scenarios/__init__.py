"""Scenario library: named, seeded starting situations as data (TOML), and a random generator."""

from soccer_env.scenarios.generator import random_scenario
from soccer_env.scenarios.library import (
    available_scenarios,
    get_scenario,
    register_scenario,
    resolve_scenario,
)
from soccer_env.scenarios.spec import (
    EXTERNAL,
    HumanSpec,
    RobotSpec,
    Scenario,
    load_scenario,
    red_opponent,
    sample_start,
    scenario_from_dict,
)

__all__ = [
    "EXTERNAL",
    "HumanSpec",
    "RobotSpec",
    "Scenario",
    "available_scenarios",
    "get_scenario",
    "load_scenario",
    "random_scenario",
    "red_opponent",
    "register_scenario",
    "resolve_scenario",
    "sample_start",
    "scenario_from_dict",
]
