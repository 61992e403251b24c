"""Tests of the `Exact` treatment (issue 3): event-driven set-valued Coulomb friction.

References are closed forms (the free Coulomb oscillator), the independent scipy event-driven
reference in ``tests/ref_event.py`` (hand-written 2-DOF mode logic), scipy's ``expm``,
invariants (energy, Newton, limits) and convergence of the other treatments -- never numbers
copied from this code's own output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from stickslip import (
    Body, BodyPoint, Damper, Exact, FrictionElement, Harmonic, HarmonicSum, Karnopp, ModelError,
    Regularized, SampledTrack, SolverError, Spring, System, TrackPoint, seed_2dof, simulate,
)
from stickslip.integrate import _linalg as LA
from stickslip.integrate import _poly as PO

from reference import event_2dof as ref_event

SEED_EXC = Harmonic(0.02, 5.0)


# ------------------------------------------------------------------------------------------
# fixtures: runs shared by several tests (module scope keeps the file fast)
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def seed_exact():
    return simulate(seed_2dof(), SEED_EXC, Exact(), t_span=10.0)


@pytest.fixture(scope="module")
def seed_reference():
    return ref_event.solve(ref_event.TwoDof(0.02, 5.0), t_end=10.0)


def coulomb_1dof() -> System:
    return System((Body("m", 1.0),),
                  (Spring("k", BodyPoint("m"), TrackPoint(0), 1.0),
                   FrictionElement("f", BodyPoint("m"), TrackPoint(0), 1.0)))


def grid_rows(res):
    return ~res.is_event


# ------------------------------------------------------------------------------------------
# the matrix exponential
# ------------------------------------------------------------------------------------------
def _expm_long_double(A, s=12, K=40):
    """Reference: Taylor series of A / 2^s in extended precision, squared s times."""
    B = A.astype(np.longdouble) / 2**s
    E = np.eye(len(A), dtype=np.longdouble)
    T = E.copy()
    for k in range(1, K):
        T = T @ B / k
        E = E + T
    for _ in range(s):
        E = E @ E
    return E


@pytest.mark.parametrize("scale", [1e-3, 0.1, 1.0, 5.0, 40.0])
def test_expm_accuracy(scale):
    rng = np.random.default_rng(int(scale * 1000))
    for n in (1, 3, 7, 12):
        A = rng.standard_normal((n, n)) * scale / math.sqrt(n)
        got = LA.expm(A)
        ref = _expm_long_double(A)
        big = float(np.abs(ref).max())
        assert float(np.abs(got - ref).max()) <= 1e-15 * n * math.sqrt(1.0 + scale) * big
        if scale <= 5.0:  # scipy's expm agrees where its own error is small
            sc = scipy.linalg.expm(A)
            assert np.abs(got - sc).max() <= 1e-14 * n * np.abs(sc).max()


def test_expm_of_a_mode_matrix_matches_scipy():
    # a mechanical mode matrix with the generator block (rotation) and the constant
    w = 5.0
    A = np.zeros((5, 5))
    A[0, 1], A[1, 0], A[1, 2], A[2, 3], A[3, 2] = 1.0, -833.0, 3.0, w, -w
    for h in (1e-4, 1e-3, 0.0125, 0.3):
        ref = scipy.linalg.expm(A * h)
        assert np.abs(LA.expm(A * h) - ref).max() <= 1e-13 * np.abs(ref).max()


# ------------------------------------------------------------------------------------------
# root finding inside one cell
# ------------------------------------------------------------------------------------------
def _first_root(coefs, rem=0.0):
    c = np.zeros(PO.KMAX)
    c[:len(coefs)] = coefs
    return PO.first_root(c, 0, len(coefs), rem, np.zeros(160))


@pytest.mark.parametrize("depth", [1e-6, 1e-10, 1e-14])
def test_two_roots_in_one_cell_are_found(depth):
    # f(s) = (s - 0.3)^2 - depth: positive at both ends, two roots 0.3 -+ sqrt(depth) inside
    # the cell (the case scipy#9228 misses); no sample needs to fall between them
    r = _first_root([0.09 - depth, -0.6, 1.0])
    # near a double root the root is ill-conditioned: rounding / f' ~ 1e-17 / 2e-7 of the cell
    assert abs(r - (0.3 - math.sqrt(depth))) <= 1e-15 / math.sqrt(depth) * 1e-2 + 1e-15
    # the same dip staying above zero is no event
    assert _first_root([0.09 + depth, -0.6, 1.0]) == -1.0


def test_first_root_takes_the_first_of_several_sign_changes():
    # three roots in (0, 1): 0.2, 0.5, 0.8 (f(0) > 0, f(1) < 0)
    roots = np.array([0.2, 0.5, 0.8])
    c = -np.poly(roots)[::-1]  # -(s - 0.2)(s - 0.5)(s - 0.8), ascending powers
    assert abs(_first_root(c) - 0.2) <= 1e-15
    # two close pairs before a far root: the first of all
    c = np.poly([0.31, 0.3101, 0.7, 0.7001])[::-1]
    assert abs(_first_root(c) - 0.31) <= 1e-12


def test_first_root_touch_within_rounding_counts():
    # a minimum that touches zero to within the rounding bound rem is a (grazing) root
    r = _first_root([0.25 + 1e-18, -1.0, 1.0], rem=1e-16)
    assert abs(r - 0.5) <= 1e-7
    assert _first_root([0.25 + 1e-6, -1.0, 1.0], rem=1e-16) == -1.0


# ------------------------------------------------------------------------------------------
# closed form: the free Coulomb oscillator
# ------------------------------------------------------------------------------------------
def test_free_coulomb_oscillator_comes_to_rest_exactly():
    res = simulate(coulomb_1dof(), Harmonic(0.0, 1.0), Exact(), t_span=30.0, q0=[12.0],
                   v0=[6.0])
    t_rest = math.atan(6.0 / 13.0) + 7.0 * math.pi
    x_rest = 15.0 - math.sqrt(205.0)
    ev = res.events
    # half-cycles: each reversal is a slip event; it finally sticks
    assert list(ev["kind"]) == ["slip"] * 7 + ["stick"]
    assert abs(ev["t"][-1] - t_rest) <= 1e-9
    k = np.nonzero(res.is_event)[0][-1]
    assert abs(res.q[k, 0] - x_rest) <= 1e-9
    # the reversal points are the closed-form extrema: x = +-(12 - ... ) alternate by 2
    t_rev = math.atan(6.0 / 13.0) + math.pi * np.arange(7)  # x'' + x = -1 with x0-1 = 11 ...
    assert np.abs(ev["t"][:7] - t_rev).max() <= 1e-9
    # stays at rest afterwards: exactly, and no further events
    after = np.arange(res.t.size) >= k
    assert np.all(res.mode[after, 0] == 0)
    assert np.all(res.vrel[after, 0] == 0.0)
    assert np.ptp(res.q[after, 0]) <= 1e-12
    assert res.stats.events_by_kind == {"stick": 1, "slip": 7}
    assert res.energy_balance()["relative"] <= 1e-9


# ------------------------------------------------------------------------------------------
# the seed case against the independent scipy event reference
# ------------------------------------------------------------------------------------------
def test_seed_matches_independent_reference(seed_exact, seed_reference):
    grid, Y, M, events = seed_reference
    res = seed_exact
    g = grid_rows(res)
    assert np.array_equal(res.t[g], grid)
    assert np.abs(res.q[g] - Y[:, :2]).max() <= 1e-9
    assert np.abs(res.v[g] - Y[:, 2:]).max() <= 1e-8
    assert len(events) == res.events.size > 20
    for (t, j, kind), e in zip(events, res.events):
        assert (j, kind) == (int(e["element"]), str(e["kind"]))
        assert abs(t - e["t"]) <= 1e-9
    assert np.array_equal(res.mode[g], M)


def test_seed_invariants(seed_exact):
    res, sys_ = seed_exact, seed_exact.system
    assert res.stats.status == "success" and res.stats.integrator == "expm"
    # energy: input work = kinetic + spring + friction dissipation
    assert res.energy_balance()["relative"] <= 1e-9
    # friction only dissipates (a missed zero crossing would slip against the force)
    assert np.all(np.diff(res.work[:, 1]) >= -1e-12 * res.work[-1, 1])
    assert np.all(res.Ff * res.vrel >= -1e-9)  # W; at a switch vrel is 0 to rounding (1e-17)
    # limits and exact stick
    assert np.all(np.abs(res.Ff) <= sys_.fs_max)
    stuck = res.mode == 0
    assert stuck.any() and np.all(res.vrel[stuck] == 0.0)
    slip = ~stuck
    assert np.all(res.Ff[slip] == (res.mode * sys_.f_kinetic)[slip])
    assert np.all(np.sign(res.vrel[slip & (np.abs(res.vrel) > 1e-12)])
                  == res.mode[slip & (np.abs(res.vrel) > 1e-12)])
    # Newton: M a + K q + Bk u + Wf Ff = 0 (no dampers), at every row
    resid = (res.a @ sys_.M.T + res.q @ sys_.K.T + res.u @ sys_.Bk.T + res.Ff @ sys_.friction.W.T)
    assert np.abs(resid).max() <= 1e-9 * np.abs(res.Ff).max()
    # the rows: the grid, plus two rows (before/after) at every event instant
    g = grid_rows(res)
    assert np.allclose(res.t[g], np.arange(10001) * 1e-3, rtol=0, atol=1e-12)
    ie = np.nonzero(res.is_event)[0]
    assert ie.size % 2 == 0
    assert np.all(res.t[ie[0::2]] == res.t[ie[1::2]])
    assert set(np.unique(res.events["t"])) == set(res.t[ie])
    assert np.all(np.isnan(res.h))
    assert res.stats.n_events == res.events.size
    assert sum(res.stats.events_by_kind.values()) == res.stats.n_events
    assert res.stats.wall_time_s < 0.05


def assert_matches_reference(res, Y, events):
    """States on the output grid within 1e-9 m and 1e-8 m/s of the reference's, and the same
    event sequence (element, kind) at times within 1e-9 s."""
    g = grid_rows(res)
    assert np.abs(res.q[g] - Y[:, :2]).max() <= 1e-9
    assert np.abs(res.v[g] - Y[:, 2:]).max() <= 1e-8
    assert [(j, k) for _, j, k in events] == [(int(e["element"]), str(e["kind"]))
                                              for e in res.events]
    assert max(abs(a[0] - b["t"]) for a, b in zip(events, res.events)) <= 1e-9


def test_high_frequency_matches_reference():
    # omega = 100 rad/s (the seed's upper end): the track is the fastest mode, cells follow it
    res = simulate(seed_2dof(), Harmonic(0.02, 100.0), Exact(), t_span=1.5)
    grid, Y, M, events = ref_event.solve(ref_event.TwoDof(0.02, 100.0), t_end=1.5)
    assert_matches_reference(res, Y, events)


def test_seed_result_exports(seed_exact):
    df = seed_exact.to_dataframe()
    assert len(df) == seed_exact.t.size and df["h"].isna().all()
    summ = seed_exact.summary()
    assert summ["n_events"] == seed_exact.events.size
    assert summ["events_by_kind"]["stick"] + summ["events_by_kind"]["slip"] == summ["n_events"]
    assert summ["propagation"] == "expm" and len(summ["events"]) == summ["n_events"]
    assert 0.0 < summ["stick_fraction"]["primary"] < 1.0
    assert summ["n_rejected"] == 0 and summ["integrator"] == "expm"


def test_kinetic_below_static_matches_reference():
    sys_ = seed_2dof(f_slip1=3500.0, f_slip2=4000.0)
    res = simulate(sys_, SEED_EXC, Exact(), t_span=4.0)
    grid, Y, M, events = ref_event.solve(
        ref_event.TwoDof(0.02, 5.0, fk1=3500.0, fk2=4000.0), t_end=4.0)
    assert_matches_reference(res, Y, events)
    # stuck forces up to fs_max, slip forces at f_kinetic
    assert np.all(np.abs(res.Ff) <= sys_.fs_max)
    assert np.any(np.abs(res.Ff[res.mode == 0]) > 4000.0)
    assert res.energy_balance()["relative"] <= 1e-9


def test_with_dampers_energy_and_numerical_agreement():
    sys_ = seed_2dof(c1=2000.0, c2=5000.0)
    ex = simulate(sys_, SEED_EXC, Exact(), t_span=3.0)
    nu = simulate(sys_, SEED_EXC, Exact("numerical"), t_span=3.0, rtol=1e-11, atol=1e-13)
    assert ex.energy_balance()["relative"] <= 1e-9
    assert ex.work[-1, 2] > 0.0
    g1, g2 = grid_rows(ex), grid_rows(nu)
    assert np.abs(ex.q[g1] - nu.q[g2]).max() <= 1e-10
    assert ex.events.size == nu.events.size
    assert np.abs(ex.events["t"] - nu.events["t"]).max() <= 1e-8


# ------------------------------------------------------------------------------------------
# the other treatments converge to Exact
# ------------------------------------------------------------------------------------------
def _max_err(res, exact):
    """Largest |q - q_exact| at the run's own times, Exact there by cubic Hermite
    interpolation of its 1 ms rows (an event is a row pair: no interval straddles one; the
    interpolation error, ~h^4 w^4 A / 384, is ~1e-10 m -- linear interpolation of the run's
    steps instead would floor the errors at ~1e-6 m)."""
    t, q, v = exact.t, exact.q, exact.v
    i = np.clip(np.searchsorted(t, res.t, side="right") - 1, 0, t.size - 2)
    h = (t[i + 1] - t[i])[:, None]
    s = ((res.t - t[i]) / h[:, 0])[:, None]
    qe = ((2 * s**3 - 3 * s**2 + 1) * q[i] + (s**3 - 2 * s**2 + s) * h * v[i]
          + (-2 * s**3 + 3 * s**2) * q[i + 1] + (s**3 - s**2) * h * v[i + 1])
    return float(np.abs(res.q - qe).max())


def test_karnopp_converges_to_exact_proportionally_to_eta(seed_exact):
    errs = [_max_err(simulate(seed_2dof(), SEED_EXC, Karnopp(eta), t_span=10.0,
                              integrator="rk45", rtol=1e-10, atol=1e-12), seed_exact)
            for eta in (1e-4, 1e-5, 1e-6)]
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 7.0 < r1 < 14.0 and 7.0 < r2 < 14.0, errs  # 10x per decade of eta
    assert errs[2] < 1e-6  # (6.8e-7 measured; 1.2e-6 with the seed's rule alone)


def test_karnopp_velocity_leaves_the_band_edge():
    """A relative velocity that enters the band is drawn to its inner half, instead of staying
    at the band's edge where rounding crosses the discontinuity every step (found by
    `benchmarks/fuzz.py`: 10^7 steps for 0.7 s of this one-mass case at eta = 1e-4)."""
    from property_checks import structure, track

    sy = structure(6010909, 1, 1, False, True, 1.0, True)
    exc, _ = track(6010909, "harmonic")
    ex = simulate(sy, exc, Exact(), t_span=1.0)
    assert [e[2] for e in ex.events] == ["stick"]  # slips from rest, sticks for good
    t_stick = ex.events[0][0]
    for eta in (1e-4, 1e-6):
        r = simulate(sy, exc, Karnopp(eta), t_span=1.0, rtol=1e-10, atol=1e-12,
                     max_steps=200_000)
        assert r.stats.n_steps < 30_000, r.stats.n_steps  # (12 345 and 12 391 measured)
        # off the edge: drawn to the inner half at the rate (16 /s here)
        late = r.t > t_stick + 0.5
        assert np.abs(r.vrel[late, 0]).max() < 0.51 * eta
        assert _max_err(r, ex) < eta  # (0.53 eta measured: proportional to it)


def test_regularized_converges_to_exact(seed_exact):
    errs = [_max_err(simulate(seed_2dof(), SEED_EXC, Regularized(C), t_span=10.0,
                              integrator="rk45", rtol=1e-10, atol=1e-12), seed_exact)
            for C in (9e3, 9e4)]
    assert 3.0 < errs[0] / errs[1] < 30.0, errs  # roughly proportional to 1 / C
    assert errs[1] < 2e-5


# ------------------------------------------------------------------------------------------
# stick cases, simultaneous switches
# ------------------------------------------------------------------------------------------
def test_fully_stuck_moves_rigidly_with_the_track():
    # m1 A w^2 = 150 N << FsMax: after the initial slip (bodies at rest, track moving) the
    # whole suspension moves with the track
    res = simulate(seed_2dof(), Harmonic(0.002, 5.0), Exact(), t_span=10.0)
    assert list(res.events["kind"]) == ["stick"]
    after = np.arange(res.t.size) >= np.nonzero(res.is_event)[0][-1]  # from the switch on
    assert np.all(res.mode[after] == 0) and np.all(res.vrel[after] == 0.0)
    d1 = res.q[after, 0] - res.u[after, 0]
    d2 = res.q[after, 1] - res.q[after, 0]
    assert np.ptp(d1) <= 1e-12 and np.ptp(d2) <= 1e-12
    assert np.abs(res.v[after, 0] - res.du[after, 0]).max() <= 1e-12
    assert np.abs(res.v[after, 1] - res.du[after, 0]).max() <= 1e-12
    # the stick forces are the consistent ones (both stuck: Ff1 = -Fel1 - (m1+m2) x'')
    fel = res.Fel[after]
    xdd = -0.002 * 25.0 * np.sin(5.0 * res.t[after])
    assert np.abs(res.Ff[after, 0] - (-fel[:, 0] - 13000.0 * xdd)).max() <= 1e-6
    assert np.abs(res.Ff[after, 1] - (-fel[:, 1] - 10000.0 * xdd)).max() <= 1e-6


def _slip_slip_backwards(yT, T):
    """Initial state that reaches ``(yT, v = 0)`` at time T with both stages slipping
    positively (zero input), by integrating the slip+/slip+ dynamics backwards (scipy expm)."""
    p = ref_event.SEED
    m1, m2, k1, k2 = p["m1"], p["m2"], p["k1"], p["k2"]
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0], A[2, 1], A[2, 4] = (-k1 - k2) / m1, k2 / m1, (-p["fk1"] + p["fk2"]) / m1
    A[3, 0], A[3, 1], A[3, 4] = k2 / m2, -k2 / m2, -p["fk2"] / m2
    sT = np.array([yT[0], yT[1], 0.0, 0.0, 1.0])
    s0 = scipy.linalg.expm(-A * T) @ sT
    step = scipy.linalg.expm(A * (T / 400))
    ss = [s0]
    for _ in range(399):
        ss.append(step @ ss[-1])
    ss = np.array(ss)
    assert np.all(ss[:, 2] > 0) and np.all(ss[:, 3] - ss[:, 2] > 0)  # both slip + until T
    return s0[:2], s0[2:4]


@pytest.mark.parametrize("yT", [(0.001, 0.0015), (0.003, 0.0054)])
def test_simultaneous_stop_of_both_stages(yT):
    T = 0.02
    q0, v0 = _slip_slip_backwards(yT, T)
    res = simulate(seed_2dof(), Harmonic(0.0, 5.0), Exact(), t_span=0.1, q0=q0, v0=v0)
    first = res.events[:2]
    assert set(first["element"]) == {0, 1}
    assert np.all(np.abs(first["t"] - T) <= 1e-12)
    assert first["t"][0] == first["t"][1]  # one instant, one joint mode selection
    # the joint decision: enumerated by hand in the reference (Newton, both at rest)
    expected = ref_event.TwoDof(0.0, 5.0).select(T, np.array([*yT, 0.0, 0.0]), {}, {})
    k = np.nonzero(res.is_event)[0][1]  # the row after the switch
    assert tuple(res.mode[k]) == expected
    if expected == (0, 0):  # both stick and stay stuck: zero input, forces within limits
        assert res.events.size == 2
        after = np.arange(res.t.size) >= k
        assert np.abs(res.q[after] - np.array(yT)).max() <= 1e-12
        assert np.all(res.vrel[after] == 0.0)
    assert res.energy_balance()["relative"] <= 1e-9


def test_symmetric_structure_switches_pairwise():
    # two identical stages hanging from one body (mirror symmetry): every event of one is an
    # event of the other at the same instant, and the Delassus matrix couples them
    bodies = (Body("a", 100.0), Body("b", 300.0), Body("c", 100.0))
    elems = (Spring("kb", BodyPoint("b"), TrackPoint(0), 4e5),
             Spring("ka", BodyPoint("a"), BodyPoint("b"), 1e5),
             Spring("kc", BodyPoint("c"), BodyPoint("b"), 1e5),
             FrictionElement("fa", BodyPoint("a"), BodyPoint("b"), 800.0),
             FrictionElement("fc", BodyPoint("c"), BodyPoint("b"), 800.0))
    sys_ = System(bodies, elems)
    assert sys_.G[0, 1] != 0.0
    res = simulate(sys_, Harmonic(0.01, 20.0), Exact(), t_span=2.0)
    ev = res.events
    assert ev.size >= 10 and ev.size % 2 == 0
    assert np.all(ev["t"][0::2] == ev["t"][1::2])
    assert np.all(ev["kind"][0::2] == ev["kind"][1::2])
    assert np.abs(res.q[:, 0] - res.q[:, 2]).max() <= 1e-12
    assert res.energy_balance()["relative"] <= 1e-9


# ------------------------------------------------------------------------------------------
# numerical propagation
# ------------------------------------------------------------------------------------------
def test_sampled_track_closed_form_and_numerical_agree_with_the_harmonic(seed_exact):
    tt = np.arange(-0.5, 10.5, 5e-4)  # sampled from before t0 (the spline holds before it)
    track = SampledTrack(tt, 0.02 * np.sin(5.0 * tt))
    g2 = grid_rows(seed_exact)
    # the spline is a piecewise cubic: propagated in closed form (its knots are not events)
    cf = simulate(seed_2dof(), track, Exact(), t_span=10.0)
    assert cf.stats.integrator == "expm" and cf.settings["propagation"] == "expm"
    assert cf.events.size == seed_exact.events.size
    assert list(cf.events["kind"]) == list(seed_exact.events["kind"])
    g1 = grid_rows(cf)
    # the spline differs from the sine by ~1e-15 m (h^4 w^4 A / 384) but its curvature by
    # ~3e-7 m/s^2 (h^2 w^4 A / 12), which moves the stick forces by ~1e-3 N and a breakaway
    # by up to 1e-7 s: the same solution to those limits
    assert np.abs(cf.q[g1] - seed_exact.q[g2]).max() <= 1e-10
    assert np.abs(cf.events["t"] - seed_exact.events["t"]).max() <= 1e-6
    assert cf.energy_balance()["relative"] <= 1e-9
    res = simulate(seed_2dof(), track, Exact("numerical"), t_span=10.0, rtol=1e-11, atol=1e-13)
    assert res.stats.integrator == "dop853" and res.settings["propagation"] == "numerical"
    g1 = grid_rows(res)
    assert np.abs(res.q[g1] - seed_exact.q[g2]).max() <= 1e-8
    assert np.abs(res.v[g1] - seed_exact.v[g2]).max() <= 1e-7
    assert res.events.size == seed_exact.events.size
    assert list(res.events["kind"]) == list(seed_exact.events["kind"])
    assert np.abs(res.events["t"] - seed_exact.events["t"]).max() <= 1e-6
    assert np.all(res.vrel[res.mode == 0] == 0.0)
    assert res.energy_balance()["relative"] <= 1e-6


def test_harmonic_sum_with_delays_expm_vs_numerical():
    # a pitching bogie on two wheelsets (input delay) under a two-harmonic track
    bodies = (Body("bogie", 3000.0, pitch_inertia=2000.0),)
    f, r_ = BodyPoint("bogie", 1.25), BodyPoint("bogie", -1.25)
    elems = (Spring("kf", f, TrackPoint(0), 2.5e6), Spring("kr", r_, TrackPoint(1), 2.5e6),
             FrictionElement("ff", f, TrackPoint(0), 3000.0),
             FrictionElement("fr", r_, TrackPoint(1), 3000.0, 2500.0),
             Damper("cf", f, TrackPoint(0), 3000.0))
    sys_ = System(bodies, elems, input_delays=(0.0, 0.06))
    exc = HarmonicSum((Harmonic(0.01, 7.0), Harmonic(0.003, 23.0, 0.4)))
    ex = simulate(sys_, exc, Exact(), t_span=3.0)
    nu = simulate(sys_, exc, Exact("numerical"), t_span=3.0, rtol=1e-11, atol=1e-13)
    assert ex.events.size > 10 and ex.events.size == nu.events.size
    g1, g2 = grid_rows(ex), grid_rows(nu)
    assert np.abs(ex.q[g1] - nu.q[g2]).max() <= 1e-10
    assert np.abs(ex.events["t"] - nu.events["t"]).max() <= 1e-8
    assert ex.energy_balance()["relative"] <= 1e-9
    assert np.abs(ex.u[:, 1] - exc.displacement(ex.t - 0.06)).max() <= 1e-15


def test_larger_structure_expm_vs_numerical():
    # six bodies in a chain, seven friction elements (one spanning three bodies, with
    # f_kinetic < fs_max), dampers: up to 3^7 modes, more than the kernel's mode cache holds
    rng = np.random.default_rng(7)
    bodies = tuple(Body(f"b{i}", float(rng.uniform(200, 2000))) for i in range(6))
    el = []
    for i in range(6):
        P, Q = BodyPoint(f"b{i}"), (TrackPoint(0) if i == 0 else BodyPoint(f"b{i - 1}"))
        el += [Spring(f"k{i}", P, Q, float(rng.uniform(1e5, 1e6))),
               FrictionElement(f"f{i}", P, Q, float(rng.uniform(300, 2000))),
               Damper(f"c{i}", P, Q, float(rng.uniform(10, 500)))]
    el.append(FrictionElement("fx", BodyPoint("b5"), BodyPoint("b2"), 500.0, 400.0))
    sys_ = System(bodies, tuple(el))
    exc = HarmonicSum((Harmonic(0.01, 6.0), Harmonic(0.004, 17.0, 1.0)))
    ex = simulate(sys_, exc, Exact(), t_span=5.0)
    nu = simulate(sys_, exc, Exact("numerical"), t_span=5.0, rtol=1e-12, atol=1e-14)
    assert ex.events.size > 50 and ex.events.size == nu.events.size
    assert list(ex.events["kind"]) == list(nu.events["kind"])
    assert np.abs(ex.events["t"] - nu.events["t"]).max() <= 1e-9
    g1, g2 = grid_rows(ex), grid_rows(nu)
    assert np.abs(ex.q[g1] - nu.q[g2]).max() <= 1e-11
    assert len({tuple(m_) for m_ in ex.mode}) > 5
    assert ex.energy_balance()["relative"] <= 1e-9
    assert np.all(np.abs(ex.Ff) <= sys_.fs_max)
    assert np.all(ex.vrel[ex.mode == 0] == 0.0)


def test_grid_options():
    sys_ = seed_2dof()
    fine = simulate(sys_, SEED_EXC, Exact(), t_span=(0.5, 2.5))
    coarse = simulate(sys_, SEED_EXC, Exact(dt_out=0.1), t_span=(0.5, 2.5))  # cells < dt_out
    odd = simulate(sys_, SEED_EXC, Exact(dt_out=1e-3), t_span=(0.5, 2.5005))
    gf, gc = grid_rows(fine), grid_rows(coarse)
    assert coarse.t[gc].size == 21 and odd.t[-1] == 2.5005
    sel = np.isin(np.round(fine.t[gf], 9), np.round(coarse.t[gc], 9))
    assert np.abs(fine.q[gf][sel] - coarse.q[gc]).max() <= 1e-12
    assert fine.events.size == coarse.events.size == odd.events.size > 5
    assert np.abs(fine.events["t"] - coarse.events["t"]).max() <= 1e-12
    assert np.all(fine.events["kind"] == coarse.events["kind"])


def test_a_run_does_not_depend_on_the_runs_before():
    """The per-mode caches' memory is kept between runs (`exact.workspace`, per thread and
    shape) and emptied at each start: a run's result is bit for bit that of a run in a fresh
    thread, whatever ran before -- other shapes, more modes than this run visits, numerical
    propagation, shapes beyond the number kept (evicted and made again)."""
    import threading

    from builders import chain
    from stickslip.integrate import exact as EX
    from stickslip.seed.laws import seed_dampers

    runs = {
        "seed": lambda: simulate(seed_2dof(), SEED_EXC, Exact(), t_span=3.0),
        "seed_norec": lambda: simulate(seed_2dof(), SEED_EXC, Exact(), t_span=3.0,
                                       record=False),
        # the seed's shape, other particular solutions and other friction levels
        "seed_other": lambda: simulate(seed_dampers(f_kinetic=2000.0), Harmonic(0.015, 7.0),
                                       Exact(), t_span=3.0),
        "chain": lambda: simulate(chain(4), Harmonic(0.01, 12.0), Exact(), t_span=1.0),
        "numerical": lambda: simulate(seed_2dof(), SEED_EXC, Exact("numerical"), t_span=1.0),
        "sampled": lambda: simulate(seed_2dof(), SampledTrack(
            np.linspace(-0.1, 3.1, 321), 0.02 * np.sin(5.0 * np.linspace(-0.1, 3.1, 321))),
            Exact(), t_span=3.0),
    }

    def arrays(r):
        return (r.t, r.q, r.v, r.Ff, r.mode, r.events["t"])

    fresh = {}

    def in_fresh_thread(name):
        th = threading.Thread(target=lambda: fresh.__setitem__(name, arrays(runs[name]())))
        th.start()
        th.join()

    for name in runs:
        in_fresh_thread(name)
    assert len(runs) > EX.WORKSPACES
    order = ["chain", "seed", "numerical", "seed_norec", "sampled", "seed", "seed_other", "seed",
             "chain", "seed_other"]
    for name in order:
        got = arrays(runs[name]())
        for a, b in zip(got, fresh[name]):
            assert a.shape == b.shape and np.array_equal(a, b), name
    assert len(EX._LOCAL.spaces) <= EX.WORKSPACES


# ------------------------------------------------------------------------------------------
# errors
# ------------------------------------------------------------------------------------------
def test_propagation_names():
    # the closed form ("expm") covers harmonic and piecewise-polynomial inputs alike
    tt = np.linspace(0, 1, 11)
    res = simulate(seed_2dof(), SampledTrack(tt, 0.01 * tt), Exact("expm"), t_span=1.0)
    assert res.stats.integrator == "expm" and res.stats.success
    with pytest.raises(ModelError, match="`propagation`"):
        Exact("fast")


def test_max_events_raises_with_partial_result():
    with pytest.raises(SolverError, match="max_events") as err:
        simulate(seed_2dof(), SEED_EXC, Exact(max_events=5), t_span=10.0)
    assert err.value.status == "max_events"
    part = err.value.result
    assert part.events.size == 5 and part.t[-1] < 10.0
    res = simulate(seed_2dof(), SEED_EXC, Exact(max_events=5), t_span=10.0,
                   raise_on_failure=False)
    assert res.stats.status == "max_events" and not res.stats.success


def test_max_steps():
    res = simulate(seed_2dof(), SEED_EXC, Exact(), t_span=10.0, max_steps=10,
                   raise_on_failure=False)
    assert res.stats.status == "max_steps" and res.stats.n_steps == 10


def test_chattering_detector():
    # Coulomb friction on this linear structure cannot chatter (G is positive definite, the
    # box problem has a unique solution); the detector is exercised with a tight window: more
    # than 2 mode selections in a row, each within 0.2 s of the previous, count as Zeno here
    with pytest.raises(SolverError, match="Zeno") as err:
        simulate(seed_2dof(), SEED_EXC, Exact(max_chatter=2, chatter_window=0.05), t_span=10.0)
    assert err.value.status == "chattering"
    assert err.value.result is not None and err.value.result.t[-1] < 10.0
    with pytest.raises(ModelError, match="`max_chatter`"):
        Exact(max_chatter=0)


def test_seed_does_not_chatter(seed_exact):
    # static = kinetic: a breakaway starts with g = g' = 0; the restart must not re-fire
    t = seed_exact.events["t"]
    assert np.all(np.diff(np.unique(t)) > 1e-6)
    assert seed_exact.stats.events_by_kind["stick"] <= seed_exact.events.size


def test_each_propagator_compiles_alone():
    # the event loop's propagator is picked by the type of `tab` when the loop compiles (None:
    # the closed form, `solve_closed`; a tableau: DOP853, `solve_numerical`), so neither
    # entry point types the other's propagator or mode data
    import inspect

    from numba import types

    from stickslip.integrate import _exact_loop as EL

    def pick(typer, tab):
        names = inspect.signature(typer).parameters
        return typer(**{k: (tab if k == "tab" else types.float64) for k in names})

    tableau = types.UniTuple(types.float64[:], 2)
    closed, numerical = pick(EL._advance_for, types.none), pick(EL._advance_for, tableau)
    assert "CL" in closed.__code__.co_names and "NU" not in closed.__code__.co_names
    assert "NU" in numerical.__code__.co_names and "CL" not in numerical.__code__.co_names
    for typer, builder in ((EL._mode_data_for, "mode_closed"),
                           (EL._mode_propagators_for, "mode_level2")):
        closed, numerical = pick(typer, types.none), pick(typer, tableau)
        assert builder in closed.__code__.co_names
        assert builder not in numerical.__code__.co_names
        assert numerical(*[None] * len(inspect.signature(numerical).parameters)) is None
    assert pick(EL._numerical_work_for, types.none)(1, 1, None, 1) is None
    assert "new_workspace" in pick(EL._numerical_work_for, tableau).__code__.co_names
