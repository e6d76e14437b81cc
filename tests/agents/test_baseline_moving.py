"""Moving keep-out circles in the cf-MPC (``velocities`` of ``solve``,
``MPCConfig.velocity_horizon``, ``BaselineConfig.moving_circles``): a body walking across the
robot's path is kept out of with them and walked into without."""

from __future__ import annotations

import numpy as np
import pytest

from agents.baseline import BaselineConfig, DAVGMPCController
from agents.baseline.mpc_rows import row_velocities
from planners.models import step
from planners.mpc import LinearMPC, MPCConfig, NonlinearMPC

DT_MPC, N = 0.25, 10
R_KEEP = 0.7  # keep-out radius [m]: body 0.3 + robot 0.3 + margin 0.1
TOUCH = 0.6  # body + robot radius [m]: closer is a contact


def _straight_reference(x: np.ndarray, speed: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """A reference along +x at ``speed`` from the robot's x, on the line y = 0."""
    t = DT_MPC * np.arange(N + 1)
    xr = np.stack([x[0] + speed * t, np.zeros(N + 1), np.zeros(N + 1)], axis=1)
    return xr, np.tile([speed, 0.0, 0.0], (N, 1))


def _closed_loop(cls: type, moving: bool, horizon: float | None = None) -> float:
    """The robot tracks the straight reference at 20 Hz while a body walks across its path at
    1.2 m/s (it reaches y = 0 at x = 2 m after 1.25 s, when the robot would be there); returns
    the least true centre distance [m]."""
    mpc = cls(MPCConfig(velocity_horizon=horizon))
    x = np.zeros(3)
    body, vel = np.array([2.0, -1.5]), np.array([0.0, 1.2])
    least = np.inf
    for _ in range(80):  # 4 s
        xr, ur = _straight_reference(x)
        obs = np.array([[body[0], body[1], R_KEEP]])
        sol = mpc.solve(x, xr, ur, obs, vel[None] if moving else None)
        assert sol.ok
        x = step(x, sol.u[0], 0.05)
        body = body + 0.05 * vel
        least = min(least, float(np.hypot(*(x[:2] - body))))
    return least


@pytest.mark.parametrize("cls", [LinearMPC, NonlinearMPC])
def test_a_body_walking_across_the_path_is_kept_out_of_with_moving_circles(cls):
    fixed = _closed_loop(cls, moving=False)
    moving = _closed_loop(cls, moving=True)
    # Fixed circles: each tick's circle is behind the walking body (LMPC 0.06 m, NMPC 0.56 m).
    assert fixed < TOUCH
    # Moving circles: the robot slows and lets it pass (0.60-0.61 m: the rows hold at the
    # 0.25 s samples, between which the body walks 0.3 m, so part of the 0.1 m margin goes).
    assert moving > TOUCH
    # A prediction of 1 s is enough here too.
    assert _closed_loop(cls, moving=True, horizon=1.0) > TOUCH


def test_moving_centres_are_constant_velocity_then_stand():
    mpc = LinearMPC(MPCConfig(velocity_horizon=0.5))
    x = np.zeros(3)
    xr, ur = _straight_reference(x, 0.0)
    obs = np.array([[3.0, 0.0, 0.7], [0.0, 3.0, 0.7]])
    mpc.solve(x, xr, ur, obs, np.array([[-1.0, 0.0], [0.0, 0.0]]))
    centres = mpc._slot_centres
    assert centres is not None
    # Step k is at k dt = 0.25 k s; the centre moves until 0.5 s, then stands.
    assert centres[0, 0, 0] == pytest.approx(2.75)
    assert centres[1, 0, 0] == pytest.approx(2.5)
    assert np.allclose(centres[2:, 0, 0], 2.5)
    assert np.allclose(centres[:, 1], [0.0, 3.0])  # the standing body stays put
    # No velocities, or all zero: the paper's fixed circles.
    mpc.solve(x, xr, ur, obs, np.zeros((2, 2)))
    assert mpc._slot_centres is None


def test_zero_velocities_give_the_fixed_circle_solution():
    x = np.zeros(3)
    xr, ur = _straight_reference(x)
    obs = np.array([[2.0, 0.4, R_KEEP]])
    a = LinearMPC().solve(x, xr, ur, obs)
    b = LinearMPC().solve(x, xr, ur, obs, np.zeros((1, 2)))
    assert np.array_equal(a.u, b.u)


@pytest.mark.parametrize(
    ("velocities", "match"),
    [
        (np.zeros((2, 2)), "velocities must have shape"),
        (np.array([[np.nan, 0.0]]), "velocities must be finite"),
        ("fast", "velocities must be a float array"),
    ],
)
def test_bad_velocities_are_rejected(velocities, match):
    x = np.zeros(3)
    xr, ur = _straight_reference(x)
    with pytest.raises(ValueError, match=match):
        LinearMPC().solve(x, xr, ur, np.array([[2.0, 0.4, R_KEEP]]), velocities)


def test_velocity_horizon_and_moving_circles_are_checked():
    with pytest.raises(ValueError, match="velocity_horizon"):
        MPCConfig(velocity_horizon=-1.0)
    with pytest.raises(ValueError, match="moving_circles must be a finite number >= 0"):
        BaselineConfig(moving_circles=-0.5)


def test_the_controller_hands_the_memory_velocities_to_the_mpc():
    """With ``moving_circles`` the cf-MPC gets each keep-out circle's velocity (the memory's),
    zero for the wall rows, and its prediction time is ``moving_circles``."""
    ctrl = DAVGMPCController(moving_circles=1.0, walls=(8.0, 5.5))
    info = _info(bodies=[[2.0, -1.0, 0.3], [1.5, 1.0, 0.3]], vel=[[0.0, 1.2], [0.1, 0.0]])
    ctrl.reset(0, info)
    assert ctrl.mpc is not None and ctrl.mpc.config.velocity_horizon == 1.0
    ctrl.act(np.zeros(1), info)
    assert ctrl.stats.errors == 0
    vel = ctrl._keep_vel
    assert vel is not None
    # The walking body keeps its velocity; the other reads below 0.5 m/s: noise, standing.
    assert np.allclose(vel, [[0.0, 1.2], [0.0, 0.0]])
    rows = ctrl._with_walls(np.array([7.5, 0.0, 0.0]), ctrl.keep_out)
    out = row_velocities(ctrl._keep_vel, len(rows))
    assert out is not None and out.shape == (3, 2) and not out[2].any()
    off = DAVGMPCController()
    off.reset(0, info)
    off.act(np.zeros(1), info)
    assert off._keep_vel is None and off.mpc is not None
    assert off.mpc.config.velocity_horizon is None


def _info(bodies: list[list[float]], vel: list[list[float]]) -> dict:
    """A minimal structured info: the robot at the origin facing +x, the ball 4 m ahead."""
    return {
        "time": 0.0,
        "estimate": {
            "pose": [0.0, 0.0, 0.0],
            "obstacles": np.array(bodies, dtype=float),
            "obstacle_velocity": np.array(vel, dtype=float),
            "obstacle_age": np.zeros(len(bodies)),
        },
        "target": [4.0, 0.0],
        "robot": {"radius": 0.3},
    }
