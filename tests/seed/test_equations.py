"""The seed's printed stick forces (Eq. 8-10) against Newton: where they differ from the
consistent (box-problem) forces, they violate the equations of motion."""

import numpy as np
import pytest

from stickslip import Karnopp, simulate
from stickslip.seed.equations import seed_printed_stick_forces


@pytest.fixture(scope="module")
def karnopp_run(seed, seed_input):
    return simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0)


def test_printed_equations_violate_newton(karnopp_run, seed):
    """Seed Eq. (9): secondary stuck, primary slipping. The printed stick force assumes the
    carbody moves with the track; the consistent one moves bogie and carbody together."""
    res = karnopp_run
    # (the band's inner half: the stick force there makes the relative acceleration zero)
    sel = np.flatnonzero((res.mode[:, 0] != 0) & (res.mode[:, 1] == 0)
                         & (np.abs(res.Ff[:, 1]) < 4900.0) & (np.abs(res.vrel[:, 1]) <= 0.5e-6))
    assert sel.size > 20
    bad = 0
    for k in sel:
        t = res.t[k]
        x, xd, xdd = (f(t) for f in (res.excitation.displacement, res.excitation.velocity,
                                     res.excitation.acceleration))
        printed = seed_printed_stick_forces(seed, res.q[k], res.v[k], x, xd, xdd, 1e-6)
        fel1 = 2.5e6 * (res.q[k, 0] - x)
        fel2 = 2.5e6 * (res.q[k, 1] - res.q[k, 0])

        def gdot2(F):
            a1 = (-fel1 - F[0] + fel2 + F[1]) / 3000.0
            a2 = (-fel2 - F[1]) / 10000.0
            return a2 - a1

        assert abs(gdot2(res.Ff[k])) < 1e-9
        if abs(gdot2(printed)) > 1e-3:
            bad += 1
        # the consistent force: bogie and carbody move together
        acc = -(fel1 + res.Ff[k, 0]) / 13000.0
        assert np.isclose(res.Ff[k, 1], -fel2 - 10000.0 * acc, rtol=1e-9, atol=1e-6)
    assert bad > 0.9 * sel.size
