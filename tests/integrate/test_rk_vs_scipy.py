"""Our compiled RK23/RK45 against scipy's solve_ivp on the seed's continuous model.

Same algorithm (tableau, error norm, initial step, factor rules) means the same steps: the
accepted step counts must match within 1%, and the two solutions must differ by far less than
the global error either one makes against a converged (Radau, rtol 1e-11) solution.
"""

import numpy as np
import pytest
from reference.scipy_rk import make_tanh_rhs, solve_seed
from scipy.integrate import solve_ivp

from stickslip import Regularized, simulate


@pytest.fixture(scope="module")
def converged():
    f = make_tanh_rhs(0.02, 5.0)
    return solve_ivp(f, (0.0, 10.0), np.zeros(4), method="Radau", rtol=1e-11, atol=1e-13,
                     dense_output=True)


@pytest.mark.parametrize("integrator,method", [("rk23", "RK23"), ("rk45", "RK45")])
def test_same_steps_as_scipy(seed, seed_input, converged, integrator, method):
    ref = solve_seed("tanh", method=method, dense_output=True)
    res = simulate(seed, seed_input, Regularized(9000.0), t_span=10.0, integrator=integrator,
                   atol=1e-6)
    n_ref = ref.t.size - 1
    assert abs(res.stats.n_steps - n_ref) <= 0.01 * n_ref
    assert abs(res.stats.nfev - ref.nfev) <= 0.01 * ref.nfev
    assert res.t[-1] == 10.0 and ref.t[-1] == 10.0

    ours = np.hstack([res.q, res.v])
    theirs = ref.sol(res.t).T
    tol = 1e-6 + 1e-8 * np.abs(theirs)  # atol + rtol |y|
    diff = np.abs(ours - theirs)
    # displacements within twice the tolerance (scipy's dense output adds its own error)
    assert np.all(diff[:, :2] <= 2 * tol[:, :2])
    # against the converged solution we are at least as accurate as scipy
    err_ours = np.abs(ours - converged.sol(res.t).T).max(axis=0)
    err_scipy = np.abs(ref.y.T - converged.sol(ref.t).T).max(axis=0)
    assert np.all(err_ours <= 1.1 * err_scipy)
    if integrator == "rk23":  # ... and the two differ by much less than the error both make
        assert np.all(diff.max(axis=0) <= 0.2 * err_scipy)


def test_first_steps_identical(seed, seed_input):
    """Step for step scipy's sequence, until the RHS's different rounding (the two evaluate
    the same forces in a different order) grows past 1e-12: an independent step controller
    would differ at the first step by far more."""
    ref = solve_seed("tanh")
    res = simulate(seed, seed_input, Regularized(9000.0), t_span=10.0, atol=1e-6)  # as ref
    assert np.allclose(res.t[:30], ref.t[:30], rtol=1e-12, atol=0)


def test_karnopp_against_scipy_peer(seed, seed_input):
    """The switch model against the plain-Python peer (consistent stick forces enumerated by
    hand): the discontinuous RHS makes step counts rounding-sensitive, so compare solutions."""
    ref = solve_seed("karnopp", dense_output=True)
    res = simulate(seed, seed_input, __import__("stickslip").Karnopp(1e-6), t_span=10.0,
                   atol=1e-6)
    theirs = ref.sol(res.t).T
    assert np.max(np.abs(res.q - theirs[:, :2])) < 2e-5
    assert np.max(np.abs(res.v - theirs[:, 2:])) < 2e-4
    assert np.isclose(res.max_abs()["y1"], np.abs(ref.y[0]).max(), rtol=1e-3)


def test_one_absolute_tolerance_per_component_as_scipy(seed, seed_input):
    """``atol`` per state component (the default scales displacements and velocities each to
    the motion): the same steps as scipy given the same vector."""
    res = simulate(seed, seed_input, Regularized(9000.0), t_span=2.0)
    atol = np.array(res.settings["atol"])
    assert atol[0] == atol[1] < atol[2] == atol[3]  # m, then m/s
    ref = solve_seed("tanh", t_end=2.0, atol=atol)
    assert np.allclose(res.t[:30], ref.t[:30], rtol=1e-12, atol=0)
    assert abs(res.stats.n_steps - (ref.t.size - 1)) <= 0.01 * ref.t.size
