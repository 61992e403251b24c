"""The kernels' sine and cosine of many harmonics (`_trig`) against numpy's, to rounding."""

import math

import numpy as np
import pytest

from stickslip.integrate._trig import REDUCE_MAX, harmonics_at

ULP1 = np.spacing(1.0)  # 2.2e-16: one rounding of a value of size 1


def _both(om, t):
    s = np.empty(2 * om.size)
    harmonics_at(om, t, s)
    return s[0::2], s[1::2]


def test_random_arguments_within_one_rounding():
    rng = np.random.default_rng(7)
    om = rng.uniform(0.0, 3000.0, 400)
    worst = 0.0
    for t in np.concatenate([rng.uniform(-500.0, 500.0, 500), [0.0, 1e-300, -0.0]]):
        sn, cs = _both(om, t)
        worst = max(worst, np.abs(sn - np.sin(om * t)).max(), np.abs(cs - np.cos(om * t)).max())
    assert worst <= 1.5 * ULP1


def test_quadrant_boundaries_and_the_reduction_limit():
    # arguments at and around every multiple of pi/4 up to the limit of the exact reduction,
    # where the quadrant switches and the reduced argument is at the polynomials' edges
    k = np.unique(np.round(np.geomspace(1.0, REDUCE_MAX / (math.pi / 4), 4000)))
    x = np.concatenate([k * (math.pi / 4), np.nextafter(k * (math.pi / 4), 0.0),
                        np.nextafter(k * (math.pi / 4), np.inf), [REDUCE_MAX, -REDUCE_MAX]])
    sn, cs = _both(x, 1.0)
    assert np.abs(sn - np.sin(x)).max() <= 1.5 * ULP1
    assert np.abs(cs - np.cos(x)).max() <= 1.5 * ULP1


@pytest.mark.parametrize("scale", [1.01, 1e3, 1e12])
def test_beyond_the_reduction_limit_falls_back_to_libm(scale):
    om = np.array([1.0, 2.0, 3.0]) * REDUCE_MAX * scale / 3.0
    sn, cs = _both(om, 1.0)
    assert np.array_equal(sn, np.sin(om)) and np.array_equal(cs, np.cos(om))
