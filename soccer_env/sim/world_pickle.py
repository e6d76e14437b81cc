"""Pickling support for :class:`soccer_env.sim.world.World`.

pymunk spaces hold C objects and bound collision callbacks, so a world pickles as its plain
attributes plus a snapshot of every body's state; unpickling rebuilds the space with
``World._build`` and puts the bodies back (collision callbacks are bound methods, never lambdas).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from soccer_env.sim.world import World

# Attributes rebuilt by World._build (pymunk objects and handles into them): never pickled.
_REBUILT = (
    "contacts",
    "space",
    "walls",
    "robot_bodies",
    "control_bodies",
    "_shape_robot",
    "human_bodies",
    "human_shapes",
    "ball_body",
    "ball_shape",
    "_shape_human",
    "_robot_handles",
    "_control_handles",
    "_human_handles",
    "_ball_handle",
    "_space_step",
)
# Attributes World._build resets that carry episode state: restored after the rebuild.
_KEPT = ("v_body", "command", "last_kick", "time", "human_active", "_angles")


def world_getstate(world: World) -> dict[str, Any]:
    """``World.__getstate__``: the plain attributes plus a ``_snapshot`` of the bodies."""
    d = world.__dict__.copy()
    snap = {
        "robots": [
            (tuple(b.position), b.angle, tuple(b.velocity), b.angular_velocity)
            for b in world.robot_bodies
        ],
        "humans": [(tuple(b.position), tuple(b.velocity)) for b in world.human_bodies],
        "ball": (tuple(world.ball_body.position), tuple(world.ball_body.velocity)),
        "contacts": world.contacts.snapshot(),
    }
    for key in _REBUILT:
        d.pop(key, None)
    d["_snapshot"] = snap
    return d


def world_setstate(world: World, d: dict[str, Any]) -> None:
    """``World.__setstate__``: rebuild the space, then restore the bodies and episode state."""
    snap = d.pop("_snapshot")
    keep = {k: d[k] for k in _KEPT}
    world.__dict__.update(d)
    world._build()
    for body, (pos, ang, vel, w) in zip(world.robot_bodies, snap["robots"], strict=True):
        body.position, body.angle, body.velocity, body.angular_velocity = pos, ang, vel, w
    for body, (pos, vel) in zip(world.human_bodies, snap["humans"], strict=True):
        body.position, body.velocity = pos, vel
    world.ball_body.position, world.ball_body.velocity = snap["ball"]
    for j, act in enumerate(keep.pop("human_active")):
        world.set_human_active(j, bool(act))
    world.__dict__.update(keep)
    world.contacts.restore(snap["contacts"], world.time)
