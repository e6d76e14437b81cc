"""Hot-path body accessors and a lean space stepper for pymunk (used by the world).

pymunk's properties build a Vec2d and go through a typing mixin on every access; its C bindings
do not. The accessors take a handle (``body._body`` for the bindings, the Body itself for
the public fallback, see :func:`handle`) and return/accept anything with .x/.y or an (x, y) tuple.
On pymunk builds without the cffi bindings, or without the private attributes the stepper reads,
everything falls back to the public API; so does setting the environment variable
``HUMANOID_SOCCER_PUBLIC_API=1`` before import (the test mode that runs the fallbacks, also
honoured by :mod:`planners.mpc.qp_solver`). Same results either way.
"""

from __future__ import annotations

import os
from operator import attrgetter
from typing import Any

import pymunk

__all__ = [
    "FAST",
    "PUBLIC_API_ENV",
    "get_angle",
    "get_pos",
    "get_vel",
    "get_w",
    "handle",
    "set_vel",
    "set_w",
    "space_stepper",
]

PUBLIC_API_ENV = "HUMANOID_SOCCER_PUBLIC_API"
# pymunk.Space attributes the lean stepper reads (pending bookkeeping of Space.step).
_SPACE_PRIVATE = (
    "_bodies_to_check",
    "_add_later",
    "_remove_later",
    "_post_step_callbacks",
    "_removed_shapes",
    "_space",
    "_locked",
)

# The public-API accessors (pymunk's property getters and setters, called on the Body).
get_pos: Any = attrgetter("position")
get_vel: Any = attrgetter("velocity")
get_angle: Any = attrgetter("angle")
get_w: Any = attrgetter("angular_velocity")


def _set_vel(body: pymunk.Body, v: Any) -> None:
    body.velocity = v


def _set_w(body: pymunk.Body, w: float) -> None:
    body.angular_velocity = w


set_vel: Any = _set_vel
set_w: Any = _set_w


def handle(body: pymunk.Body) -> Any:
    """What the accessors take for ``body``."""
    return body


def space_stepper(space: pymunk.Space) -> Any:
    """A function stepping ``space`` by ``dt`` (here: ``space.step``)."""
    return space.step


FAST = False  # whether the C-binding accessors and the lean stepper are in use
if os.environ.get(PUBLIC_API_ENV, "") not in ("1", "true", "yes"):
    try:
        from pymunk._chipmunk_cffi import lib as _cp

        _bindings = (
            _cp.cpBodyGetPosition,
            _cp.cpBodyGetVelocity,
            _cp.cpBodyGetAngle,
            _cp.cpBodyGetAngularVelocity,
            _cp.cpBodySetVelocity,
            _cp.cpBodySetAngularVelocity,
            _cp.cpSpaceStep,
        )
        _probe = pymunk.Body(1.0, 1.0)
        if not hasattr(_probe, "_body"):
            raise AttributeError("pymunk.Body._body")
    except (ImportError, AttributeError):  # other pymunk builds: the public API above
        pass
    else:
        get_pos, get_vel, get_angle, get_w, set_vel, set_w, _c_step = _bindings
        FAST = True

        def handle(body: pymunk.Body) -> Any:
            """What the accessors take for ``body``."""
            return body._body

        def space_stepper(space: pymunk.Space) -> Any:
            """``space.step`` without its Python bookkeeping when there is none to do.

            pymunk's ``Space.step`` checks newly added bodies, locks the space and then runs
            deferred adds/removes and post-step callbacks; the world's collision callbacks
            never defer anything, so after the first step only the C step remains. Whenever
            some bookkeeping is pending this falls back to ``Space.step``; so does a space
            whose private attributes differ from what this reads (another pymunk version)."""
            slow = space.step
            if space.threaded or not all(hasattr(space, a) for a in _SPACE_PRIVATE):
                return slow
            c_step, space_handle = _c_step, space._space

            def step(dt: float) -> None:
                if (
                    space._bodies_to_check
                    or space._add_later
                    or space._remove_later
                    or space._post_step_callbacks
                    or space._removed_shapes
                ):
                    slow(dt)
                    return
                space._locked = True
                try:
                    c_step(space_handle, dt)
                finally:
                    space._locked = False

            return step
