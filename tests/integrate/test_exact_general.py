"""`Exact` on any structure, input and output grid (issue 13).

References: an independent event-driven solver written in the tests (scipy DOP853 with terminal
events and brute-force mode enumeration, ``tests/reference/event_general.py``), closed forms
derived here, scipy's matrix exponential of the input-augmented system, physical equivalences
(parallel Coulomb elements act as one with the summed limit), and agreement between the two
propagators and the other treatments -- never numbers taken from this code's output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from stickslip import (
    Body, BodyPoint, Damper, Exact, FrictionElement, Harmonic, HarmonicSum, Karnopp, ModelError,
    Regularized, SampledTrack, Spring, System, TrackPoint, seed_2dof, simulate,
)

from builders import chain, random_structure, track_harmonics
from reference.event_general import Reference


def harmonic_track(exc, delays):
    d = np.asarray(delays, float)

    def track(t):
        tt = t - d
        return exc.displacement(tt), exc.velocity(tt), exc.acceleration(tt)

    return track


def spline_track(ts, xs, delays):
    """scipy's not-a-knot spline of the samples, holding its end values outside them."""
    cs = CubicSpline(ts, xs)
    d1, d2 = cs.derivative(), cs.derivative(2)
    d = np.asarray(delays, float)

    def track(t):
        tt = np.clip(t - d, ts[0], ts[-1])
        inside = (t - d >= ts[0]) & (t - d <= ts[-1])
        return cs(tt), np.where(inside, d1(tt), 0.0), np.where(inside, d2(tt), 0.0)

    return track


def no_jumps(res):
    """No velocity was reset at an event beyond rounding (a missed event shows as a jump)."""
    return res.settings["counters"]["max_projection"] <= 1e-12


# ------------------------------------------------------------------------------------------
# random structures against the independent reference
# ------------------------------------------------------------------------------------------
CASES = [  # (seed, input, kinetic / static)
    (0, "harmonic", 1.0), (4, "harmonic", 1.0), (1, "harmonic", 0.7), (5, "harmonic", 0.7),
    (2, "spline", 1.0), (7, "spline", 0.8),
]


@pytest.mark.parametrize("seed, kind, kr", CASES)
def test_random_structures_match_independent_reference(seed, kind, kr):
    rng = np.random.default_rng(seed)
    nb = int(rng.integers(2, 5))
    nf = int(rng.integers(4, min(8, 2 * nb) + 1))
    sys_ = random_structure(rng, n_bodies=nb, n_friction=nf, kinetic_ratio=kr)
    w = float(rng.uniform(4, 12))
    T = 0.6
    if kind == "spline":
        ts = np.arange(-0.2, 0.9, 0.01)
        xs = 0.01 * np.sin(w * ts) + 0.003 * np.sin(2.7 * w * ts + 1)
        exc, track = SampledTrack(ts, xs), spline_track(ts, xs, sys_.input_delays)
    else:
        exc = Harmonic(0.01, w, float(rng.uniform(0, 6)))
        track = harmonic_track(exc, sys_.input_delays)
    res = simulate(sys_, exc, Exact(), t_span=T)
    grid = res.t[~res.is_event]
    Y, ref_events = Reference.of(sys_, track).solve(
        np.zeros(2 * sys_.n_dof), T, grid, max_step=0.01 / max(sys_.omega_max, w))
    ours = [(float(e["t"]), int(e["element"]), str(e["kind"])) for e in res.events if e["t"] > 0]
    theirs = [e for e in ref_events if e[0] > 0]
    assert len(ours) >= 10  # a run with stick-slip in it
    assert [e[1:] for e in ours] == [e[1:] for e in theirs]
    assert max(abs(a[0] - b[0]) for a, b in zip(ours, theirs)) <= 1e-8
    assert np.abs(Y[:, :sys_.n_dof] - res.q[~res.is_event]).max() <= 1e-9
    assert no_jumps(res)
    assert res.energy_balance()["relative"] <= 1e-9


# ------------------------------------------------------------------------------------------
# the missed-event class: a breakaway that re-sticks within 100 us
# ------------------------------------------------------------------------------------------
def _micro_slip(kinetic_ratio):
    """One mass on a spring and a friction element to the track ``u = A sin(w t + phi)``; its
    stick force ``-k d0 + m A w^2 sin(w t + phi)`` peaks ``eps`` above the limit, so it slips
    for about ``3 sqrt(eps / c)`` (``c = m A w^4 / 2``) and re-sticks. Returns the system, the
    input, the initial state and the event times from the closed form of the slip."""
    m, k, fs, w = 1.0, 1e6, 1.0, 500.0
    A = 2.5 * fs / (m * w * w)
    c = m * A * w ** 4 / 2
    delta = 25e-6
    eps = c * delta ** 2
    d0 = (m * A * w * w - fs - eps) / k
    phi = math.asin(k * d0 / (m * A * w * w))  # stick force zero at t = 0
    fk = fs * kinetic_ratio
    sys_ = System((Body("m", m),), (Spring("k", BodyPoint("m"), TrackPoint(0), k),
                                    FrictionElement("f", BodyPoint("m"), TrackPoint(0), fs, fk)))
    exc = Harmonic(A, w, phi)
    q0, v0 = [A * math.sin(phi) + d0], [A * w * math.cos(phi)]
    # breakaway: sin(w t1 + phi) = (fs + k d0) / (m A w^2) = 1 - eps / (m A w^2), written as
    # w t1 + phi = pi/2 - theta with 1 - cos(theta) = 2 sin^2(theta / 2) (no cancellation)
    theta = 2.0 * math.asin(math.sqrt(eps / (2.0 * m * A * w * w)))
    t1 = (math.pi / 2 - theta - phi) / w
    # slipping (+1): d'' = -(k/m) d - fk/m + A w^2 sin(w t + phi), d(t1) = d0, d'(t1) = 0
    wn = math.sqrt(k / m)
    P = A * w * w / (wn * wn - w * w)

    def vrel(t):
        tau = t - t1
        dp1 = P * w * math.cos(w * t1 + phi)
        C1 = d0 - (-fk / k + P * math.sin(w * t1 + phi))
        C2 = -dp1 / wn
        return (-C1 * wn * math.sin(wn * tau) + C2 * wn * math.cos(wn * tau)
                + P * w * math.cos(w * t + phi))

    t3 = brentq(vrel, t1 + delta, t1 + 8 * delta, xtol=1e-18, rtol=4 * np.finfo(float).eps)
    return sys_, exc, q0, v0, t1, t3, vrel


@pytest.mark.parametrize("kinetic_ratio", [1.0, 1.0 - 1e-5])
def test_breakaway_that_resticks_within_100_us_is_found_on_any_grid(kinetic_ratio):
    sys_, exc, q0, v0, t1, t3, vrel = _micro_slip(kinetic_ratio)
    assert t3 - t1 < 100e-6
    peak = max(vrel(t1 + s * (t3 - t1)) for s in np.linspace(0.05, 0.95, 19))
    assert 0 < peak < 1e-7  # a slip far below any practical velocity threshold
    runs = [simulate(sys_, exc, Exact(dt_out=dt), t_span=4e-3, q0=q0, v0=v0)
            for dt in (1e-3, 1e-4, 1e-5)]
    for res in runs:
        ev = res.events
        assert list(ev["kind"]) == ["slip", "stick"], ev
        assert abs(ev["t"][0] - t1) <= 1e-12 and abs(ev["t"][1] - t3) <= 1e-11
        assert no_jumps(res)
        # the slip force only while slipping forward: friction never feeds energy in
        slipping = res.mode[:, 0] != 0
        assert np.all(res.vrel[slipping, 0] >= -1e-15)
        assert np.all(np.abs(res.Ff[:, 0]) <= sys_.fs_max[0] * (1 + 1e-12))
    # the same motion on every grid: the rows they share agree to rounding
    base = runs[0]
    for res in runs[1:]:
        for t, q in zip(base.t[~base.is_event], base.q[~base.is_event]):
            k = np.flatnonzero(np.isclose(res.t, t, rtol=0, atol=1e-15) & ~res.is_event)
            assert k.size == 1 and abs(res.q[k[0], 0] - q[0]) <= 1e-12


# ------------------------------------------------------------------------------------------
# closed-form particular solutions against the augmented matrix exponential
# ------------------------------------------------------------------------------------------
def _augmented(sys_, exc, T, dt):
    """States on the grid by scipy's expm of the state augmented with [sin, cos] of each
    harmonic (all channels, delays folded into the phases): exact for any spectrum, resonance
    and zero eigenvalues included."""
    n = sys_.n_dof
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -sys_.Minv @ sys_.K
    A[n:, n:] = -sys_.Minv @ sys_.D
    terms = exc.terms if isinstance(exc, HarmonicSum) else (exc,)
    N = len(terms)
    Aa = np.zeros((2 * n + 2 * N, 2 * n + 2 * N))
    Aa[:2 * n, :2 * n] = A
    for k, h in enumerate(terms):
        a, w = h.amplitude, h.omega
        ph = np.array([h.phase - w * tau for tau in sys_.input_delays])
        # u_c = a sin(w t + ph_c) = a cos ph_c S + a sin ph_c C, S = sin w t, C = cos w t
        uS, uC = a * np.cos(ph), a * np.sin(ph)
        duS, duC = -a * w * np.sin(ph), a * w * np.cos(ph)
        col = 2 * n + 2 * k
        Aa[n:2 * n, col] = -sys_.Minv @ (sys_.Bk @ uS + sys_.Bc @ duS)
        Aa[n:2 * n, col + 1] = -sys_.Minv @ (sys_.Bk @ uC + sys_.Bc @ duC)
        Aa[col, col + 1] = w  # S' = w C
        Aa[col + 1, col] = -w  # C' = -w S
    x0 = np.zeros(2 * n + 2 * N)
    x0[2 * n + 1::2] = 1.0  # S(0) = 0, C(0) = 1
    E = scipy.linalg.expm(Aa * dt)
    out, x = [], x0
    for _ in range(int(round(T / dt)) + 1):
        out.append(x[:n])
        x = E @ x
    return np.array(out)


def _two_bodies(free_second):
    a = Body("a", 100.0, 50.0)
    b = Body("b", 50.0)
    el = [Spring("k1", BodyPoint("a", 1.0), TrackPoint(0), 1e5),
          Spring("k2", BodyPoint("a", -1.0), TrackPoint(1), 1.5e5)]
    if free_second:  # b hangs on a damper only: a free rigid-body motion (zero eigenvalue)
        el.append(Damper("c", BodyPoint("b"), BodyPoint("a", 0.3), 400.0))
    else:
        el.append(Spring("k3", BodyPoint("b"), BodyPoint("a", 0.3), 4e4))
    return System((a, b), tuple(el), input_delays=(0.0, 0.02))


@pytest.mark.parametrize("case", ["generic", "resonant", "zero-eigenvalue"])
def test_harmonic_particular_solutions_match_augmented_expm(case):
    sys_ = _two_bodies(free_second=case == "zero-eigenvalue")
    lam = np.linalg.eigvals(sys_.Minv @ sys_.K)
    wn = float(np.sqrt(np.sort(lam.real)[-1]))
    w3 = wn if case == "resonant" else 23.0  # exactly at a natural frequency (undamped)
    exc = HarmonicSum((Harmonic(0.01, 5.0, 0.3), Harmonic(0.003, 13.0), Harmonic(0.001, w3, 1.0)))
    T, dt = 2.0, 1e-3
    res = simulate(sys_, exc, Exact(dt_out=dt), t_span=T)
    ref = _augmented(sys_, exc, T, dt)
    scale = np.abs(ref).max()
    assert np.abs(res.q - ref).max() <= 1e-12 * scale
    if case == "resonant":  # the secular term is there: the resonant part's amplitude grows
        rest = HarmonicSum(exc.terms[:2])
        part = res.q - simulate(sys_, rest, Exact(dt_out=dt), t_span=T).q
        assert np.abs(part[-500:]).max() > 2 * np.abs(part[500:1000]).max()


# ------------------------------------------------------------------------------------------
# many contacts, redundant locks, static above kinetic
# ------------------------------------------------------------------------------------------
def test_chain_of_24_friction_elements():
    sys_ = chain(24)
    exc = Harmonic(0.01, 30.0)
    res = simulate(sys_, exc, Exact(), t_span=1.0)
    num = simulate(sys_, exc, Exact(propagation="numerical"), t_span=1.0, rtol=1e-12,
                   atol=1e-14)
    assert res.events.size >= 50
    assert list(res.events["element"]) == list(num.events["element"])
    assert np.abs(res.events["t"] - num.events["t"]).max() <= 1e-8
    assert np.abs(res.q[~res.is_event] - num.q[~num.is_event]).max() <= 1e-9
    assert np.all(np.abs(res.Ff) <= sys_.fs_max * (1 + 1e-9))
    assert no_jumps(res) and res.energy_balance()["relative"] <= 1e-9
    c = res.settings["counters"]
    assert c["mode_builds"] <= c["selections"]  # every mode built once per visit at most


def _one_body(elements, fs_pairs):
    el = [Spring("k", BodyPoint("m"), TrackPoint(0), 1e5)]
    el += [FrictionElement(f"f{i}", BodyPoint("m"), TrackPoint(0), fs, fk)
           for i, (fs, fk) in enumerate(fs_pairs)]
    return System((Body("m", 100.0),), tuple(el))


@pytest.mark.parametrize("treatment", [Exact(), Exact(propagation="numerical"),
                                       Karnopp(1e-6)])
def test_parallel_elements_act_as_one_with_the_summed_limit(treatment):
    # two Coulomb elements between the same points: while stuck their forces are not
    # determined (any split within the limits), their sum is -- and it is that of one element
    # with the summed limit. The defined answer: the split in proportion to the limits.
    exc = Harmonic(0.01, 20.0)
    # (Karnopp: two RK runs whose rounding differs, so may their steps: tight tolerances,
    # and `two` at `one`'s steps by cubic Hermite interpolation)
    kw = {} if isinstance(treatment, Exact) else dict(rtol=1e-10, atol=1e-12)
    two = simulate(_one_body(None, [(300.0, 300.0), (100.0, 100.0)]), exc, treatment,
                   t_span=1.0, **kw)
    one = simulate(_one_body(None, [(400.0, 400.0)]), exc, treatment, t_span=1.0, **kw)
    if isinstance(treatment, Exact):
        assert np.abs(two.q - one.q).max() <= 1e-12 + 1e-9 * np.abs(one.q).max()
    else:
        from scipy.interpolate import CubicHermiteSpline

        q2 = CubicHermiteSpline(two.t, two.q[:, 0], two.v[:, 0])(one.t)
        assert np.abs(q2 - one.q[:, 0]).max() <= 1e-9
    if isinstance(treatment, Exact):
        assert np.abs(two.Ff.sum(axis=1) - one.Ff[:, 0]).max() <= 1e-6
    else:  # the summed force at `one`'s steps inside stick spans of both (linear there)
        f2 = np.interp(one.t, two.t, two.Ff.sum(axis=1))
        stuck2 = np.interp(one.t, two.t, (two.mode == 0).all(axis=1).astype(float)) == 1.0
        both = stuck2 & (one.mode[:, 0] == 0)
        assert both.sum() > 1000
        # two Karnopp runs whose rounding differs wander differently inside the band |v| < eta,
        # and so do their stick forces: by 2.7e-3-4.9e-3 N (of 400 N) over rounding variants
        assert np.abs(f2 - one.Ff[:, 0])[both].max() <= 2e-5 * 400.0
    assert np.all(np.abs(two.Ff) <= np.array([300.0, 100.0]) * (1 + 1e-9))
    if isinstance(treatment, Exact):
        stuck = (two.mode == 0).all(axis=1)
        assert stuck.any() and np.allclose(two.Ff[stuck, 0], 3 * two.Ff[stuck, 1], atol=1e-6)


def test_loop_of_three_dependent_elements():
    # a-track, b-track and a-b: the third locks what the other two lock (W rank 2)
    bodies = (Body("a", 100.0), Body("b", 200.0))
    el = (Spring("ka", BodyPoint("a"), TrackPoint(0), 1e5),
          Spring("kb", BodyPoint("b"), TrackPoint(0), 2e5),
          FrictionElement("fa", BodyPoint("a"), TrackPoint(0), 200.0),
          FrictionElement("fb", BodyPoint("b"), TrackPoint(0), 300.0),
          FrictionElement("fab", BodyPoint("a"), BodyPoint("b"), 150.0))
    sys_ = System(bodies, el)
    assert np.linalg.matrix_rank(sys_.G) == 2
    exc = Harmonic(0.01, 15.0)
    res = simulate(sys_, exc, Exact(), t_span=1.0)
    num = simulate(sys_, exc, Exact(propagation="numerical"), t_span=1.0, rtol=1e-12,
                   atol=1e-14)
    kar = simulate(sys_, exc, Karnopp(1e-7), t_span=1.0, rtol=1e-10, atol=1e-12)
    assert res.events.size >= 6
    assert np.abs(res.q[~res.is_event] - num.q[~num.is_event]).max() <= 1e-9
    assert np.all(np.abs(res.Ff) <= sys_.fs_max * (1 + 1e-9))
    assert np.all(np.abs(kar.Ff) <= sys_.fs_max * (1 + 1e-9))
    assert res.energy_balance()["relative"] <= 1e-9 and no_jumps(res)
    g = ~res.is_event
    assert np.abs(np.interp(res.t[g], kar.t, kar.q[:, 0]) - res.q[g, 0]).max() <= 1e-5


def test_static_above_kinetic_karnopp_converges_to_exact():
    # coupled elements with kinetic forces half their static limits: at a reversal the
    # neighbours are judged with the slipping element at its kinetic force
    rng = np.random.default_rng(13)
    sys_ = random_structure(rng, n_bodies=3, n_friction=4, kinetic_ratio=0.5)
    exc = Harmonic(0.02, 12.0)
    ex = simulate(sys_, exc, Exact(), t_span=1.0)
    g = ~ex.is_event
    errs = []
    for eta in (1e-5, 1e-6, 1e-7):
        k = simulate(sys_, exc, Karnopp(eta), t_span=1.0, integrator="rk45", rtol=1e-11,
                     atol=1e-13)
        errs.append(max(np.abs(np.interp(ex.t[g], k.t, k.q[:, i]) - ex.q[g, i]).max()
                        for i in range(sys_.n_dof)))
    assert ex.events.size >= 10
    assert errs[2] < errs[1] < errs[0] and errs[2] <= 1e-3 * np.abs(ex.q).max()


# ------------------------------------------------------------------------------------------
# no false chattering, guards
# ------------------------------------------------------------------------------------------
def test_fast_small_harmonic_is_no_chattering():
    exc = HarmonicSum((Harmonic(0.02, 1.0), Harmonic(1e-7, 1e5)))
    res = simulate(seed_2dof(), exc, Exact(), t_span=0.05)
    num = simulate(seed_2dof(), exc, Exact(propagation="numerical"), t_span=0.05, rtol=1e-12,
                   atol=1e-14)
    assert res.events.size >= 100 and res.events.size == num.events.size
    assert np.abs(res.q[~res.is_event] - num.q[~num.is_event]).max() <= 1e-10
    assert no_jumps(res)


@pytest.mark.parametrize("t_span, dt_out, what", [
    (1e16, 1e-3, "t_span"), (1e300, 1e-3, "t_span"), (1.0, 1e-19, "dt_out"),
    (1e6, 1e-6, "rows"),
])
def test_grid_and_cost_guards_refuse_before_running(t_span, dt_out, what):
    with pytest.raises(ModelError) as err:
        simulate(seed_2dof(), Harmonic(0.02, 5.0), Exact(dt_out=dt_out), t_span=t_span)
    msg = str(err.value)
    assert "\n" not in msg and (what in msg or "rows" in msg)


def test_output_interval_beyond_the_span_costs_no_more():
    # an output interval beyond the span writes the first and last rows and the events' and
    # costs what one interval over the span costs: the cells of a run without rows, plus at
    # most one per event (the cell an event leaves short)
    run = lambda dt, record=True: simulate(seed_2dof(), Harmonic(0.02, 5.0), Exact(dt_out=dt),
                                           t_span=1.0, record=record)
    small, span, big, bare = run(1e-3), run(1.0), run(1e5), run(1e-3, record=False)
    assert big.t.size == 2 + 2 * np.unique(big.events["t"]).size
    assert big.stats.n_steps == span.stats.n_steps
    assert big.stats.n_steps <= bare.stats.n_steps + bare.stats.n_events
    assert np.abs(big.q[-1] - small.q[-1]).max() <= 1e-14


def test_mode_spectral_bound_is_an_upper_bound():
    # every mode of a random structure: the bound the cell length comes from is >= the
    # spectral radius of its exact system matrix (numpy's eigenvalues) and not loose
    from stickslip.excitation import kernel_input
    from stickslip.integrate import _closed_data as CD
    from stickslip.integrate import _modes as MO
    from stickslip.integrate.exact import closed_input, exact_model

    rng = np.random.default_rng(3)
    for _ in range(6):
        sys_ = random_structure(rng, n_bodies=3, n_friction=4)
        em = exact_model(sys_)
        ci = closed_input(kernel_input(Harmonic(0.01, 7.0), sys_.input_delays), sys_.n_inputs)
        n2, ne = 2 * em.n, 3 * em.m
        mc = MO.new_mode_cache(em.n, em.m, em.nz, 4)
        cc = CD.new_closed_cache(4, 1, n2 + 1, n2, 1, ne, 1)
        for _ in range(5):
            mode = rng.integers(-1, 2, em.m).astype(np.int8)
            MO.build_mode(mode, em, 0, mc)
            CD.mode_closed(0, em, ci, mc, cc, 1.0)
            rho = np.abs(np.linalg.eigvals(cc.Ax[0, :n2 + 1, :n2 + 1])).max()
            assert rho <= cc.rho[0] * (1 + 1e-12) and cc.rho[0] <= 2.0 * rho


def test_slope_bound_of_the_event_functions_holds_over_a_cell():
    # the propagator leaves an event function far above zero unevaluated on a cell while its
    # value exceeds its largest fall there, h (|Ex At| max|x| + sum_k w_k |Es_k|): that bound
    # must exceed the slope of g = Ex x + Es s along the exact motion x(t) = expm(At t) x0
    # (scipy), s = [sin w_k t, cos w_k t] -- the slope here by central differences of g
    from stickslip.excitation import kernel_input
    from stickslip.integrate import _closed_data as CD
    from stickslip.integrate import _modes as MO
    from stickslip.integrate.exact import closed_input, exact_model

    rng = np.random.default_rng(11)
    exc = HarmonicSum((Harmonic(0.01, 7.0), Harmonic(0.004, 31.0, 1.0), Harmonic(0.002, 90.0)))
    checked = 0
    for _ in range(4):
        sys_ = random_structure(rng, n_bodies=3, n_friction=4)
        em = exact_model(sys_)
        ki = kernel_input(exc, sys_.input_delays)
        ci = closed_input(ki, sys_.n_inputs)
        n2, ne, N = 2 * em.n, 3 * em.m, ki.om.size
        nx = n2 + 1
        mc = MO.new_mode_cache(em.n, em.m, em.nz, 4)
        cc = CD.new_closed_cache(4, 1, nx, n2, N, ne, 1)
        for _ in range(4):
            mode = rng.integers(-1, 2, em.m).astype(np.int8)
            MO.build_mode(mode, em, 0, mc)
            CD.mode_closed(0, em, ci, mc, cc, 1.0)
            if cc.taylor_only[0]:
                continue
            A = cc.Ax[0, :nx, :nx]
            x0 = np.append(rng.normal(scale=1e-2, size=n2), 1.0)
            h = 2.0 * cc.hcell[0]  # twice a cell: the bound holds for any length
            t = np.linspace(0.0, h, 401)
            t0 = rng.uniform(0.0, 1.0)
            X = np.array([scipy.linalg.expm(A * ti) @ x0 for ti in t])
            xmax = np.abs(X).max(axis=0)
            om = ki.om

            def g(e, ti, xi):
                s = np.ravel(np.column_stack([np.sin(om * (t0 + ti)), np.cos(om * (t0 + ti))]))
                return cc.Ex[0, e, :nx] @ xi + cc.Es[0, e, :2 * N] @ s

            dt = 1e-7 * h
            for e in range(mc.nev[0]):
                bound = cc.M1h[0, e] + np.abs(cc.Dr[0, e, :nx]) @ xmax
                for ti in t[1:-1:20]:
                    xp = scipy.linalg.expm(A * (ti + dt)) @ x0
                    xm = scipy.linalg.expm(A * (ti - dt)) @ x0
                    slope = (g(e, ti + dt, xp) - g(e, ti - dt, xm)) / (2 * dt)
                    assert abs(slope) <= bound * (1 + 1e-6) + 1e-9 * abs(bound)
                    checked += 1
    assert checked > 500


# ------------------------------------------------------------------------------------------
# an input velocity jump (a sampled track that starts under the rear wheelsets during the run)
# ------------------------------------------------------------------------------------------
def test_velocity_jump_of_a_sampled_track_tears_and_reverses_without_velocity_resets():
    """A `SampledTrack` holds its first value (zero slope) before its first sample: wheelsets
    that reach its first sample during the run see their input's velocity jump. A stuck
    element on them is torn loose, a slipping one driven through rest reverses at once -- the
    bodies' velocities stay continuous (no projection beyond rounding), no slipping element's
    relative velocity ever opposes its slip direction, and the closed form and DOP853
    propagators (both stepping knot to knot) agree event for event."""
    from stickslip.model.vehicles import manchester_benchmark

    veh = manchester_benchmark(primary="friction", secondary="friction", speed=30.0)
    rng = np.random.default_rng(3)
    f = np.geomspace(0.5, 20.0, 40)
    exc = HarmonicSum(tuple(Harmonic(0.003 * math.sqrt(2 / 40), float(2 * np.pi * fi), float(p))
                            for fi, p in zip(f, rng.uniform(0, 2 * np.pi, 40))))
    ts = np.arange(-0.6, 0.5, 1e-3)  # the rear wheelsets (delay 0.72 s) reach it at 0.119 s
    st = SampledTrack(ts, exc.displacement(ts))
    T = 0.4
    a = simulate(veh, st, Exact(), t_span=T)
    b = simulate(veh, st, Exact(propagation="numerical"), t_span=T, rtol=1e-12, atol=1e-14)
    t_jump = ts[0] + max(veh.input_delays)
    assert 0 < t_jump < T
    assert any(abs(t - t_jump) < 1e-12 for t, _, _ in a.events)  # something switched there
    for r in (a, b):
        assert no_jumps(r)
        # (the row before the switch at the jump shows the input after it)
        slipping = (np.abs(r.mode) == 1) & (np.abs(r.t - t_jump) > 1e-12)[:, None]
        assert (r.mode * r.vrel)[slipping].min() >= -1e-12
    assert [(j, k) for _, j, k in a.events] == [(j, k) for _, j, k in b.events]
    assert max(abs(x[0] - y[0]) for x, y in zip(a.events, b.events)) < 1e-9
    assert np.abs(a.q[~a.is_event] - b.q[~b.is_event]).max() < 1e-9


def test_knots_within_rounding_of_each_other_cost_no_cell():
    """Sample times plus wheelset delays meet only to rounding: at 30 m/s the Manchester
    vehicle's second and third wheelsets pass their knots a few ulps apart, the first and the
    fourth a third and two thirds of a sample after the output rows, so 4 channels and the
    rows make 3 instants per millisecond, not 5. The closed propagator takes knots within
    rounding at one instant: its cells stay within the distinct instants (counted here) plus
    the events', and it agrees with DOP853 stepping every knot on its own."""
    from stickslip.model.vehicles import manchester_benchmark

    veh = manchester_benchmark(primary="friction", secondary="friction", speed=30.0)
    exc = track_harmonics(40, 0.003, 0.5, 20.0, seed=5)
    T = 0.5
    ts = np.arange(-max(veh.input_delays) - 0.01, T + 0.01, 1e-3)
    st = SampledTrack(ts, exc.displacement(ts))
    a = simulate(veh, st, Exact(), t_span=T)
    b = simulate(veh, st, Exact(propagation="numerical"), t_span=T, rtol=1e-12, atol=1e-14)
    knots = (ts[:, None] + np.asarray(veh.input_delays)[None, :]).ravel()
    times = np.sort(np.concatenate([knots[(knots > 0) & (knots < T)], np.arange(1, 500) * 1e-3]))
    distinct = 1 + int((np.diff(times) > 1e-12).sum())
    assert distinct < 0.7 * times.size  # the case is what it claims: many instants coincide
    assert a.settings["counters"]["cells"] <= distinct + 3 * a.stats.n_events + 2
    assert [(j, k) for _, j, k in a.events] == [(j, k) for _, j, k in b.events]
    assert max(abs(x[0] - y[0]) for x, y in zip(a.events, b.events)) < 1e-9
    assert np.abs(a.q[~a.is_event] - b.q[~b.is_event]).max() < 1e-12
    assert no_jumps(a)


# ------------------------------------------------------------------------------------------
# a body joined to the track by friction only: the track enters the event functions directly
# ------------------------------------------------------------------------------------------
def test_track_seen_only_by_the_event_functions():
    """One body on one friction element to the track (no spring): while slipping it moves with
    the constant force alone, and the track's velocity appears only in the relative velocity.
    The cells must still resolve that harmonic (they did not: events 3.6e-5 s late). The
    events are the roots of ``vrel(t) = v0 - (F/m) t - x'(t)`` (brentq here); the RK
    treatments, bounded by the input's content, agree (they stepped over the track's period)."""
    m, F, A, w, ph = 5880.0, 633.0, 0.0055, 23.8, 2.4465
    sy = System((Body("b", m),), (FrictionElement("f", BodyPoint("b"), TrackPoint(0), F),))
    exc = Harmonic(A, w, ph)
    ex = simulate(sy, exc, Exact(), t_span=3.0)
    # from rest, the track moving down: it slips with vrel > 0, decelerated by F / m
    t1 = brentq(lambda t: -F / m * t - A * w * math.cos(w * t + ph), 0.05, 0.12, xtol=1e-15)
    assert ex.events[0][2] == "slip" and abs(ex.events[0][0] - t1) < 1e-12
    num = simulate(sy, exc, Exact(propagation="numerical"), t_span=3.0, rtol=1e-12,
                   atol=1e-15)
    assert [e[2] for e in num.events] == [e[2] for e in ex.events]
    assert np.abs(num.q[~num.is_event] - ex.q[~ex.is_event]).max() < 1e-10
    for tr in (Karnopp(1e-8), Regularized(1e7)):
        r = simulate(sy, exc, tr, t_span=3.0, integrator="rk45", rtol=1e-10, atol=1e-13)
        assert np.diff(r.t).max() <= 0.5 / w * (1 + 1e-12)  # never over the track
        assert r.settings["max_step"] == pytest.approx(0.5 / w)
        assert abs(r.q[-1, 0] - ex.q[-1, 0]) < 1e-7
