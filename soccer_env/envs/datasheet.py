"""The datasheet of :class:`soccer_env.envs.parallel.SoccerParallelEnv` (Gymnasium's template),
kept apart from the control loop; it is the class's docstring."""

DATASHEET = """## Description

Humanoid soccer on a 14 m x 9 m RoboCup adult-size pitch simulated with pymunk. Robots are
discs (radius 0.3 m, 35 kg) driven by body-frame velocity commands with separate speed and
acceleration limits (the paper's model, section III-A), humans (referees, handlers) are moving
discs, the ball rolls with resistance. Which robots are agents (``"external"``) and which are
scripted is set by the scenario. Blue attacks +x, red attacks -x; agents are named
``blue_0, blue_1, ..., red_0, ...``. Each control step the world is turned into ground truth
(``WorldState``), the perception model turns it into one ``Percept`` per robot, and
observations and ``info`` are built from percepts.

## Action Space

``Box(-1, 1, (4,), float32)`` per agent: ``a[0]`` forward speed (``a < 0`` scales to
``|vx_min|`` = 0.6 m/s, ``a > 0`` to ``vx_max`` = 2.0 m/s), ``a[1] * vy_max`` (0.6 m/s)
sideways, ``a[2] * omega_max`` (2 rad/s) turning, kick when ``a[3] > 0`` (if the ball is
within 0.15 m in front, within 0.8 rad of the heading). Finite values outside [-1, 1] are
clipped; NaN/inf, a wrong shape, or an unknown/missing agent key raise ``ValueError``. Use
``soccer_env.envs.actions.action_to_command`` / ``command_to_action`` to convert.

## Observation Space

``Box(-1, 1, (15 + 6K,), float32)`` (K = 6 by default: 51 entries), built from the percept
(perceived, not true, data); every entry is clipped to [-1, 1]:

| index   | entry                                             | scale                   |
|---------|---------------------------------------------------|-------------------------|
| 0, 1    | own position estimate x, y                        | / 7 m, / 4.5 m          |
| 2, 3    | cos, sin of own heading estimate                  | 1                       |
| 4, 5, 6 | own velocity estimate vx, vy (body frame), omega  | / 2, / 0.6, / 2         |
| 7, 8    | ball (last known) relative position, body frame   | / 7 m (0 if never seen) |
| 9       | ball detected this step                           | 0 / 1                   |
| 10      | time since the ball was last seen                 | / 5 s, capped at 1      |
| 11+6k.. | k-th nearest perceived body: dx, dy (body frame)  | / 7 m                   |
|         | radius                                            | / 1 m                   |
|         | relative velocity dvx, dvy (body frame)           | / 2 m/s                 |
|         | mask (1 = slot holds a body, 0 = empty)           | 0 / 1                   |
| 11+6K   | target relative position dx, dy (body frame)      | / 7 m                   |
| 13+6K   | team (+1 blue, -1 red)                            | 1                       |
| 14+6K   | time remaining                                    | / time limit            |

The target is the last known ball for ``gotoball`` and the opponent goal centre for ``match``.

``info[agent]`` has two modes, chosen with ``info_mode``; the key set never changes within an
env, and both keep the perceived estimate and the ground truth apart:

* ``"vector"`` (default): a flat dict of fixed-shape numbers that every vector env, replay
  buffer and spec inference takes (Gymnasium ``make_vec``, SB3, SuperSuit, TorchRL,
  Tianshou, RLlib): ``est_*`` (pose, velocity, ball, obstacles padded to
  ``info_max_obstacles`` rows with ``est_obstacle_mask``), ``true_*`` (ground truth, one row
  per other body with ``true_obstacle_mask``), ``target``/``target_known``, ``time``,
  ``cost``, ``reward_<term>``, and the episode's metrics so far as ``metrics_*`` on every
  step. No ``None``, no NaN, no strings: a missing value is 0.0 with a boolean flag
  (``est_ball_known``, ``target_known``, ``metrics_reached_ball``, ...). The table is in
  :mod:`soccer_env.envs.info_vector`.
* ``"full"``: the structured, variable-length view a planner reads (the controllers in
  ``agents`` and the evaluation build their env with it): ``"estimate"`` (the percept's own
  arrays, no copy: pose (3,), velocity (3,) world frame, ball (2,) or None if never seen,
  ball_visible, ball_age, obstacles (k, 3) rows (x, y, r), obstacle_velocity (k, 2),
  obstacle_age (k,) s since each was last detected, 0 = seen now), ``"truth"`` (pose,
  velocity, ball, ball_velocity, obstacles (k, 3) of all other active bodies), ``"robot"``
  (radius, team, limits, camera: the perception's full ``fov`` [rad] and ``max_range`` [m]),
  ``"target"`` (2,) or None, ``"time"`` (s), ``"cost"``, ``"rewards"`` (per-term), and at
  the agent's last step ``"episode_metrics"``.

``episode_metrics`` (also ``env.episode_metrics(agent)`` at any time, e.g. after a wrapper
truncated the episode): ``collisions``, ``collisions_by_type``, ``time_to_ball`` (s until
the true gap is within ``reach_distance``, None if never), ``time_to_first_sight`` (s until
the robot's own percept first shows the ball visible, checked at reset and after every step;
None if never; 0 with ground truth), ``time_to_ball_lower_bound`` (s: the start gap minus
``reach_distance``, at least 0, over ``vx_max``), ``success``, ``path_length``,
``min_clearance``, ``goals``, ``goals_conceded`` (see :mod:`soccer_env.tasks.metrics`). Perception
option ``ball_known=True`` (e.g. ``{"preset": "default", "ball_known": True}``) gives every
robot the ball every step, visible at its true position plus ``detection_noise``, as a
shared team ball model would: navigation without search.

``state()`` is a global ground-truth vector in ``state_space`` (``Box((6 n_robots + 4 n_humans
+ 4,))``: robot poses and velocities, human positions and velocities, ball position and
velocity), for centralised critics.

## Rewards

``gotoball``: ``progress`` = ``progress_weight`` x reduction of the true robot-to-ball gap (m);
``collision`` = -``collision_penalty`` per new collision; ``time`` = -``time_penalty`` per step;
``success`` = +``success_bonus`` on reaching the ball. ``match``: ``goal`` = +-``goal_reward``
for a goal scored / conceded by the agent's team; ``ball_progress`` = ``ball_progress_weight`` x
the ball's progress toward the opponent goal (m); plus ``collision`` and ``time`` as above.
A restart (ball to the centre after a goal, or dropped back in) is no progress: on that step
only the ball's motion up to the restart counts. The reward is the sum; the terms are in
``info[agent]["rewards"]``.

## Starting State

Drawn from the scenario with the env's seed: fixed poses as given, spawn regions sampled
uniformly without overlaps. Default scenario: ``gotoball_default`` or ``match_default``. A
scenario may declare its task (``match_default`` is a match): it is built unless the caller
names a task kind.

## Episode End

Termination: ``gotoball`` - the agent's robot edge is within ``reach_distance`` (0.15 m) of the
ball edge (that agent only); ``match`` - a goal (all agents, if ``end_on_goal``). Truncation:
the time limit: ``max_cycles`` control steps if given, else a ``time_limit`` the caller gave
in ``task``, else the scenario's, else 30 s (:mod:`soccer_env.envs.env_args`). A ball fully over a
touch or goal line outside the goal mouth (in ``gotoball`` also inside it) is dropped back in
0.3 m inside the nearest point, or ends the episode (terminated, all agents) if
``task.ball_out="end"``.

## Arguments

| argument     | default  | meaning                                                       |
|--------------|----------|---------------------------------------------------------------|
| render_mode  | None     | "human" (window) or "rgb_array" (uint8 H x W x 3, no window)  |
| config       | None     | an ``EnvConfig`` or dict; the keywords below override it       |
| task         | gotoball | "gotoball" / "match", or a ``TaskConfig`` / dict               |
| scenario     | None     | a scenario name, ``Scenario`` or dict (None: task default)    |
| perception   | None     | passed to ``make_perception`` (None: ground truth)            |
| field, robot, physics | defaults | ``FieldConfig`` etc. or dicts of overrides         |
| n_obs_bodies | 6        | K, bodies in the observation vector                           |
| info_mode    | "vector" | "vector" (fixed-shape numbers) or "full" (structured, above) |
| info_max_obstacles | N - 1 + 4 | rows of ``est_obstacles`` in vector info              |
| max_cycles   | None     | episode length in control steps (overrides time limits)       |

## Version History

* v0: initial version.
* v0 (issue 15): ``info_mode`` (default ``"vector"``: fixed-shape info; the structured info
  is ``"full"``), ``max_cycles``, ``state_space``, ``episode_metrics()``, the scenario's task.
"""
