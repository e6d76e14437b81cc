"""The one angle-wrapping convention of soccer_env: (-pi, pi]."""

from __future__ import annotations

import math

import numpy as np

from soccer_env.geometry import wrap_angle


def test_wrap_angle_range_and_boundary():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == math.pi
    assert wrap_angle(0.0) == 0.0
    arr = wrap_angle(np.array([-math.pi, math.pi, 0.0]))
    np.testing.assert_array_equal(arr, [math.pi, math.pi, 0.0])
    assert wrap_angle(np.float64(-math.pi)) == math.pi
    assert wrap_angle(np.array(-math.pi)) == math.pi  # 0-d array -> scalar


def test_wrap_angle_is_the_old_formula_bit_for_bit_off_the_boundary():
    rng = np.random.default_rng(0)
    a = np.concatenate([rng.uniform(-50.0, 50.0, 2000), rng.normal(0.0, 1e-9, 50)])
    old = (a + np.pi) % (2.0 * np.pi) - np.pi
    new = wrap_angle(a)
    off = old != -np.pi
    np.testing.assert_array_equal(new[off], old[off])
    assert np.all((new > -np.pi) & (new <= np.pi))
    for x in a[:200].tolist():  # the scalar path gives the same bits as the array path
        w = wrap_angle(x)
        assert type(w) is float and w == (x + math.pi) % (2.0 * math.pi) - math.pi
        assert abs(math.remainder(w - x, 2.0 * math.pi)) < 1e-9
