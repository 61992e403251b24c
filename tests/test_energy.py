"""Energy balance of both treatments, and the agreement the seed claims between them (§5.3)."""

import numpy as np
import pytest

from stickslip import Karnopp, Regularized, seed_2dof, simulate

TREATMENTS = [Regularized(9000.0), Karnopp(1e-6)]


@pytest.mark.parametrize("treatment", TREATMENTS, ids=lambda t: t.name)
def test_energy_balance_converges_with_tolerance(seed, seed_input, treatment):
    """Track work = kinetic + spring energy + friction dissipation (integral of Ff vrel),
    to within what the integration tolerance buys, shrinking as the tolerance does."""
    rel = []
    for rtol, atol in ((1e-8, 1e-6), (1e-8, 1e-8), (1e-10, 1e-10)):
        res = simulate(seed, seed_input, treatment, t_span=10.0, rtol=rtol, atol=atol)
        eb = res.energy_balance()
        assert eb["dissipated_friction"] > 0.5 * eb["work_track"] > 0
        rel.append(eb["relative"])
    assert rel[0] < 2e-4 and rel[2] < 1e-7
    assert rel[0] > rel[1] > rel[2]


def test_energy_balance_with_viscous_dampers(seed_input):
    res = simulate(seed_2dof(c1=2000.0, c2=500.0), seed_input, Karnopp(1e-6), t_span=10.0,
                   rtol=1e-10, atol=1e-10)
    eb = res.energy_balance()
    assert eb["dissipated_viscous"] > 0
    assert eb["relative"] < 1e-7
    # the viscous power is c vrel^2 >= 0 at every instant: its integral never decreases
    assert np.all(np.diff(res.work[:, 2]) >= 0)


def test_friction_dissipation_sign(seed, seed_input):
    """tanh: Ff vrel = F tanh(C vrel) vrel >= 0, so dissipation never decreases. Karnopp: a
    stick force may oppose the small velocity left inside the band, so the dissipation may
    decrease, but by at most sum(FsMax) * eta per unit time."""
    res = simulate(seed, seed_input, Regularized(9000.0), t_span=10.0)
    assert np.all(np.diff(res.work[:, 1]) >= 0)
    eta = 1e-6
    res = simulate(seed, seed_input, Karnopp(eta), t_span=10.0)
    dw = np.diff(res.work[:, 1])
    assert np.all(dw >= -seed.fs_max.sum() * eta * res.h[1:] * (1 + 1e-9))
    assert dw.min() < 0  # and it does happen: the band is not exact stick


def test_treatments_agree_within_ten_percent(seed, seed_input):
    """Seed §5.3: maximum force and displacement values differ by less than 10%."""
    a = simulate(seed, seed_input, Regularized(9000.0), t_span=10.0).max_abs()
    b = simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0).max_abs()
    for key in ("y1", "y2", "Ff1", "Ff2"):
        assert abs(a[key] - b[key]) <= 0.10 * b[key], key


def _on_grid(res, grid):
    return np.column_stack([np.interp(grid, res.t, res.q[:, i]) for i in range(res.q.shape[1])])


def test_tanh_approaches_karnopp_as_C_grows(seed, seed_input):
    grid = np.linspace(0.0, 10.0, 4001)
    ref = _on_grid(simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0, rtol=1e-10,
                            atol=1e-10), grid)
    errs = []
    Cs = [1000.0, 3000.0, 9000.0, 27000.0]
    for C in Cs:
        res = simulate(seed, seed_input, Regularized(C), t_span=10.0, rtol=1e-10, atol=1e-10)
        errs.append(np.abs(_on_grid(res, grid) - ref).max())
    assert all(e1 > e2 for e1, e2 in zip(errs, errs[1:])), errs
    # roughly first order in 1/C: tripling C cuts the error by 2x or more
    assert errs[-1] < errs[0] / 8, errs


@pytest.mark.parametrize("treatment", TREATMENTS, ids=lambda t: t.name)
@pytest.mark.parametrize("amplitude", [1e-3, 1e-4, 1e-5])
def test_default_tolerance_scales_with_the_motion(seed, treatment, amplitude):
    """A fixed atol 1e-6 is 5e-5 of the seed's 20 mm but the size of a 1 um motion: on a 0.1 mm
    track tanh's energy balance then missed by 86 % (its 'dissipation' 7x the track's work).
    The default, scaled to the track's amplitude, closes it to 1e-4 at every amplitude."""
    from stickslip import Harmonic

    exc = Harmonic(amplitude, 5.0)
    res = simulate(seed, exc, treatment, t_span=10.0)
    assert res.energy_balance()["relative"] < 2e-4
    a = np.array(res.settings["atol"])
    np.testing.assert_allclose(a, [1e-5 * amplitude] * 2 + [1e-5 * amplitude * 5.0] * 2)
    loose = simulate(seed, exc, treatment, t_span=10.0, atol=1e-6)
    if amplitude <= 1e-4 and isinstance(treatment, Regularized):
        assert loose.energy_balance()["relative"] > 0.1  # what the old default gave
