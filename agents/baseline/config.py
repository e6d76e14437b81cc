"""Configuration of the DAVG + trajectory + cf-MPC baseline controller."""

from __future__ import annotations

from dataclasses import dataclass, field

from agents.baseline.config_checks import MPC_KINDS, REPLAN_POLICIES, SEARCH_KINDS, check_config
from agents.baseline.search import SEARCH_POINTS
from planners.davg import DAVGConfig
from planners.mpc import MPCConfig
from planners.trajectory import TrajectoryConfig

__all__ = ["MPC_KINDS", "OLD_BASELINE", "REPLAN_POLICIES", "SEARCH_KINDS", "BaselineConfig"]


@dataclass(frozen=True)
class BaselineConfig:
    """Settings of :class:`agents.baseline.DAVGMPCController`.

    The planner/tracker defaults are the paper's where it gives them (MPC N = 10, dt = 0.25 s;
    DAVG N_arc = 10, Table I); the margins and the replanning policy are ours.

    :ivar mpc_kind: ``"linear"`` (LMPC, section III-C) or ``"nonlinear"`` (NMPC, III-B).
    :ivar margin: added to ``body radius + robot radius`` for the MPC keep-out circles [m], >= 0.
        The default 0.10 is the old blanket margin. What the default perception gets wrong
        about a body's place relative to the robot, per axis (1 sigma, range rho in m):
        detection noise 0.03 + 0.02 rho; the heading estimate's sway (0.04 rad amplitude, 0.028
        rad RMS) turns the whole view, moving a body sideways by 0.028 rho; the position
        estimate's lateral sway (0.03 m amplitude, 0.021 m RMS) and white noise (0.01 m) move
        the robot against a body it no longer sees, 0.023 m together. (A 1-step latency shifts
        the robot and a body seen in the same tick alike; its 0.1 m at 2 m/s is along the
        motion, not across a gap.) sigma(rho) = sqrt((0.03 + 0.02 rho)^2 + (0.028 rho)^2 +
        0.023^2) is 0.038 m at 0, 0.062 at 1 m, 0.093 at 2 m: about 0.038 + 0.03 rho.
        ``margin`` + ``margin_per_m * rho`` = 1.5 sigma (one-sided 7 % per independent tick;
        the robot's motion averages several ticks of white detection noise) gives 0.055 +
        0.045 rho: a body beside the robot at a gap (rho ~0.7 m, last seen at that range as
        it left the 90 degree view) gets ~0.09 m, one 3 m ahead 0.19 m.
    :ivar margin_per_m: added to ``margin`` per metre of range to the body's centre [m/m],
        >= 0 (0: the old blanket margin; 0.045 with ``margin`` 0.055: see ``margin``).
    :ivar plan_inflation: extra radius DAVG plans around on top of the keep-out circle [m], >= 0:
        keeps the reference off the MPC constraint boundary so the slack stays unused when
        tracking is good.
    :ivar obstacle_range: perceived bodies farther than this are ignored [m], > 0.
    :ivar replan: ``"every_tick"`` (the paper: DAVG each control tick) or ``"on_invalidation"``
        (keep the path while the goal, the obstacles and the robot stay consistent with it).
    :ivar goal_tolerance: on_invalidation: replan when the goal moved more than this [m], > 0.
    :ivar deviation_tolerance: on_invalidation: replan when the robot is this far off the
        path [m], > 0.
    :ivar max_path_age: on_invalidation: replan at least this often [s], > 0.
    :ivar search: how to look for a ball not in view: ``"active"`` (the next view that brings
        the most not-yet-seen area into view per second, from a map of the area seen so far,
        :mod:`agents.baseline.active_search`; also when the last-known ball was looked at and is
        not there) or ``"pattern"`` (the fixed ``search_points``, only while the ball was never
        seen; the old behaviour, kept for comparison). Both walk with the same pipeline, so the
        search avoids obstacles too.
    :ivar search_points: pattern: visited in turn with a full turn on the spot at each
        (:mod:`agents.baseline.search`) [m].
    :ivar search_omega: pattern: turn rate on the spot at a search point [rad/s], > 0.
    :ivar search_cell: active: side of the seen map's cells [m], > 0 (0.5: 504 cells on the
        14 x 9 m pitch, ~15 us per update; the ball is 0.22 m wide).
    :ivar search_looks: active: ticks a cell (or the last-known ball) must be in view to count
        as looked at, >= 1 (3: a visible ball is missed with p 0.1 per tick, 3 misses 0.001).
    :ivar search_edge: active: the view counted as looked at is the camera's less this angle on
        each side [rad], >= 0 (heading sway ~0.04 rad plus part of a cell's width).
    :ivar search_range_margin: active: ... and its range less this [m], >= 0 (the half diagonal
        of a 0.5 m cell is 0.35 m).
    :ivar search_spacing: active: lattice spacing of the candidate view positions [m], > 0.
    :ivar search_headings: active: candidate headings per view position, >= 1.
    :ivar search_overhead: active: time added to every candidate's cost [s], > 0 (starting and
        stopping; keeps a tiny turn from scoring infinitely).
    :ivar search_hysteresis: active: keep the current view unless another scores this share
        better, >= 0.
    :ivar search_period: active: re-choose the view at least this often [s], > 0 (the map
        grows as the robot walks).
    :ivar search_occlusion: active: score a view pose by the unseen cells the known bodies do
        not hide from it (off: the whole wedge, bodies ignored).
    :ivar search_walk: active: a view pose's gain also counts what the camera sweeps on the
        walk there (facing the walk, at its middle and end); off: the view pose's wedge only.
    :ivar search_turn_rate: active: turn rate on the spot while scanning [rad/s], > 0; ``None``:
        the robot's ``omega_max``.
    :ivar memory: how long bodies that left the camera's view stay obstacles [s], >= 0 (0: off);
        see :class:`agents.baseline.obstacles.ObstacleMemory`.
    :ivar memory_moving: how long bodies seen moving stay obstacles once out of view [s],
        >= 0 (at most ``memory``).
    :ivar memory_predict: remembered bodies move on at their last perceived velocity
        (constant velocity), so an opponent running beside the robot, out of the camera's
        view, stays where it is rather than where it was.
    :ivar memory_stale: a body the perception still reports from its own memory (``obstacle_age``
        > 0, velocity 0) is remembered from when it was last seen and keeps the speed and
        memory length of the sighting it continues; off: each such report counts as a fresh
        sighting of a standing body, so a body that walked out of view stays a phantom at its
        old place for ``memory`` (3 s) after the perception drops it. Off: neutral on the
        opponent selection set (+0.03 collisions per episode, first 117 train episodes).
    :ivar camera_fov: the camera's full field of view, for the memory [rad], in (0, 2 pi];
        ``None``: the env's, from ``info["robot"]["camera"]`` (90 degrees if the info has none).
        The memory forgets a body whose place is in view within ``min(obstacle_range, camera
        max_range)`` but undetected.
    :ivar kick: request a kick when at the ball.
    :ivar trajectory: the reference timing (:mod:`planners.trajectory`): by default the speed
        profile, whose ``max_speed``, ``max_accel`` and ``lateral_speed`` are capped at the
        robot's ``vx_max``, ``ax_max`` and ``vy_max``; ``speed_profile=False`` gives the paper's
        constant ``nominal_speed`` (1.2 m/s) with turns on the spot. The defaults (active search
        with occlusion, the profile, the contested-ball cap) were chosen on the validation
        split (8 families x 10 instances) and the library (6 scenes x 10 episodes): success
        0.84 -> 0.96 and 1.00 -> 1.00, collisions 0.49 -> 0.28 and 0.18 -> 0.25 per episode
        (inside the old library CI [0.08, 0.33]), median time to the ball 10.4 -> 6.0 s and
        10.4 -> 8.6 s. The old baseline (docs/results.md before issue 12) is
        ``search="pattern"``, ``search_occlusion=False``,
        ``trajectory=TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5)``,
        ``contest_distance=0`` (:data:`OLD_BASELINE`). The second pass (the rolled-on ball,
        the free-side goal, the guarded search turn, route hysteresis, ``contest_speed`` 1.0)
        is measured in docs/baseline.md. Its ``turn_rate`` is 2.0 rad/s, the default robot's
        ``omega_max`` (capped at the env's; 1.5 before issue 12's third pass): a slower
        turn on the spot is time standing with the body facing away from where it is going,
        and on the opponent selection set 2.0 against 1.5 gave fewer collisions (-0.07 / -0.03
        per episode), higher success and an earlier ball per episode (paired mean -0.5 / -0.2
        s) on train / validation (docs/baseline.md).
    :ivar near_speed: speed profile: the reference's cap at a waypoint on a keep-out boundary
        [m/s], > 0 (1.2: the old constant speed, with which the library's collisions were
        measured); the cap rises linearly to none at ``near_distance``.
    :ivar near_distance: speed profile: clearance from the keep-out circles beyond which a
        waypoint is not capped [m], > 0.
    :ivar moving_lookahead: speed profile: a body's clearance counts ``speed * moving_lookahead``
        less [s], >= 0 (its perceived speed, world frame; a remembered body keeps its last): a
        body walking toward the path closes ``near_distance`` in this time, so the cap starts
        that much earlier (0: moving bodies are capped like standing ones).
    :ivar contest_distance: speed profile: when the goal is the ball and a keep-out circle
        comes within this of it, the last ``contest_distance`` of the path to it is walked at
        ``contest_speed`` at most [m], >= 0 (0: off). Opponents at the ball move with it and
        into the robot's way; arriving slower leaves the MPC time to keep out of them.
    :ivar contest_speed: speed profile: the cap of that last stretch [m/s], > 0. 1.0 (0.6
        before the free-side goal): with the goal on the ball's free side the stretch no
        longer ends inside a keep-out circle, and on validation 1.0 against 0.6 gave
        contested_ball success 1.0 / 0.9, collisions 0.4 / 0.5 per episode and a median
        4.7 / 5.2 s to the ball (the opponents at the ball took it away from a slower robot).
    :ivar ball_predict: a ball seen rolling that leaves the view is looked for where it has
        rolled to (its velocity fitted to the last sightings, slowed by the pitch's rolling
        resistance; :mod:`agents.baseline.ball_track`) until that place has been looked at,
        instead of where it was last seen. A ball kicked past the robot is otherwise searched
        for from nothing (on ``opponent_crossing`` the search turned the long way round).
    :ivar ball_window: ball_predict: sightings this recent give the velocity [s], > 0 (0.5:
        ~10 sightings at 20 Hz; a line fit over them has a speed error ~0.15 m/s at 2 m).
    :ivar ball_min_speed: ball_predict: a fitted ball speed below this is taken as standing
        [m/s], >= 0 (0.6: four times that error; a kicked ball rolls at 1-4 m/s).
    :ivar free_side: when a keep-out circle covers the ball, walk to the nearest point of its
        free side (:mod:`agents.baseline.free_side`): within reach of the ball and outside the
        planner's polygons, or, when the whole reach disc is covered, the point nearest the
        ball outside them (wait at the cluster's edge instead of pushing in).
    :ivar free_side_gap: free_side: the reach disc's radius is robot radius + ball radius +
        this [m], >= 0 (0.05: the env counts the ball reached at an edge gap of 0.15 m; the
        other 0.10 m is ~2.5 sigma of the ball estimate's error at 0.5 m range).
    :ivar free_side_wait: free_side: when moving bodies cover the whole reach disc, wait at the
        nearest free point outside it (off: walk to the ball as without ``free_side``).
    :ivar spin_guard: a search turn on the spot with a keep-out boundary nearer than this is
        tracked by the cf-MPC (stand, heading ramping) so its constraints keep bodies off the
        turning robot [m], >= 0 (0: always the plain turn, as before). 1.0: a body walking at
        1.5 m/s closes it in ~0.7 s, under three of the MPC's 0.25 s steps; farther ones leave
        its constraints slack over the first steps, and the plain turn skips the QP.
    :ivar switch_cost: hysteresis between routes: a fresh DAVG plan that takes another route
        (homotopy class) than the current path replaces it only when it is cheaper by more
        than this [m of DAVG cost] and the current one still clears the keep-out circles
        less ``margin`` (the bodies themselves stay out;
        :func:`agents.baseline.replan.held_path`), >= 0 (0: the paper's plain every-tick
        optimum). 0.3: a body 2 m ahead is placed with ~0.09 m error per axis, which moves the
        two routes' costs apart by up to ~2 x 0.09 m from tick to tick; 0.3 m is about 1.7
        sigma of that difference and costs at most 0.15 s at 2 m/s.
    :ivar predict_horizon: a body seen moving (faster than the memory's ``predict_speed``,
        0.5 m/s) gets a second keep-out circle where it will be after this long at its
        perceived velocity [s], >= 0 (0: off). Both DAVG and the cf-MPC keep out of it, so the
        robot does not walk into where a person or an opponent is going.
    :ivar speed_margin: a body seen moving faster than 0.3 m/s (the memory's ``moving_speed``;
        a standing body reads ~0.2 m/s from the velocity noise) gets its keep-out radius grown
        by ``speed_margin * speed`` [s], >= 0 (0: off): the cf-MPC keeps static circles over its
        horizon, so a body walking at the robot closes ``speed * t`` of the margin before the
        next ticks' circles catch up. Off: 0.25 s gave +0.14 / +0.07 collisions per episode on
        the 350-episode opponent selection set (train / validation, docs/baseline.md).
    :ivar walls: half extents ``(x, y)`` of the walled area [m], or None (walls unknown to the
        controller). The env counts a wall contact as a collision; each wall nearer than
        ``wall_range`` is one more cf-MPC keep-out row (a circle so large that its tangent plane
        is the wall moved in by robot radius + ``wall_margin``); DAVG plans without them. The
        default pitch, 14 x 9 m with a 1 m run-off, gives (8.0, 5.5); the info does not publish
        the pitch.
    :ivar wall_margin: the robot's centre keeps ``robot radius + wall_margin`` from a wall [m],
        >= 0 (0.15: the pose estimate, which places the wall, is off by 0.08-0.10 m for seconds
        at a time under the default perception; a ball at the wall stays within reach).
    :ivar wall_range: walls farther than this are left out of the cf-MPC [m], > 0 (1.0: the
        MPC's 4 slots go to the nearest rows; the reference near a wall is slow). ``walls``
        off: with ``inside_push`` 0.05 it gave +0.05 collisions per episode (first 108 train
        episodes of the opponent selection set; most wall contacts are the robot pressed between
        an opponent and the wall).
    :ivar inside_push: a keep-out circle the robot is already inside is, for the cf-MPC only,
        cut to the robot's distance + this [m], >= 0 (0: off, the full radius): an exit the
        horizon can meet, so its row binds instead of being absorbed by the slack while the robot
        stays beside the body (DAVG still plans out through the nearest vertex). Off: see
        ``wall_range``.
    :ivar moving_circles: the cf-MPC's keep-out circle of a body with a known velocity (the
        memory's, 0 unless seen faster than 0.5 m/s) moves at that velocity over the horizon,
        step k's centre at ``p + v min(k dt, moving_circles)`` [s], >= 0 (0: off, the paper's
        fixed circles; ``MPCConfig.velocity_horizon``): a body closing at 0.5-1.8 m/s is
        otherwise inside the margin before the next ticks' circles catch up. DAVG still plans
        around the current circles. Off: 1.0 s and 2.5 s gave -0.01 / +0.01 collisions per
        episode and +0.3 s to the ball on the 200 train episodes of the opponent selection set
        (docs/baseline.md).
    :ivar bump_retreat: after a contact the robot feels (``info["rewards"]["collision"]``, see
        :mod:`agents.baseline.bump`) its goal is a point ``bump_distance`` away from the body it
        touched for this long [s], >= 0 (0: off, walk on as before). 0.25 s: the env counts a
        new contact with the same body once the pair has been apart that long
        (``COLLISION_DEBOUNCE``), so a robot bouncing back into a body is counted again.
        Off: 0.25 s gave +0.03 [-0.09, +0.15] collisions per episode on the 200 train
        episodes of the opponent selection set, and every variant (``bump_sideways``,
        ``bump_margin``, 0.25-1.0 s) more (docs/baseline.md, fourth pass): backing off gives
        up progress to the ball and lengthens the time beside the bodies that keep coming.
    :ivar bump_distance: how far the back-off goal is from the robot's place at the contact
        [m], > 0 (0.5: a touching pair of 0.3 m radii is 0.6 m apart, so 0.5 m more puts the
        robot just outside the 0.7 m keep-out circle, ~0.4 s of walking).
    :ivar bump_sideways: the back-off from a body seen moving (faster than 0.3 m/s) goes out
        of its way, mostly across its velocity, rather than straight away from it, where a body
        walking on follows the robot. Off: with ``bump_retreat`` 0.5 it gave +0.17
        [+0.05, +0.30] collisions per episode (train).
    :ivar bump_margin: > 0: instead of the back-off goal, for ``bump_retreat`` after a contact
        the keep-out circles whose boundary is within 0.3 m of the robot grow by this [m], >= 0
        (0: the back-off goal). DAVG then plans out of them and the cf-MPC's rows push the robot
        off the body while it keeps its goal. 0.1-0.2: one to two of ``margin``. Off: 0.1 m for
        0.25 s gave +0.03 [-0.07, +0.15] (train) and +0.11 [+0.03, +0.21] (validation)
        collisions per episode, 0.2 m for 1.0 s +0.18 [+0.02, +0.37] (train).
    :ivar mpc: the tracker's settings; ``None``: defaults with ``max_obstacles`` 4 (LMPC) or 8
        (NMPC) nearest keep-out circles as the MPC's collision constraints.
    """

    mpc_kind: str = "linear"
    margin: float = 0.10  # m
    margin_per_m: float = 0.0  # m/m
    plan_inflation: float = 0.05  # m
    obstacle_range: float = 6.0  # m
    replan: str = "every_tick"
    goal_tolerance: float = 0.15  # m
    deviation_tolerance: float = 0.25  # m
    max_path_age: float = 0.5  # s
    search: str = "active"
    search_points: tuple[tuple[float, float], ...] = SEARCH_POINTS  # m
    search_omega: float = 1.5  # rad/s
    search_cell: float = 0.5  # m
    search_looks: int = 3  # ticks
    search_edge: float = 0.1  # rad
    search_range_margin: float = 0.5  # m
    search_spacing: float = 1.5  # m
    search_headings: int = 8
    search_overhead: float = 0.5  # s
    search_hysteresis: float = 0.25
    search_period: float = 0.5  # s
    search_occlusion: bool = True
    search_walk: bool = False
    search_turn_rate: float | None = None  # rad/s; None: info["robot"]["limits"]["omega_max"]
    memory: float = 3.0  # s
    memory_moving: float = 0.5  # s
    memory_predict: bool = False
    memory_stale: bool = False
    camera_fov: float | None = None  # rad; None: info["robot"]["camera"]["fov"]
    kick: bool = False
    davg: DAVGConfig = field(default_factory=lambda: DAVGConfig(n_sides=10, turn_weight=0.5))
    trajectory: TrajectoryConfig = field(
        default_factory=lambda: TrajectoryConfig(
            nominal_speed=1.2, turn_rate=2.0, speed_profile=True
        )
    )
    near_speed: float = 1.2  # m/s
    near_distance: float = 0.5  # m
    moving_lookahead: float = 0.0  # s
    contest_distance: float = 1.0  # m
    contest_speed: float = 1.0  # m/s
    ball_predict: bool = True
    ball_window: float = 0.5  # s
    ball_min_speed: float = 0.6  # m/s
    free_side: bool = True
    free_side_gap: float = 0.05  # m
    free_side_wait: bool = True
    spin_guard: float = 1.0  # m
    switch_cost: float = 0.3  # m
    predict_horizon: float = 0.0  # s
    speed_margin: float = 0.0  # s
    walls: tuple[float, float] | None = None  # m, half extents
    wall_margin: float = 0.15  # m
    wall_range: float = 1.0  # m
    inside_push: float = 0.0  # m
    moving_circles: float = 0.0  # s
    bump_retreat: float = 0.0  # s
    bump_distance: float = 0.5  # m
    bump_sideways: bool = False
    bump_margin: float = 0.0  # m
    # None: MPCConfig(max_obstacles=4) for the LMPC, 8 for the NMPC. The LMPC's 4 nearest
    # keep-out circles are its collision constraints (DAVG plans around all of them): on the
    # 840-episode report its records were identical to 8 slots, and with 8 perceived bodies its
    # QP takes 0.28 instead of 0.32 ms. The NMPC with 4 slots collided 2 more times in 20
    # paper_fig10 episodes, so it keeps 8.
    mpc: MPCConfig | None = None

    def __post_init__(self) -> None:
        check_config(self)

    @property
    def mpc_config(self) -> MPCConfig:
        """``mpc``, or the default for ``mpc_kind`` when it is None (resolved on use, so
        ``dataclasses.replace(cfg, mpc_kind=...)`` picks the right default)."""
        if self.mpc is not None:
            return self.mpc
        return MPCConfig(max_obstacles=4 if self.mpc_kind == "linear" else 8)


#: The settings of the baseline before issue 12 (docs/results.md up to then): the fixed search
#: pattern and the paper's constant 1.2 m/s reference. ``BaselineConfig(**OLD_BASELINE)``.
OLD_BASELINE = {
    "search": "pattern",
    "search_occlusion": False,
    "trajectory": TrajectoryConfig(nominal_speed=1.2, turn_rate=1.5),
    "contest_distance": 0.0,
    "ball_predict": False,
    "free_side": False,
    "spin_guard": 0.0,
    "switch_cost": 0.0,
    "predict_horizon": 0.0,
}
