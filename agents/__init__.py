"""Controllers behind one interface, and the evaluation that compares them on paired seeds.

``agents.make(name, **kwargs)`` builds a registered controller (``available()`` lists the names),
``agents.register(name, factory)`` adds one. See :mod:`agents.base` for the interface and
:mod:`agents.evaluation` for the comparison.
"""

from agents.base import Controller
from agents.registry import available, make, register

__all__ = ["Controller", "available", "make", "register"]
