"""The MPC's failure paths: OSQP's public-API fallback, rejected QP data, which exceptions become
a fallback and which propagate."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from planners.models import rollout
from planners.mpc import LinearMPC, MPCConfig, MPCStatus, NonlinearMPC
from planners.mpc.qp_solver import PUBLIC_API_ENV, OSQPInstance

CLASSES = [LinearMPC, NonlinearMPC]


def _ticks(cls, n_ticks: int = 8) -> list:
    """A closed loop past two circles: every tick's solution."""
    mpc = cls(MPCConfig(max_obstacles=2))
    u_ref = np.tile([0.8, 0.0, 0.15], (n_ticks + 10, 1))
    x_ref = rollout(np.zeros(3), u_ref, 0.25)
    obs = np.array([[1.0, 0.15, 0.4], [2.0, 0.4, 0.3]])
    x, out = np.array([0.0, 0.2, 0.1]), []
    for t in range(n_ticks):
        sol = mpc.solve(x, x_ref[t : t + 11], u_ref[t : t + 10], obs)
        out.append(sol)
        x = sol.x[1]
    return out


@pytest.mark.parametrize("cls", CLASSES)
def test_public_api_fallback_gives_the_same_solutions(cls, monkeypatch):
    fast = _ticks(cls)
    monkeypatch.setenv(PUBLIC_API_ENV, "1")
    public = _ticks(cls)
    assert cls(MPCConfig())._qp._ext is None  # the fallback really ran
    for a, b in zip(fast, public, strict=True):
        assert a.status is b.status and a.iterations == b.iterations
        np.testing.assert_array_equal(a.u, b.u)


def _tiny_qp(public_api: bool) -> OSQPInstance:
    """min 0.5 |z|^2 - z_0 s.t. -1 <= z <= 1: z = (1, 0)."""
    eye = sp.csc_matrix(np.eye(2))
    qp = OSQPInstance(
        eye, eye, -np.ones(2), np.ones(2), {"eps_abs": 1e-9, "eps_rel": 1e-9}, public_api
    )
    qp.update(q=np.array([-1.0, 0.0]))
    return qp


@pytest.mark.parametrize("public_api", [False, True])
def test_rejected_qp_data_fails_the_solve_quietly(public_api, capfd):
    """NaN bounds, l > u or NaN / huge matrix entries: OSQP would print "ERROR in
    osqp_update_data_*" on the C stderr and solve the previous QP; here nothing is printed and the
    solve fails until valid data replaces the rejected part."""
    qp = _tiny_qp(public_api)
    z, *_ = qp.solve()
    np.testing.assert_allclose(z, [1.0, 0.0], atol=1e-3)
    for bad in (
        {"lower": np.array([np.nan, -1.0]), "upper": np.ones(2)},
        {"lower": np.array([2.0, -1.0]), "upper": np.ones(2)},
        {"px": np.array([np.nan, 1.0])},
        {"ax": np.array([1e300, 1.0])},
    ):
        qp.update(**bad)
        assert qp.solve()[0] is None, bad
        good = {k: (np.eye(2).diagonal() if k in ("px", "ax") else v) for k, v in bad.items()}
        if "lower" in bad:
            good["lower"] = -np.ones(2)
        qp.update(**good)
        z, *_ = qp.solve()
        np.testing.assert_allclose(z, [1.0, 0.0], atol=1e-3)
    captured = capfd.readouterr()
    assert "ERROR" not in captured.err + captured.out


@pytest.mark.parametrize("cls", CLASSES)
def test_extreme_finite_inputs_fail_quietly_with_a_finite_command(cls, capfd):
    x_ref = rollout(np.zeros(3), np.tile([1.0, 0.0, 0.0], (10, 1)), 0.25)
    mpc = cls(MPCConfig())
    for scale in (1e150, 1e200, 1e300):
        for args in (
            (np.array([scale, 0.0, 0.0]), x_ref, np.zeros((10, 3)), None),
            (np.zeros(3), x_ref * scale, np.zeros((10, 3)), [[1.0, 0.0, scale]]),
            (np.zeros(3), x_ref, np.full((10, 3), scale), [[scale, scale, 0.5]]),
        ):
            sol = mpc.solve(*args)
            assert np.isfinite(sol.command).all()
    captured = capfd.readouterr()
    assert "ERROR" not in captured.err + captured.out
    assert "Warning" not in captured.err


class _UserTimeout(Exception):
    """What a caller's watchdog (e.g. a signal handler) might raise mid-solve."""


@pytest.mark.parametrize("cls", CLASSES)
@pytest.mark.parametrize(
    ("exc", "becomes_fallback"),
    [
        (np.linalg.LinAlgError("eigenvalues did not converge"), True),
        (OverflowError("math range error"), True),
        (FloatingPointError("overflow"), True),
        (_UserTimeout(), False),
        (KeyboardInterrupt(), False),
        (IndexError("a bug in the solver code"), False),
        (TypeError("a bug in the solver code"), False),
    ],
)
def test_only_numerical_failures_become_the_fallback(cls, exc, becomes_fallback, monkeypatch):
    mpc = cls(MPCConfig())
    x_ref = rollout(np.zeros(3), np.tile([1.0, 0.0, 0.0], (10, 1)), 0.25)

    def broken(*args, **kwargs):
        raise exc

    monkeypatch.setattr(mpc, "_solve", broken)
    if becomes_fallback:
        sol = mpc.solve(np.zeros(3), x_ref, np.zeros((10, 3)))
        assert sol.status is MPCStatus.FAILED
        np.testing.assert_array_equal(sol.command, np.zeros(3))
    else:
        with pytest.raises(type(exc)):
            mpc.solve(np.zeros(3), x_ref, np.zeros((10, 3)))
