"""Hot-path body accessors and a lean space stepper for pymunk (used by :mod:`soccer_env.world`).

pymunk's properties build a Vec2d and go through a typing mixin on every access; its C bindings
are ~3x cheaper. The accessors take a handle (``body._body`` for the bindings, the Body itself for
the public fallback, see :func:`handle`) and return/accept anything with .x/.y or an (x, y) tuple.
On pymunk builds without the cffi bindings everything falls back to the public API.
"""

from __future__ import annotations

from typing import Any

import pymunk

__all__ = [
    "get_angle",
    "get_pos",
    "get_vel",
    "get_w",
    "handle",
    "set_vel",
    "set_w",
    "space_stepper",
]

try:
    from pymunk._chipmunk_cffi import lib as _cp

    get_pos, get_vel = _cp.cpBodyGetPosition, _cp.cpBodyGetVelocity
    get_angle, get_w = _cp.cpBodyGetAngle, _cp.cpBodyGetAngularVelocity
    set_vel, set_w = _cp.cpBodySetVelocity, _cp.cpBodySetAngularVelocity

    def handle(body: pymunk.Body) -> Any:
        """What the accessors take for ``body``."""
        return body._body

    def space_stepper(space: pymunk.Space) -> Any:
        """``space.step`` without its Python bookkeeping when there is none to do.

        pymunk's ``Space.step`` checks newly added bodies, locks the space and then runs
        deferred adds/removes and post-step callbacks; the world's collision callbacks never
        defer anything, so after the first step only the C step remains. Whenever some
        bookkeeping is pending this falls back to ``Space.step``."""
        c_step, space_handle = _cp.cpSpaceStep, space._space
        slow = space.step
        if space.threaded or not all(
            hasattr(space, a)
            for a in ("_bodies_to_check", "_add_later", "_remove_later", "_post_step_callbacks")
        ):
            return slow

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

except (ImportError, AttributeError):  # pragma: no cover - other pymunk builds
    get_pos, get_vel = pymunk.Body.position.fget, pymunk.Body.velocity.fget
    get_angle, get_w = pymunk.Body.angle.fget, pymunk.Body.angular_velocity.fget
    set_vel, set_w = pymunk.Body.velocity.fset, pymunk.Body.angular_velocity.fset

    def handle(body: pymunk.Body) -> Any:
        """What the accessors take for ``body``."""
        return body

    def space_stepper(space: pymunk.Space) -> Any:
        return space.step
