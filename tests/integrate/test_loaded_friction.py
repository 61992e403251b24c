"""Load-dependent friction (`LoadedFriction`): normal force ``N = max(0, n0 + c * F_spring)``.

References written here: a closed form derived by hand (a released mass whose friction shoe is
pressed by a share of its spring's force: harmonic arcs with a state-dependent centre and
frequency, lift-off and re-contact), and an independent event-driven scipy solution (DOP853
with terminal events and the one-mass mode logic from Newton's law) under a harmonic track.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stickslip import (
    Body, BodyPoint, Exact, Harmonic, Karnopp, Load, LoadedFriction, ModelError, Regularized,
    Spring, System, TrackPoint, simulate,
)

M, K, MU_S, MU_K, N0, C = 100.0, 1e4, 0.3, 0.25, 1000.0, 0.5  # kg, N/m, -, -, N, N per N


def one_mass(mu_s=MU_S, mu_k=MU_K, n0=N0, c=C):
    """A mass on a spring to the track; its friction shoe (also to the track) is pressed by n0
    plus c times the spring's force ``k (y - x)`` (so it lifts off at ``y - x = -n0 / (c k)``)."""
    return System((Body("mass", M),), (
        Spring("spring", BodyPoint("mass"), TrackPoint(0), K),
        LoadedFriction("shoe", BodyPoint("mass"), TrackPoint(0), mu_s, mu_k, n0,
                       (Load("spring", c),)),
    ))


def normal(d):
    return N0 + C * K * d


# ------------------------------------------------------------------------------------------
# closed form: release from rest on a still track
# ------------------------------------------------------------------------------------------
def _arc(d, v, centre, w):
    """d(t) = centre + R cos(w t + psi) from (d, v): R, psi."""
    return math.hypot(d - centre, v / w), math.atan2(-v / w, d - centre)


def released_closed_form(d0, t_end):
    """Events (t, kind) and the final (d, v) of the mass released at rest from d0, track still.

    Slipping with s = sign(v): ``m d'' = -k d - s mu_k (n0 + c k d)``, a harmonic motion of
    frequency ``sqrt(k (1 + s mu_k c) / m)`` about ``-s mu_k n0 / (k (1 + s mu_k c))``; lifted
    (N < 0): ``m d'' = -k d``; at rest it sticks while ``k |d| <= mu_s N(d)``."""
    d_lift = -N0 / (C * K)
    t, d, v, state = 0.0, d0, 0.0, "rest"
    events = []
    while t < t_end:
        if state == "rest":
            if K * abs(d) <= MU_S * normal(d):
                events.append((t, "stick"))
                return events, (d, 0.0)
            s = -1.0 if d > 0 else 1.0  # the spring pulls it back towards 0
            state = s
            events.append((t, "slip"))
        if state == "lifted":
            w = math.sqrt(K / M)
            R, psi = _arc(d, v, 0.0, w)
            # back to d_lift moving up: w t + psi = 2 pi - acos(d_lift / R) (mod 2 pi)
            th = 2 * math.pi - math.acos(d_lift / R)
            tau = ((th - psi) % (2 * math.pi)) / w
            nxt = "contact"
        else:
            s = state
            w = math.sqrt(K * (1 + s * MU_K * C) / M)
            centre = -s * MU_K * N0 / (K * (1 + s * MU_K * C))
            R, psi = _arc(d, v, centre, w)
            tau = (math.ceil(psi / math.pi + 1e-12) * math.pi - psi) / w  # next v = 0
            nxt = "rest"
            if s < 0 and centre - R < d_lift:  # moving down, it reaches lift-off first
                th = math.acos((d_lift - centre) / R)  # d = d_lift on the way down
                tau = ((th - psi) % (2 * math.pi)) / w
                nxt = "lift"
        if t + tau >= t_end:
            tau = t_end - t
            nxt = "end"
        c0 = 0.0 if state == "lifted" else centre
        d = c0 + R * math.cos(w * tau + psi)
        v = -R * w * math.sin(w * tau + psi)
        t += tau
        if nxt == "lift":
            state = "lifted"
            events.append((t, "lift"))
        elif nxt == "contact":
            state = 1.0 if v > 0 else -1.0
            events.append((t, "slip"))
        elif nxt == "rest":
            v = 0.0
            state = "rest"
    return events, (d, v)


def test_released_mass_matches_the_closed_form_with_lift_off_and_recontact():
    d0, T = 0.5, 3.0
    ev_ref, (d_ref, v_ref) = released_closed_form(d0, T)
    kinds = [k for _, k in ev_ref]
    assert "lift" in kinds and kinds.count("slip") >= 3 and kinds[-1] == "stick"
    res = simulate(one_mass(), Harmonic(0.0, 1.0), Exact(), t_span=T, q0=[d0])
    got = [(float(t), k) for t, _, k in res.events]
    # the closed form counts the release as an event; the solver starts slipping
    assert [k for _, k in got] == kinds[1:]
    assert max(abs(a[0] - b[0]) for a, b in zip(got, ev_ref[1:])) < 1e-12
    assert abs(res.q[-1, 0] - d_ref) < 1e-12 and abs(res.v[-1, 0] - v_ref) < 1e-12
    # while lifted the shoe carries no force; otherwise |F| <= mu_s N, = mu_k N slipping
    N = np.maximum(normal(res.q[:, 0]), 0.0)
    lifted = res.mode[:, 0] == 2
    assert lifted.any() and np.all(res.Ff[lifted, 0] == 0.0)
    assert np.all(np.abs(res.Ff[:, 0]) <= MU_S * N * (1 + 1e-12) + 1e-9)
    slip = (np.abs(res.mode[:, 0]) == 1) & ~res.is_event
    assert np.allclose(np.abs(res.Ff[slip, 0]), MU_K * N[slip], rtol=1e-12, atol=1e-9)
    assert abs(res.energy_balance()["relative"]) < 1e-9


# ------------------------------------------------------------------------------------------
# independent event-driven reference under a harmonic track
# ------------------------------------------------------------------------------------------
def reference(A, w, T):
    """scipy DOP853 with terminal events; modes of the one-mass shoe decided from Newton's law.
    Returns the events (t, kind) and a dense solution y(t)."""
    x = lambda t: A * math.sin(w * t)  # noqa: E731
    xd = lambda t: A * w * math.cos(w * t)  # noqa: E731
    xdd = lambda t: -A * w * w * math.sin(w * t)  # noqa: E731

    def f_stick(t, y):
        return -K * (y[0] - x(t)) - M * xdd(t)  # the force that keeps y' = x'

    def rhs(mode):
        def f(t, y):
            d = y[0] - x(t)
            F = 0.0 if mode == "lifted" else mode * MU_K * normal(d)
            return [y[1], (-K * d - F) / M]
        return f

    # from rest on a moving track: it starts slipping against the track's velocity
    t, y = 0.0, np.array([0.0, 0.0])
    mode = "stick" if xd(0.0) == 0.0 else math.copysign(1.0, -xd(0.0))
    events, pieces = [], []
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True, max_step=0.01)
    while t < T:
        if mode == "stick":
            def up(tt, yy):
                return MU_S * normal(yy[0] - x(tt)) - abs(f_stick(tt, yy))
            def lift(tt, yy):
                return normal(yy[0] - x(tt))
            up.terminal = lift.terminal = True
            up.direction = lift.direction = -1
            d = y[0] - x(t)
            sol = solve_ivp(lambda tt, yy: [xd(tt), xdd(tt)], (t, T), [x(t) + d, xd(t)],
                            events=[up, lift], **opts)
        elif mode == "lifted":
            def contact(tt, yy):
                return normal(yy[0] - x(tt))
            contact.terminal, contact.direction = True, 1
            sol = solve_ivp(rhs("lifted"), (t, T), y, events=[contact], **opts)
        else:
            def rest(tt, yy, s=mode):
                return s * (yy[1] - xd(tt))
            def lift(tt, yy):
                return normal(yy[0] - x(tt))
            rest.terminal = lift.terminal = True
            rest.direction = lift.direction = -1
            sol = solve_ivp(rhs(mode), (t, T), y, events=[rest, lift], **opts)
        pieces.append(sol.sol)
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status != 1:
            break
        which = [i for i, te in enumerate(sol.t_events) if te.size][0]
        if mode == "stick":
            F = f_stick(t, y)
            mode, kind = ("lifted", "lift") if which == 1 else (math.copysign(1.0, F), "slip")
        elif mode == "lifted":
            vr = y[1] - xd(t)
            mode, kind = math.copysign(1.0, vr), "slip"
        elif which == 1:
            mode, kind = "lifted", "lift"
        else:
            y[1] = xd(t)
            F = f_stick(t, y)
            if abs(F) <= MU_S * normal(y[0] - x(t)):
                mode, kind = "stick", "stick"
            else:
                mode, kind = math.copysign(1.0, F), "slip"
        events.append((t, kind))
    ends = [p.t_max for p in pieces]

    def y_at(tt):
        i = min(np.searchsorted(ends, tt), len(pieces) - 1)
        return pieces[i](tt)

    return events, y_at


@pytest.fixture(scope="module")
def track_case():
    A, w, T = 0.2, 7.0, 3.0
    return A, w, T, simulate(one_mass(), Harmonic(A, w), Exact(dt_out=1e-3), t_span=T)


def test_harmonic_track_matches_independent_reference(track_case):
    A, w, T, res = track_case
    ev_ref, y_at = reference(A, w, T)
    kinds = [k for _, k in ev_ref]
    assert "lift" in kinds and "stick" in kinds  # lift-off and re-contact in the run
    got = [(float(t), k) for t, _, k in res.events]
    assert [k for _, k in got] == kinds
    assert max(abs(a[0] - b[0]) for a, b in zip(got, ev_ref)) < 1e-9
    g = ~res.is_event
    yref = np.array([y_at(t)[0] for t in res.t[g]])
    assert np.abs(res.q[g, 0] - yref).max() < 1e-9
    assert abs(res.energy_balance()["relative"]) < 1e-9


def test_numerical_propagation_agrees(track_case):
    A, w, T, res = track_case
    num = simulate(one_mass(), Harmonic(A, w), Exact(propagation="numerical"), t_span=T,
                   rtol=1e-12, atol=1e-14)
    assert [k for *_, k in num.events] == [k for *_, k in res.events]
    assert np.abs(num.q[~num.is_event] - res.q[~res.is_event]).max() < 1e-9


def test_karnopp_and_tanh_converge_to_exact(track_case):
    """Karnopp (eta -> 0) converges to Exact with static > kinetic (here ~ sqrt(eta): the
    stick onsets lag by the band); the tanh law has one coefficient (it cannot hold a static
    force above the kinetic one), so it is compared with equal coefficients (~ 1/C)."""
    A, w, T, res = track_case

    def err(system, ref, tr):
        tq, qe = ref.t[~ref.is_event], ref.q[~ref.is_event, 0]
        r = simulate(system, Harmonic(A, w), tr, t_span=T, rtol=1e-10, atol=1e-12)
        return float(np.abs(np.interp(tq, r.t, r.q[:, 0]) - qe).max())

    ek = [err(one_mass(), res, Karnopp(eta)) for eta in (1e-4, 1e-6, 1e-8)]
    assert ek[0] > ek[1] * 5 > ek[2] * 25 and ek[2] < 5e-6
    equal = one_mass(mu_k=MU_S)
    ref = simulate(equal, Harmonic(A, w), Exact(), t_span=T)
    assert "lift" in [k for *_, k in ref.events]
    et = [err(equal, ref, Regularized(C)) for C in (1e3, 1e5)]
    ek2 = err(equal, ref, Karnopp(1e-6))
    assert et[1] < et[0] / 50 and et[1] < 1e-5 and ek2 < 1e-6


def test_bad_loads_are_clear_errors():
    with pytest.raises(ModelError, match="no such|not in the System"):
        System((Body("b", 1.0),), (LoadedFriction("f", BodyPoint("b"), TrackPoint(0), 0.3,
                                                  load=(Load("nope", 1.0),)),))
    with pytest.raises(ModelError, match="not linear"):
        System((Body("b", 1.0),), (
            LoadedFriction("f", BodyPoint("b"), TrackPoint(0), 0.3, n0=1.0),
            LoadedFriction("g", BodyPoint("b"), TrackPoint(0), 0.3, load=(Load("f", 1.0),))))
    with pytest.raises(ModelError, match="mu_kinetic"):
        LoadedFriction("f", BodyPoint("b"), TrackPoint(0), 0.2, 0.3, n0=1.0)
    with pytest.raises(ModelError, match="no normal force"):
        LoadedFriction("f", BodyPoint("b"), TrackPoint(0), 0.2)
    with pytest.raises(ModelError, match="'force'"):
        Load("s", 1.0, of="stiffness")


def test_a_normal_force_that_touches_zero_does_not_chatter():
    """Found by the fuzzer: a load-dependent shoe whose normal force comes down to zero and
    rises again at t = 0.9015 s chattered between lift-off and re-contact (a Zeno stop). A
    touch is no lift-off: lift and contact are judged by the normal force's slope."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from property_checks import structure, track

    sy = structure(955924806, 3, 1, False, False, 1.0, True)
    exc, _ = track(955924806, "spline")
    res = simulate(sy, exc, Exact(), t_span=1.0)
    assert res.stats.success
    assert abs(res.energy_balance()["relative"]) < 1e-10
    N = sy.normal_force(np.hstack([res.q, res.v]), res.u, res.du)[:, 0]
    assert np.all(np.abs(res.Ff[:, 0]) <= MU_S * N * (1 + 1e-9) + 1e-9)


def _closed_form_as_dop853(seed, n_bodies, n_friction, pitch, damping, kinetic_ratio):
    """A fuzz draw with a load-dependent element (`property_checks`), harmonic track, 1 s:
    asserts that the closed form and the DOP853 propagation give the same events (elements,
    kinds, times within 1e-9 s) and states (1e-9 m); returns both results."""
    from property_checks import structure, track

    sy = structure(seed, n_bodies, n_friction, pitch, damping, kinetic_ratio, True)
    exc, _ = track(seed, "harmonic")
    ex = simulate(sy, exc, Exact(), t_span=1.0)
    num = simulate(sy, exc, Exact(propagation="numerical"), t_span=1.0, rtol=1e-12,
                   atol=1e-14)
    assert [(j, k) for _, j, k in ex.events] == [(j, k) for _, j, k in num.events]
    assert np.abs(ex.events["t"] - num.events["t"]).max() < 1e-9
    assert np.abs(ex.q[~ex.is_event] - num.q[~num.is_event]).max() < 1e-9
    return ex, num


@pytest.mark.parametrize("seed, n_bodies, n_friction, damping", [
    (513359268, 2, 2, True), (584598713, 3, 3, False)])
def test_numerical_propagation_sees_a_slip_shorter_than_a_sample(seed, n_bodies, n_friction,
                                                                  damping):
    """A load-dependent element that breaks away and sticks again 0.38 ms (0.28 ms) later,
    within the first eighth of a 10-ms DOP853 step: its relative velocity rises to 9e-6 m/s and
    falls back before any sample sees it. The numerical propagator took it for one that never
    rose, restarted at the same instant and stopped with a false chattering error (two draws
    of `benchmarks/fuzz.py`). Now both propagations give the same events and states."""
    ex, _ = _closed_form_as_dop853(seed, n_bodies, n_friction, False, damping, 1.0)
    # the short slip is in the run: a breakaway followed by a stick within 0.5 ms
    t, j, k = ex.events["t"], ex.events["element"], ex.events["kind"]
    assert any(k[a] == "slip" and k[b] == "stick" and j[a] == j[b] and t[b] - t[a] < 5e-4
               for a in range(len(t)) for b in range(a + 1, len(t)))


def test_numerical_propagation_fires_only_what_falls_from_a_wrong_start():
    """At t = 0.10533 s the loaded element f0 reverses while f1 breaks away (one joint
    selection); in the new mode f0's relative velocity falls from zero at once (the mode is
    wrong from its start) while f1's rises. The numerical propagator fired both, so the
    selection chose the same mode again, endlessly: a false chattering error after 9 events
    (fuzz draw 679350505). Only what falls from the start fires: f0 sticks, as in the closed
    form, and both propagations give the same events and states."""
    _, num = _closed_form_as_dop853(679350505, 1, 2, True, False, 0.7)
    at = [(int(j), str(k)) for t, j, k in num.events if abs(t - 0.105332784139) < 1e-9]
    assert at == [(0, "slip"), (1, "slip"), (0, "stick")]
