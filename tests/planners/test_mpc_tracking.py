"""Closed-loop behaviour of the cf-MPC over the model: tracking, clearance, leaving an obstacle.

References are built here (straight lines and arcs rolled out through ``f_d``); nothing depends on
the DAVG planner.
"""

from __future__ import annotations

import numpy as np
import pytest

from planners.models import rollout, step, wrap_angle
from planners.mpc import LinearMPC, MPCConfig, MPCStatus, NonlinearMPC

DT = 0.25
CLASSES = [LinearMPC, NonlinearMPC]


def reference(u: list[float], steps: int, x0=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """Constant-input reference: a straight line (omega = 0) or an arc, (steps+1, 3), (steps, 3)."""
    us = np.tile(np.asarray(u, dtype=float), (steps, 1))
    return rollout(np.asarray(x0, dtype=float), us, DT), us


def closed_loop(mpc, x_ref, u_ref, x0, ticks, obstacles=None):
    """Apply the first input each tick to the model; the reference window advances one step."""
    n = mpc.config.horizon
    x = np.asarray(x0, dtype=float)
    xs, cmds, sols = [x], [], []
    for t in range(ticks):
        sol = mpc.solve(x, x_ref[t : t + n + 1], u_ref[t : t + n], obstacles)
        x = step(x, sol.command, mpc.config.dt)
        xs.append(x)
        cmds.append(sol.command)
        sols.append(sol)
    return np.array(xs), np.array(cmds), sols


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize(
    ("u", "tol"),
    [([1.0, 0.0, 0.0], 1e-3), ([0.8, 0.0, 0.4], 0.03), ([1.5, 0.2, 0.8], 0.08)],
    ids=["straight", "arc", "fast-arc"],
)
def test_tracks_reference_from_an_offset_start(cls, u, tol):
    x_ref, u_ref = reference(u, 60)
    xs, cmds, sols = closed_loop(cls(MPCConfig()), x_ref, u_ref, [0.0, 0.3, 0.2], 40)
    assert all(s.status is MPCStatus.SOLVED for s in sols)
    err = xs - x_ref[: xs.shape[0]]
    pos = np.hypot(err[:, 0], err[:, 1])
    # Converges from 0.3 m / 0.2 rad off, then stays within tol (m) and 0.01 rad after 5 s.
    assert pos[0] > 0.29
    assert pos[20:].max() < tol
    assert np.abs(wrap_angle(err[20:, 2])).max() < 0.01
    assert np.all(cmds >= np.array(MPCConfig().u_min) - 1e-9)
    assert np.all(cmds <= np.array(MPCConfig().u_max) + 1e-9)


@pytest.mark.parametrize("cls", CLASSES)
def test_heading_error_is_wrapped(cls):
    # Reference heading near +pi, robot near -pi: a 0.1 rad error, not 2 pi - 0.1.
    x_ref, u_ref = reference([0.5, 0.0, 0.0], 10, x0=(0.0, 0.0, np.pi - 0.05))
    sol = cls(MPCConfig()).solve([0.0, 0.0, -np.pi + 0.05], x_ref, u_ref, None)
    assert sol.status is MPCStatus.SOLVED
    assert abs(sol.command[2]) < 1.0  # turns by ~0.1 rad, not a full turn at the rate bound
    assert sol.command[2] < 0.0


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize("offset", [0.05, -0.12, 0.2])
def test_obstacle_on_the_reference_keeps_clearance(cls, offset):
    """An obstacle (R = 0.4 m) straddling a straight reference: the plan goes round it.

    Feasible here, so the slack must be small (rho large) and the predicted states, and the
    states actually visited, keep |p - o| >= R - 0.03 m. The formulation's own guarantee is
    checked exactly: |p - o| >= R - delta (LMPC, delta in m) and |p - o|^2 >= R^2 - delta (NMPC).
    """
    x_ref, u_ref = reference([0.8, 0.0, 0.0], 50)
    obs = np.array([[1.5, offset, 0.4]])
    xs, _, sols = closed_loop(cls(MPCConfig()), x_ref, u_ref, [0.0, 0.0, 0.0], 30, obs)
    for sol in sols:
        assert sol.status is MPCStatus.SOLVED
        d = np.hypot(sol.x[1:, 0] - 1.5, sol.x[1:, 1] - offset)
        if cls is LinearMPC:
            assert d.min() >= 0.4 - sol.slack[0] - 1e-6
        else:
            assert d.min() ** 2 >= 0.4**2 - sol.slack[0] - 1e-6
        assert d.min() >= 0.4 - 0.03
    visited = np.hypot(xs[:, 0] - 1.5, xs[:, 1] - offset)
    assert visited.min() >= 0.4 - 0.03
    assert xs[-1, 0] > 4.0  # and it got past


@pytest.mark.parametrize("cls", CLASSES)
def test_starting_inside_an_obstacle_exits_smoothly(cls):
    """The estimator puts the robot 0.28 m inside a 0.5 m keep-out circle (Fig. 13's case).

    The relaxed constraint keeps the problem feasible and the robot leaves: outside (within
    1 cm) from the second tick, clear by > 5 cm from the third on. The command changes by at most
    0.8 (m/s or rad/s) between consecutive ticks -- under a third of the vx range of 2.6 m/s.
    """
    x_ref, u_ref = reference([0.8, 0.0, 0.0], 50)
    obs = np.array([[-0.1, 0.2, 0.5]])
    xs, cmds, sols = closed_loop(cls(MPCConfig()), x_ref, u_ref, [0.0, 0.0, 0.0], 20, obs)
    assert all(s.status is MPCStatus.SOLVED for s in sols)
    clearance = np.hypot(xs[:, 0] + 0.1, xs[:, 1] - 0.2) - 0.5
    assert clearance[0] < -0.27
    assert clearance[1:].min() > -0.01
    assert clearance[3:].min() > 0.05
    assert sols[0].slack[0] > 0.0  # the relaxation was used
    assert sols[-1].slack[0] == pytest.approx(0.0, abs=1e-6)
    assert np.abs(np.diff(cmds, axis=0)).max() <= 0.8


@pytest.mark.parametrize("cls", CLASSES)
def test_command_is_continuous_across_the_constraint_boundary(cls):
    """No hard switch: sweeping the robot's position from 10 cm inside to 10 cm outside the
    circle in 5 mm steps, the first command moves by at most 0.05 per step (m/s, rad/s), i.e. the
    control law is Lipschitz across the boundary (<= 10 per metre), with no jump where a
    switching scheme would change formulation.
    """
    x_ref, u_ref = reference([0.8, 0.0, 0.0], 10, x0=(0.0, 0.0, 0.0))
    obs = np.array([[0.0, 0.6, 0.5]])  # boundary at y = 0.1
    cmds = []
    for y in np.arange(0.2, -0.0001, -0.005):
        mpc = cls(MPCConfig(warm_start=False))
        sol = mpc.solve([0.0, y, 0.0], x_ref + np.array([0.0, y, 0.0]), u_ref, obs)
        assert sol.status is MPCStatus.SOLVED
        cmds.append(sol.command)
    jumps = np.abs(np.diff(np.array(cmds), axis=0)).max()
    assert jumps <= 0.05
