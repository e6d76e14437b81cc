"""The NMPC's sub-block convexification (:mod:`planners.mpc.hessian`) gives the 6x6 clipping of
:class:`planners.mpc.nlp.LagrangianHessian` to round-off, on the iterates of real solves."""

from __future__ import annotations

import numpy as np

from planners.mpc import MPCConfig, NonlinearMPC
from planners.mpc.hessian import SplitLagrangianHessian
from planners.mpc.nlp import LagrangianHessian
from scripts.bench.nmpc import random_instance


def test_split_clipping_equals_the_6x6_clipping_on_solver_iterates() -> None:
    mpc = NonlinearMPC(MPCConfig(max_obstacles=4))
    split = mpc._hess
    assert isinstance(split, SplitLagrangianHessian) and split._split
    whole = LagrangianHessian(mpc._lay)
    calls = {"written": 0, "clipped": 0}
    write = split.write

    def compare(it, nlp, y):
        want = whole.write(it, nlp, y).copy()
        got = write(it, nlp, y)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        calls["written"] += 1
        calls["clipped"] += int(not np.array_equal(want, whole.lay.p_base) and y is not None)
        return got

    split.write = compare  # type: ignore[method-assign]
    rng = np.random.default_rng(7)
    for _ in range(12):
        mpc.reset()
        mpc.solve(*random_instance(rng))
    assert calls["written"] > 50 and calls["clipped"] > 10


def test_non_split_cost_uses_the_6x6_clipping() -> None:
    q = np.array([[10.0, 1.0, 0.0], [1.0, 10.0, 0.0], [0.0, 0.0, 2.0]])  # (x, y) coupled
    mpc = NonlinearMPC(MPCConfig(max_obstacles=4, Q=q))
    assert not mpc._hess._split
    sol = mpc.solve(*random_instance(np.random.default_rng(3)))
    assert sol.ok
