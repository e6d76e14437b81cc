"""The simulation: ground truth of one episode's bodies in pymunk.

:mod:`~soccer_env.sim.world` (the :class:`World`: commands, kicks, ball rules, snapshots),
:mod:`~soccer_env.sim.bodies` (walls, robots, humans, ball as pymunk objects),
:mod:`~soccer_env.sim.robot` (the motion model and its limits, plain numpy),
:mod:`~soccer_env.sim.collisions` (contact counting), :mod:`~soccer_env.sim.pymunk_fastpath`
(the one seam between pymunk's C bindings and its public API) and
:mod:`~soccer_env.sim.world_pickle`. Nothing here knows of tasks, perception or Gymnasium.
"""

from soccer_env.sim.world import World

__all__ = ["World"]
