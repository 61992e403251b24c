"""Runge-Kutta tableaus and the observed order of the compiled integrators.

Reference: free vibration of a friction-free 2-body chain, y(t) = expm(A t) y0 (closed form).
"""

import numpy as np
import pytest
from scipy.linalg import expm

from stickslip import Body, BodyPoint, Harmonic, Regularized, Spring, System, TrackPoint, simulate
from stickslip.integrate import RK23, RK45, TABLEAUS


@pytest.mark.parametrize("tab", [RK23, RK45], ids=lambda t: t.name)
def test_tableau_invariants(tab):
    assert np.isclose(tab.b.sum(), 1.0, atol=1e-15)
    assert np.allclose(tab.a.sum(axis=1), tab.c, atol=1e-15)
    assert np.allclose(np.triu(tab.a), 0.0)
    assert abs(tab.e.sum()) < 1e-15
    # order conditions up to the method's order (Butcher): sum b c^(k-1) = 1/k
    for k in range(1, tab.order + 1):
        assert np.isclose(tab.b @ tab.c ** (k - 1), 1.0 / k, atol=1e-14), k
    # order 3 tree: sum_i b_i a_ij c_j = 1/6
    assert np.isclose(tab.b @ tab.a @ tab.c, 1.0 / 6.0, atol=1e-14)
    # the embedded (error) formula is b - e[:s] with e[s] the FSAL weight: it is consistent
    bhat = tab.b - tab.e[:-1]
    assert np.isclose(bhat.sum() - tab.e[-1], 1.0, atol=1e-14)


def test_tableaus_match_scipy():
    from scipy.integrate._ivp import rk

    for name, cls in (("rk23", rk.RK23), ("rk45", rk.RK45)):
        tab = TABLEAUS[name]
        assert np.array_equal(tab.a[:, : tab.n_stages - 1], cls.A[:, : tab.n_stages - 1])
        assert np.array_equal(tab.b, cls.B) and np.array_equal(tab.c, cls.C)
        assert np.array_equal(tab.e, cls.E)
        assert tab.error_order == cls.error_estimator_order and tab.order == cls.order


def _chain():
    bodies = (Body("a", 2.0), Body("b", 1.0))
    elements = (Spring("k1", BodyPoint("a"), TrackPoint(0), 3.0),
                Spring("k2", BodyPoint("b"), BodyPoint("a"), 1.0))
    return System(bodies, elements)


@pytest.mark.parametrize("integrator,order", [("rk23", 3), ("rk45", 5)])
def test_observed_order(integrator, order):
    sys_ = _chain()
    n = sys_.n_dof
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-sys_.Minv @ sys_.K, np.zeros((n, n))]])
    y0 = np.array([1.0, -0.5, 0.0, 0.3])
    T = 4.0
    exact = expm(A * T) @ y0
    errs = []
    hs = [2.0**-4, 2.0**-5, 2.0**-6]  # exact in binary: T/h steps land on T
    for h in hs:
        # fixed steps: huge tolerances accept everything, max_step caps the size
        res = simulate(sys_, Harmonic(0.0, 1.0), Regularized(), t_span=T, q0=y0[:n], v0=y0[n:],
                       integrator=integrator, rtol=1e3, atol=1e3, first_step=h, max_step=h)
        assert res.stats.n_rejected == 0 and res.stats.n_steps == round(T / h)
        y = np.concatenate([res.q[-1], res.v[-1]])
        errs.append(np.max(np.abs(y - exact)))
    observed = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(observed - order) < 0.25), observed
