"""The discrete humanoid model of section III-A and its analytic Jacobians."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.models import jacobian_entries, jacobians, rollout, step, wrap_angle

finite = st.floats(-3.0, 3.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)


def test_step_is_the_papers_rotation_formula():
    x = np.array([1.0, 2.0, np.pi / 2])
    u = np.array([1.0, 0.5, 0.2])
    # Heading pi/2: body x is world +y, body y is world -x.
    np.testing.assert_allclose(
        step(x, u, 0.5), [1.0 - 0.25, 2.0 + 0.5, np.pi / 2 + 0.1], atol=1e-12
    )


@settings(max_examples=60, deadline=None, derandomize=True)
@given(vec3, vec3, st.floats(0.01, 0.5))
def test_jacobians_match_central_differences(x, u, dt):
    a, b = jacobians(x, u, dt)
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        np.testing.assert_allclose(
            a[:, i], (step(x + e, u, dt) - step(x - e, u, dt)) / (2 * h), atol=1e-7
        )
        np.testing.assert_allclose(
            b[:, i], (step(x, u + e, dt) - step(x, u - e, dt)) / (2 * h), atol=1e-7
        )


def test_jacobians_are_vectorised_over_the_horizon():
    rng = np.random.default_rng(3)
    x, u = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    a, b = jacobians(x, u, 0.25)
    assert a.shape == b.shape == (7, 3, 3)
    for k in range(7):
        ak, bk = jacobians(x[k], u[k], 0.25)
        np.testing.assert_array_equal(a[k], ak)
        np.testing.assert_array_equal(b[k], bk)
    np.testing.assert_array_equal(step(x, u, 0.25)[4], step(x[4], u[4], 0.25))
    a02, a12, b5 = jacobian_entries(x, u, 0.25)
    np.testing.assert_allclose(a02, a[:, 0, 2])
    np.testing.assert_allclose(a12, a[:, 1, 2])
    np.testing.assert_allclose(b5, b[:, (0, 0, 1, 1, 2), (0, 1, 0, 1, 2)])
    a_rest = a.copy()
    a_rest[:, :2, 2] = 0.0
    np.testing.assert_array_equal(a_rest, np.broadcast_to(np.eye(3), a.shape))
    b_rest = b.copy()
    b_rest[:, (0, 0, 1, 1, 2), (0, 1, 0, 1, 2)] = 0.0
    assert not b_rest.any()


def test_rollout_equals_repeated_steps():
    rng = np.random.default_rng(4)
    u = rng.normal(size=(12, 3))
    x = [np.array([0.3, -0.2, 2.9])]
    for k in range(12):
        x.append(step(x[-1], u[k], 0.25))
    np.testing.assert_allclose(rollout(x[0], u, 0.25), np.array(x), atol=1e-12)


def test_wrap_angle_range():
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert wrap_angle(np.pi) == np.pi and wrap_angle(-np.pi) == np.pi
