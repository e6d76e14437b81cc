"""Scripted actors: opponents, team-mates and humans walking about."""

from soccer_env.behaviours.base import (
    HUMAN_BEHAVIOURS,
    ROBOT_BEHAVIOURS,
    HumanBehaviour,
    HumanCommand,
    RobotBehaviour,
    make_human_behaviour,
    make_robot_behaviour,
)

__all__ = [
    "HUMAN_BEHAVIOURS",
    "ROBOT_BEHAVIOURS",
    "HumanBehaviour",
    "HumanCommand",
    "RobotBehaviour",
    "make_human_behaviour",
    "make_robot_behaviour",
]
