"""The work integrals of an exact run: the Gauss-Legendre rules `exact_works` chooses from, and
the energy balance they close wherever the choice falls."""

import math

import numpy as np
import pytest

from stickslip import Exact, Harmonic, seed_2dof, simulate
from stickslip.integrate._exact_rows import GAUSS_POINTS, gauss_rules


@pytest.mark.parametrize("a, h", [(1.0, 0.3), (40.0, 1e-3), (300.0, 1e-3), (1.0, 1.0)])
def test_each_rule_errs_by_no_more_than_its_remainder_bound(a, h):
    """An n-point rule on [t, t + h] integrates cos(a s + phi) within c_n h^(2n+1) a^(2n)
    (``max|f^(2n)| = a^(2n)``) of the closed form (sin(a (t + h) + phi) - sin(a t + phi)) / a,
    plus rounding (of the sum, ~h, and of the closed form's two sines, ~2 / a)."""
    x, w, n, c = gauss_rules()
    assert tuple(n) == GAUSS_POINTS
    t, phi = 0.0, 0.4  # (small arguments: the sines of large ones round by eps |a t|)
    exact = (math.sin(a * (t + h) + phi) - math.sin(a * t + phi)) / a
    for i in range(n.size):
        nodes = t + 0.5 * h * (x[i, :n[i]] + 1.0)
        approx = 0.5 * h * np.sum(w[i, :n[i]] * np.cos(a * nodes + phi))
        bound = c[i] * h ** (2 * n[i] + 1) * a ** (2 * n[i]) + 8 * np.finfo(float).eps * (h + 2 / a)
        assert abs(approx - exact) <= bound
        # the bound is not loose by orders of magnitude where it is above rounding
        if bound > 1e-9 * h:
            assert abs(approx - exact) >= 1e-3 * bound


def test_remainder_constants_are_the_classical_ones():
    """c_n = (n!)^4 / ((2n + 1) ((2n)!)^3): 1/24 for the midpoint rule (n = 1) and 1/4320 for
    two points, here checked on the listed rules against the closed form of the n-point error
    of t^(2n) on [0, 1] (its 2n-th derivative is (2n)!)."""
    x, w, n, c = gauss_rules()
    for i in range(n.size):
        k = 2 * int(n[i])
        nodes = 0.5 * (x[i, :n[i]] + 1.0)
        err = 1.0 / (k + 1) - 0.5 * np.sum(w[i, :n[i]] * nodes ** k)
        assert err == pytest.approx(c[i] * math.factorial(k), rel=1e-6)


@pytest.mark.parametrize("omega", [5.0, 60.0, 300.0])
@pytest.mark.parametrize("dt_out", [1e-3, 1e-2])
def test_energy_balance_closes_to_rounding_whichever_rule_is_chosen(omega, dt_out):
    """Slow and fast harmonics, fine and coarse rows: each row interval's pieces get a rule
    with fewer or more points; the balance closes to rounding in every case (a rule too
    short for its piece would leave ~1e-10)."""
    res = simulate(seed_2dof(), Harmonic(0.02 * min(1.0, 5.0 / omega) ** 0.5, omega),
                   Exact(dt_out=dt_out), t_span=3.0)
    assert res.stats.n_events > 20
    assert res.energy_balance()["relative"] <= 1e-12
