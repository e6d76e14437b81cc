"""Scripted actors: opponents, team-mates and humans walking about.

Importing this package registers the built-in behaviours: robots ``idle``, ``ball_chaser``,
``interceptor``, ``marker``, ``goalie``; humans ``standing``, ``referee``, ``handler``, ``sudden``.
"""

from soccer_env.behaviours import humans, opponents  # noqa: F401  (registers the behaviours)
from soccer_env.behaviours.base import (
    HUMAN_BEHAVIOURS,
    ROBOT_BEHAVIOURS,
    HumanBehaviour,
    HumanCommand,
    RobotBehaviour,
    make_human_behaviour,
    make_robot_behaviour,
)
from soccer_env.behaviours.humans import Handler, Referee, Sudden, parking_spot
from soccer_env.behaviours.opponents import BallChaser, Goalie, Interceptor, Marker
from soccer_env.behaviours.skill import TIERS, Skill, resolve_skill

__all__ = [
    "HUMAN_BEHAVIOURS",
    "ROBOT_BEHAVIOURS",
    "TIERS",
    "BallChaser",
    "Goalie",
    "Handler",
    "HumanBehaviour",
    "HumanCommand",
    "Interceptor",
    "Marker",
    "Referee",
    "RobotBehaviour",
    "Skill",
    "Sudden",
    "make_human_behaviour",
    "make_robot_behaviour",
    "parking_spot",
    "resolve_skill",
]
