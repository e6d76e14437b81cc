"""The pymunk fast path against its public-API fallback: same physics, bit for bit."""

from __future__ import annotations

import os
import subprocess
import sys

import pymunk

from soccer_env.sim import pymunk_fastpath

# A world with robot-robot, robot-human and ball contacts, stepped through the accessors and the
# stepper of soccer_env.sim.pymunk_fastpath; prints the mode and a digest of every body's state.
_SCRIPT = """
import hashlib
import numpy as np
from soccer_env.sim import pymunk_fastpath
from soccer_env.config import FieldConfig, PhysicsConfig, RobotConfig
from soccer_env.sim.world import World

names = ("blue_0", "blue_1", "red_0")
w = World(FieldConfig(), RobotConfig(), PhysicsConfig(), names, ("blue", "blue", "red"),
          np.full(2, 0.3))
w.reset(np.array([(-1.0, 0.0, 0.0), (1.0, 0.1, np.pi), (0.0, 1.5, -1.5)]),
        np.array([(0.0, -0.8), (2.0, 2.0)]), np.array([0.0, 0.4]))
h = hashlib.sha256()
for t in range(300):
    w.command_robots(np.array([(0.8, 0.0, 0.3), (0.8, 0.1, -0.2), (0.5, 0.0, 0.0)]))
    w.step()
    for body in w.space.bodies:
        h.update(np.array([*body.position, body.angle, *body.velocity]).tobytes())
print(pymunk_fastpath.FAST, h.hexdigest())
"""


def _run(public: bool) -> tuple[str, str]:
    env = {k: v for k, v in os.environ.items() if k != pymunk_fastpath.PUBLIC_API_ENV}
    if public:
        env[pymunk_fastpath.PUBLIC_API_ENV] = "1"
    out = subprocess.run(
        [sys.executable, "-c", _SCRIPT], env=env, capture_output=True, text=True, check=True
    )
    fast, digest = out.stdout.split()
    return fast, digest


def test_public_api_fallback_gives_the_same_physics():
    fast = _run(public=False)
    public = _run(public=True)
    assert fast[0] == "True" and public[0] == "False"  # both paths really ran
    assert fast[1] == public[1]


def test_stepper_falls_back_when_a_private_attribute_is_missing():
    """Another pymunk version may lack one of the attributes the lean stepper reads (here
    ``_removed_shapes``, which the step reads but the guard once did not check): then the
    stepper is pymunk's own ``Space.step``."""
    space = pymunk.Space()
    assert pymunk_fastpath.space_stepper(space) != space.step or not pymunk_fastpath.FAST
    del space._removed_shapes
    assert pymunk_fastpath.space_stepper(space) == space.step
