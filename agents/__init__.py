"""Controllers behind one interface, and the evaluation that compares them on paired seeds."""

from agents.base import Controller

__all__ = ["Controller"]
