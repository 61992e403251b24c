"""The seed's two friction treatments: force limits, Newton in the stick band, the box problem,
the four stick/slip situations of the seed's Fig. 2 and the locked case (where the seed's printed
Eq. (8)-(10) differ: tests/seed/test_equations.py)."""

import numpy as np
import pytest
from reference.scipy_rk import karnopp_forces, relax_rate
from scipy.optimize import lsq_linear

from stickslip import Harmonic, Karnopp, Regularized, simulate
from stickslip.integrate._box import box_solve


@pytest.fixture(scope="module")
def karnopp_run(seed, seed_input):
    return simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0)


def _rel_acc(res):
    """Relative accelerations of the friction elements from the recorded states (Newton)."""
    s = res.system
    om = res.excitation.omega
    xdd = res.excitation.acceleration(res.t)
    return res.a @ s.friction.W + xdd[:, None] @ s.friction.Beta.T, om


def test_force_limits(karnopp_run, seed):
    assert np.all(np.abs(karnopp_run.Ff) <= seed.fs_max * (1 + 1e-12))
    slip = karnopp_run.mode != 0
    assert np.array_equal(karnopp_run.Ff[slip], (seed.f_kinetic * np.sign(karnopp_run.vrel))[slip])


def test_newton_inside_band(karnopp_run, seed):
    """Recorded accelerations = M^-1 (forces); inside the band, unsaturated stick forces give
    zero relative acceleration in its inner half and ``-rate (|vrel| - eta/2) sign(vrel)`` in
    its outer half (rate: half the highest natural frequency, computed in the reference)."""
    res = karnopp_run
    # Newton, written out by hand for the seed model from the recorded states and forces
    x = res.excitation.displacement(res.t)
    fel1 = 2.5e6 * (res.q[:, 0] - x)
    fel2 = 2.5e6 * (res.q[:, 1] - res.q[:, 0])
    a1 = (-fel1 - res.Ff[:, 0] + fel2 + res.Ff[:, 1]) / 3000.0
    a2 = (-fel2 - res.Ff[:, 1]) / 10000.0
    assert np.allclose(res.a, np.column_stack([a1, a2]), rtol=1e-10, atol=1e-9)
    gdot, _ = _rel_acc(res)
    stuck = res.mode == 0
    unsat = np.abs(res.Ff) < seed.fs_max * (1 - 1e-9)
    inner = np.abs(res.vrel) <= 0.5e-6
    assert (stuck & unsat & inner).sum() > 1000
    assert np.max(np.abs(gdot[stuck & unsat & inner])) < 1e-9 * np.max(np.abs(gdot))
    outer = stuck & unsat & ~inner
    target = -relax_rate(5.0) * np.sign(res.vrel) * (np.abs(res.vrel) - 0.5e-6)
    assert outer.sum() > 10
    assert np.max(np.abs(gdot - target)[outer]) < 1e-9 * np.max(np.abs(gdot))
    assert np.all(np.abs(res.vrel[stuck]) < 1e-6)


def test_all_four_situations_of_fig2(karnopp_run):
    """Both stuck, both slipping, each stage alone stuck (seed §4.2, Fig. 2)."""
    slip = karnopp_run.mode != 0
    for s1 in (False, True):
        for s2 in (False, True):
            assert np.any((slip[:, 0] == s1) & (slip[:, 1] == s2)), (s1, s2)
    # in the steady state (8-10 s, the seed's plotted span) at least both-stuck, both-slipping
    # and primary-slip/secondary-stick occur
    late = karnopp_run.t > 8.0
    assert np.any(~slip[late, 0] & ~slip[late, 1])
    assert np.any(slip[late, 0] & slip[late, 1])
    assert np.any(slip[late, 0] & ~slip[late, 1])


def test_stick_forces_match_independent_enumeration(karnopp_run):
    """Our box-problem forces equal the hand-enumerated ones of the plain-Python peer."""
    res = karnopp_run
    rows = np.linspace(0, res.t.size - 1, 400).astype(int)
    for k in rows:
        y = np.concatenate([res.q[k], res.v[k]])
        ref = karnopp_forces(res.t[k], y, 0.02, 5.0, 1e-6)
        assert np.allclose(res.Ff[k], ref, rtol=1e-9, atol=1e-7), (k, res.Ff[k], ref)


@pytest.mark.parametrize("m", [1, 2, 3, 6, 12])
def test_box_solver_against_bounded_least_squares(m):
    rng = np.random.default_rng(m)
    for trial in range(30):
        R = rng.normal(size=(m, m)) + m * np.eye(m)
        G = R.T @ R
        c = rng.normal(scale=3.0, size=m) * m
        lim = rng.uniform(0.2, 2.0, size=m)
        fb = np.zeros((5, m))
        ib = np.zeros((4, m), dtype=np.int64)
        ib[0] = np.arange(m)
        fb[0], fb[1] = c, lim
        it = box_solve(G, m, fb, ib, np.zeros((m, m)))
        assert it > 0
        # min 1/2 F'GF - c'F over the box == min 1/2 |R F - R^-T c|^2 over the box
        ref = lsq_linear(R, np.linalg.solve(R.T, c), bounds=(-lim, lim), method="bvls",
                         tol=1e-14)
        assert np.allclose(fb[2], ref.x, atol=1e-9 * (1 + np.abs(ref.x).max())), trial


def test_locked_case_moves_with_track(seed):
    """A = 2 mm: m1 A w^2 = 150 N << FsMax, so after the start both stages stay stuck and the
    bodies move rigidly with the track."""
    eta = 1e-6
    res = simulate(seed, Harmonic(0.002, 5.0), Karnopp(eta), t_span=10.0)
    assert res.mode[0, 0] != 0  # from rest the track moves: the primary slips first
    slipping = np.any(res.mode != 0, axis=1)
    t_lock = res.t[slipping].max()
    assert t_lock < 0.05
    late = res.t > t_lock
    xd = res.excitation.velocity(res.t[late])
    assert np.all(np.abs(res.v[late] - xd[:, None]) < 2 * eta)
    x = res.excitation.displacement(res.t[late])
    offset = res.q[late] - x[:, None]
    assert np.ptp(offset, axis=0).max() < eta * 10.0  # at most the band's drift over 10 s
    assert res.stick_fraction().min() > 0.99


def test_regularized_law_and_stick_level(seed, seed_input):
    res = simulate(seed, seed_input, Regularized(9000.0), t_span=2.0)
    assert np.allclose(res.Ff, seed.f_kinetic * np.tanh(9000.0 * res.vrel), rtol=1e-12, atol=1e-9)
    assert np.all(np.abs(res.Ff) <= seed.f_kinetic)  # (tanh rounds to 1 far out)
    band = Regularized(9000.0).stick_band
    assert np.array_equal(res.mode == 0, np.abs(res.vrel) < band)  # stick: |Ff| < 99% FslipMax
