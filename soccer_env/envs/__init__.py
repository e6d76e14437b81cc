"""The env glue: the RL APIs around the simulation, perception and task.

:mod:`~soccer_env.envs.parallel` (the PettingZoo ParallelEnv, the control loop; the AEC and
the Gymnasium envs wrap it), :mod:`~soccer_env.envs.gym_envs` (single-agent GoToBall / Match),
:mod:`~soccer_env.envs.family_env` (a new generalisation-family scene every episode),
:mod:`~soccer_env.envs.actions` (normalised actions <-> SI commands),
:mod:`~soccer_env.envs.commands` (the scripted actors' commands),
:mod:`~soccer_env.envs.observation` (the float32 observation vector),
:mod:`~soccer_env.envs.info_vector` / :mod:`~soccer_env.envs.info_full` (the two ``info``
modes), :mod:`~soccer_env.envs.safety_cost`, :mod:`~soccer_env.envs.env_args` (the env's own
keyword arguments) and :mod:`~soccer_env.envs.datasheet`. The public entry points are
``soccer_env.parallel_env`` / ``soccer_env.env`` (:mod:`soccer_env.soccer_v0`) and the
registered Gymnasium ids.
"""
