"""Stribeck and viscous slip laws in simulations (`FrictionElement(v_stribeck=..., viscous=...)`)
against independent scipy references written here, the energy balance, and Exact's refusal."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stickslip import (
    Body, BodyPoint, Exact, FrictionElement, Harmonic, Karnopp, ModelError, Regularized, Spring,
    System, TrackPoint, simulate,
)

M, K, FS, FK, VS, DL, S2 = 500.0, 2e5, 900.0, 600.0, 0.02, 1.5, 300.0
EXC = Harmonic(0.01, 12.0)


def _system(**law):
    """A body on a spring to the track, and a friction element to the track beside it."""
    return System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FK, **law)))


def _slip(v):
    return np.sign(v) * (FK + (FS - FK) * np.exp(-(np.abs(v) / VS) ** DL)) + S2 * v


def _track(t):
    return 0.01 * math.sin(12.0 * t), 0.12 * math.cos(12.0 * t)


def test_tanh_stribeck_against_scipy():
    C = 3000.0

    def f(t, y):
        u, du = _track(t)
        v = y[1] - du
        F = math.tanh(C * v) * (FK + (FS - FK) * math.exp(-(abs(v) / VS) ** DL)) + S2 * v
        return [y[1], (-K * (y[0] - u) - F) / M]

    ref = solve_ivp(f, (0.0, 2.0), [0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    res = simulate(_system(v_stribeck=VS, delta=DL, viscous=S2), EXC, Regularized(C),
                   t_span=2.0, integrator="rk45", rtol=1e-11, atol=1e-13)
    assert np.abs(res.q[:, 0] - ref.sol(res.t)[0]).max() <= 1e-8
    # the force is the law: tanh(C v) times the Stribeck magnitude, plus viscous
    v = res.vrel[:, 0]
    want = np.tanh(C * v) * (FK + (FS - FK) * np.exp(-(np.abs(v) / VS) ** DL)) + S2 * v
    np.testing.assert_allclose(res.Ff[:, 0], want, rtol=1e-12, atol=1e-9)
    assert abs(res.energy_balance()["relative"]) < 1e-8


def test_karnopp_stribeck_against_scipy():
    eta = 1e-4
    rate = 0.5 * max(math.sqrt(K / M), 12.0)  # half the natural frequency or the track's

    def f(t, y):
        u, du = _track(t)
        v = y[1] - du
        if abs(v) < eta:  # stuck: the force that keeps v' = 0, within the static limit --
            # in the band's outer half v' = -rate (|v| - eta/2) sign(v) (docs/treatments.md)
            ddu = -0.12 * 12.0 * math.sin(12.0 * t)
            target = -rate * math.copysign(max(abs(v) - 0.5 * eta, 0.0), v)
            F = min(max(-K * (y[0] - u) - M * (ddu + target), -FS), FS)
        else:
            F = float(_slip(v))
        return [y[1], (-K * (y[0] - u) - F) / M]

    ref = solve_ivp(f, (0.0, 2.0), [0.0, 0.0], method="RK45", rtol=1e-10, atol=1e-12,
                    dense_output=True, max_step=1e-3)
    res = simulate(_system(v_stribeck=VS, delta=DL, viscous=S2), EXC, Karnopp(eta),
                   t_span=2.0, integrator="rk45", rtol=1e-10, atol=1e-12, max_step=1e-3)
    # two discontinuous-RHS integrations: they agree to what the band switch allows
    assert np.abs(res.q[:, 0] - ref.sol(res.t)[0]).max() <= 1e-6
    slip = res.mode[:, 0] != 0
    assert slip.any() and (~slip).any()  # it sticks and slips
    np.testing.assert_allclose(res.Ff[slip, 0], _slip(res.vrel[slip, 0]), rtol=1e-12)
    assert np.all(np.abs(res.Ff[~slip, 0]) <= FS * (1 + 1e-12))
    assert abs(res.energy_balance()["relative"]) < 1e-6


def test_stribeck_with_equal_limits_and_no_viscous_is_coulomb():
    a = simulate(_system(), EXC, Karnopp(1e-4), t_span=1.0)
    b = simulate(System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FS, v_stribeck=VS))), EXC,
        Karnopp(1e-4), t_span=1.0)
    c = simulate(System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FS))), EXC, Karnopp(1e-4),
        t_span=1.0)
    np.testing.assert_allclose(b.q, c.q, rtol=0, atol=1e-12)  # fs = fk: no Stribeck drop
    assert abs(a.q[-1, 0] - c.q[-1, 0]) > 1e-4  # (and a kinetic force below it matters)


def test_bad_slip_law_and_exact_refuses():
    with pytest.raises(ModelError, match="v_stribeck"):
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FK, v_stribeck=0.0)
    with pytest.raises(ModelError, match="viscous"):
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FK, viscous=-1.0)
    with pytest.raises(ModelError, match="nonlinear"):
        simulate(_system(v_stribeck=VS), EXC, Exact(propagation="expm"), t_span=0.1)


def _stribeck_force(vr, s):
    return s * (FK + (FS - FK) * math.exp(-(abs(vr) / VS) ** DL)) + S2 * vr


def _reference_exact(T, force=_stribeck_force, fs=FS):
    """An independent event-driven solution: scipy DOP853 in each phase, terminal events.
    Slip (s = +-1): M x'' = -K (x - u) - force(v, s) until v = 0 (Stribeck's ``s g(|v|) + S2
    v`` by default); stick: x moves with the track while the force that holds it,
    -K (x - u) - M u'', stays within fs."""
    A, w = 0.01, 12.0
    u = lambda t: A * math.sin(w * t)  # noqa: E731
    du = lambda t: A * w * math.cos(w * t)  # noqa: E731
    ddu = lambda t: -A * w * w * math.sin(w * t)  # noqa: E731
    need = lambda t, x: -K * (x - u(t)) - M * ddu(t)  # noqa: E731  (the stick force)
    t, x, v, s = 0.0, 0.0, 0.0, -1  # from rest on a moving track: slipping backwards
    pieces = []
    while t < T:
        if s != 0:
            def f(tt, y, s=s):
                vr = y[1] - du(tt)
                return [y[1], (-K * (y[0] - u(tt)) - force(vr, s)) / M]

            def rest(tt, y, s=s):
                return s * (y[1] - du(tt))

            rest.terminal, rest.direction = True, -1
            sol = solve_ivp(f, (t, T), [x, v], method="DOP853", rtol=1e-12, atol=1e-15,
                            events=rest, dense_output=True)
            pieces.append((t, sol.t[-1], lambda tt, sol=sol: sol.sol(tt)[0]))
            t, (x, v) = sol.t[-1], sol.y[:, -1]
            if sol.status != 1:
                break
            F = need(t, x)
            s = 0 if abs(F) <= fs else (1 if F > 0 else -1)
            v = du(t) if s == 0 else v
        else:
            x0, u0 = x, u(t)

            def limit(tt, y, x0=x0, u0=u0):
                return fs - abs(need(tt, x0 + u(tt) - u0))

            limit.terminal, limit.direction = True, -1
            sol = solve_ivp(lambda tt, y: [0.0], (t, T), [0.0], method="DOP853", rtol=1e-12,
                            atol=1e-15, events=limit, max_step=1e-3)
            te = sol.t[-1]
            pieces.append((t, te, lambda tt, x0=x0, u0=u0: x0 + u(tt) - u0))
            t = te
            if sol.status != 1:
                break
            x, v = x0 + u(t) - u0, du(t)
            s = 1 if need(t, x) > 0 else -1
    return pieces


def test_exact_stribeck_against_an_event_driven_scipy_reference():
    T = 1.5
    res = simulate(_system(v_stribeck=VS, delta=DL, viscous=S2), EXC, Exact(), t_span=T,
                   rtol=1e-12, atol=1e-15)
    assert res.settings["propagation"] == "numerical" and res.stats.n_events >= 4
    pieces = _reference_exact(T)
    g = ~res.is_event
    ref = np.array([next(fn(tt) for a, b, fn in pieces if a <= tt <= b) for tt in res.t[g]])
    assert np.abs(res.q[g, 0] - ref).max() <= 1e-8
    # true stick (vrel exactly 0 on stuck rows), the law while slipping, the static limit
    st = res.mode[:, 0] == 0
    assert st.any() and np.all(res.vrel[st, 0] == 0.0)
    sl = ~st & ~res.is_event
    np.testing.assert_allclose(res.Ff[sl, 0], _slip(res.vrel[sl, 0]), rtol=1e-9, atol=1e-6)
    # a slipping event row at rest (a reversal or breakaway) carries the static force
    at0 = ~st & res.is_event & (np.abs(res.vrel[:, 0]) < 1e-12)
    assert at0.any() and np.allclose(np.abs(res.Ff[at0, 0]), FS)
    assert np.all(np.abs(res.Ff[st, 0]) <= FS * (1 + 1e-9))  # stuck: within the limit
    assert abs(res.energy_balance()["relative"]) < 1e-4  # (the trapezoid over 1 ms rows)
    # and Karnopp converges to it
    ka = simulate(_system(v_stribeck=VS, delta=DL, viscous=S2), EXC, Karnopp(1e-7),
                  t_span=T, rtol=1e-10, atol=1e-13)
    assert np.abs(np.interp(res.t[g], ka.t, ka.q[:, 0]) - res.q[g, 0]).max() < 1e-5


# ------------------------------------------------------------------------------------------
# the dynamic models (LuGre, Dahl): one internal state per element
# ------------------------------------------------------------------------------------------
def test_lugre_treatment_against_scipy():
    from stickslip import LuGreModel

    s0, s1 = 1e6, 2e3
    tr = LuGreModel(sigma0=s0, sigma1=s1)

    def f(t, y):
        u, du = _track(t)
        v = y[1] - du
        g = FK + (FS - FK) * math.exp(-(abs(v) / VS) ** DL)
        dz = v - s0 * abs(v) * y[2] / g
        F = s0 * y[2] + s1 * dz + S2 * v
        return [y[1], (-K * (y[0] - u) - F) / M, dz]

    ref = solve_ivp(f, (0.0, 2.0), [0.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    res = simulate(_system(v_stribeck=VS, delta=DL, viscous=S2), EXC, tr, t_span=2.0,
                   integrator="rk45", rtol=1e-11, atol=1e-13)
    Y = ref.sol(res.t)
    assert np.abs(res.q[:, 0] - Y[0]).max() <= 1e-8
    assert np.abs(res.friction_state[:, 0] - Y[2]).max() <= 1e-10  # the bristle, m
    # the force is the law's, and the balance closes with the bristles' energy in it
    z = res.friction_state[:, 0]
    v = res.vrel[:, 0]
    g = FK + (FS - FK) * np.exp(-(np.abs(v) / VS) ** DL)
    dz = v - s0 * np.abs(v) * z / g
    np.testing.assert_allclose(res.Ff[:, 0], s0 * z + s1 * dz + S2 * v, rtol=1e-10, atol=1e-8)
    eb = res.energy_balance()
    assert abs(eb["relative"]) < 1e-8 and eb["dissipated_friction"] > 0


def test_dahl_treatment_against_scipy():
    from stickslip import DahlModel

    s0 = 2e6
    tr = DahlModel(sigma0=s0)

    def f(t, y):
        u, du = _track(t)
        v = y[1] - du
        dF = s0 * v * max(1.0 - y[2] * np.sign(v) / FK, 0.0)
        return [y[1], (-K * (y[0] - u) - y[2]) / M, dF]

    ref = solve_ivp(f, (0.0, 2.0), [0.0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    dense_output=True)
    res = simulate(_system(), EXC, tr, t_span=2.0, integrator="rk45", rtol=1e-11,
                   atol=1e-13)
    Y = ref.sol(res.t)
    assert np.abs(res.q[:, 0] - Y[0]).max() <= 1e-8
    np.testing.assert_allclose(res.Ff[:, 0], res.friction_state[:, 0], rtol=0, atol=0)
    assert np.all(np.abs(res.Ff[:, 0]) <= FK * (1 + 1e-9))  # it tends to +-Fc, never beyond
    assert abs(res.energy_balance()["relative"]) < 1e-8


def test_dynamic_models_refuse_load_dependent_elements():
    from stickslip import LoadedFriction, LuGreModel

    sy = System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        LoadedFriction("f", BodyPoint("m"), TrackPoint(), 0.3, n0=3000.0)))
    with pytest.raises(ModelError, match="load-dependent"):
        simulate(sy, EXC, LuGreModel(), t_span=0.1)


def _learned_law():
    """A learned law written down (not fitted): its magnitude differs between directions
    (781 N pushing, 687 N pulling as it leaves rest, both below FS), falls with speed and
    rises again -- nothing the Stribeck form can express."""
    from stickslip.learned import LearnedLaw

    return LearnedLaw(v_scale=0.05, f_scale=100.0, wv=[-1.0, 2.0], ws=[0.2, 0.0],
                      b1=[0.5, 0.0], w2=[3.0, 1.0], b2=6.0)


def test_exact_learned_law_against_an_event_driven_scipy_reference():
    """The seed's hybrid (§5.4): a learned slip law while slipping, exact set-valued stick."""
    law = _learned_law()

    def force(vr, s):  # the network by hand, in the direction of the slip phase
        x = abs(vr) / 0.05
        return s * 100.0 * (3.0 * math.tanh(-x + 0.2 * s + 0.5) + math.tanh(2.0 * x) + 6.0)

    np.testing.assert_allclose([force(v, np.sign(v)) for v in (-0.1, -1e-3, 2e-3, 0.3)],
                               law.slip_force(np.array([-0.1, -1e-3, 2e-3, 0.3])), rtol=1e-14)
    sy = System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), FS, FK, slip_law=law)))
    T = 1.5
    res = simulate(sy, EXC, Exact(), t_span=T, rtol=1e-12, atol=1e-15)
    assert res.settings["propagation"] == "numerical" and res.stats.n_events >= 4
    pieces = _reference_exact(T, force)
    g = ~res.is_event
    ref = np.array([next(fn(tt) for a, b, fn in pieces if a <= tt <= b) for tt in res.t[g]])
    assert np.abs(res.q[g, 0] - ref).max() <= 1e-8
    st = res.mode[:, 0] == 0
    assert st.any() and np.all(res.vrel[st, 0] == 0.0)  # true stick
    assert np.all(np.abs(res.Ff[st, 0]) <= FS * (1 + 1e-9))
    sl = ~st & ~res.is_event
    np.testing.assert_allclose(res.Ff[sl, 0], law.slip_force(res.vrel[sl, 0]), rtol=1e-9)
    # leaving rest it exerts the law's magnitude of its direction, not the static limit
    at0 = ~st & res.is_event & (np.abs(res.vrel[:, 0]) < 1e-12)
    assert at0.any()
    s0 = res.mode[at0, 0]
    np.testing.assert_allclose(res.Ff[at0, 0], law.slip_force(s0 * 1e-300), rtol=1e-12)
    assert abs(res.energy_balance()["relative"]) < 1e-4  # (the trapezoid over 1 ms rows)
    ka = simulate(sy, EXC, Karnopp(1e-7), t_span=T, rtol=1e-10, atol=1e-13)
    assert np.abs(np.interp(res.t[g], ka.t, ka.q[:, 0]) - res.q[g, 0]).max() < 1e-5


def test_exact_caps_a_learned_law_at_the_static_limit():
    """Pushing, the law leaves rest at 781 N, above a 700 N static limit: Exact caps its slip
    force at the limit (breakaway at the limit then has a consistent slip mode), checked
    against the reference with the capped force."""
    law = _learned_law()
    sy = System(bodies=(Body("m", M),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), K),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), 700.0, FK, slip_law=law)))
    res = simulate(sy, EXC, Exact(), t_span=1.0, rtol=1e-12, atol=1e-15)
    capped = ~res.is_event & (res.mode[:, 0] != 0) & (
        np.abs(law.slip_force(res.vrel[:, 0])) > 700.0)
    assert capped.any()
    np.testing.assert_allclose(np.abs(res.Ff[capped, 0]), 700.0, rtol=1e-12)

    def force(vr, s):
        return s * min(abs(float(law.slip_force(np.array([s * max(abs(vr), 1e-300)]))[0])),
                       700.0)

    pieces = _reference_exact(1.0, force, fs=700.0)
    g = ~res.is_event
    ref = np.array([next(fn(tt) for a, b, fn in pieces if a <= tt <= b) for tt in res.t[g]])
    assert np.abs(res.q[g, 0] - ref).max() <= 1e-8
