"""Shared input checks: the "did you mean" hint, unknown-name errors, numbers and parameters.

One place for what every config, scenario and registry look-up needs, so their messages agree.
"""

from __future__ import annotations

import difflib
import inspect
import math
from collections.abc import Callable, Iterable, Mapping
from numbers import Integral, Real
from typing import Any

__all__ = [
    "accepted_params",
    "check_params",
    "closest_hint",
    "is_int",
    "is_real",
    "unknown_name_error",
]


def closest_hint(name: object, valid: Iterable[str]) -> str:
    """``" Did you mean 'x'?"`` for the valid name closest to ``name``, or ``""``."""
    close = difflib.get_close_matches(str(name), list(valid), n=1)
    return f" Did you mean {close[0]!r}?" if close else ""


def unknown_name_error(kind: str, name: object, valid: Iterable[str]) -> ValueError:
    """``unknown <kind> 'name'. Did you mean 'x'? Valid: [...]``."""
    valid = sorted(valid)
    return ValueError(f"unknown {kind} {name!r}.{closest_hint(name, valid)} Valid: {valid}")


def is_real(x: object) -> bool:
    """A real number (Python or numpy), not a bool, not NaN."""
    return isinstance(x, Real) and not isinstance(x, bool) and not math.isnan(x)


def is_int(x: object) -> bool:
    """An integer (Python or numpy), not a bool."""
    return isinstance(x, Integral) and not isinstance(x, bool)


def accepted_params(factory: Callable[..., Any]) -> set[str] | None:
    """The keyword names ``factory`` accepts, or None if it takes any (``**kwargs`` that go
    nowhere we can see). For a class, a ``**kwargs`` constructor is followed up its bases (the
    scripted robots pass ``**skill`` on to :class:`~soccer_env.behaviours.skill.ScriptedRobot`)."""
    inits: list[Callable[..., Any]]
    if inspect.isclass(factory):
        inits = [c.__dict__["__init__"] for c in factory.__mro__ if "__init__" in c.__dict__]
        inits = [f for f in inits if f is not object.__init__]
    else:
        inits = [factory]
    names: set[str] = set()
    for init in inits:
        try:
            sig = inspect.signature(init)
        except (TypeError, ValueError):  # a builtin without a signature: cannot tell
            return None
        open_kwargs = False
        for p in sig.parameters.values():
            if p.kind is p.VAR_KEYWORD:
                open_kwargs = True
            elif p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self":
                names.add(p.name)
        if not open_kwargs:
            return names
    return None if inits else names


def check_params(kind: str, factory: Callable[..., Any], params: Mapping[str, Any]) -> None:
    """``ValueError`` with the closest valid name for a parameter ``factory`` does not take."""
    valid = accepted_params(factory)
    if valid is None:
        return
    for key in params:
        if key not in valid:
            raise unknown_name_error(f"{kind} parameter", key, valid)
