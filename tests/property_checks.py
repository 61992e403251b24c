"""Invariants of one random structure under every treatment (the property tests and
``benchmarks/fuzz.py`` share this). Nothing here is taken from the code under test: the checks
are physical (finite states, force limits, energy balance), agreement between independent
propagations (closed form vs DOP853), and convergence (Karnopp as eta shrinks)."""

from __future__ import annotations

import bisect
import math

import numpy as np

from builders import random_structure
from reference.event_general import Reference
from stickslip import (
    Exact, Harmonic, HarmonicSum, Karnopp, Load, LoadedFriction, Regularized, SampledTrack,
    System, simulate,
)


def structure(seed, n_bodies, n_friction, pitch, damping, kinetic_ratio, loaded):
    """A random structure; with ``loaded`` its first friction element's normal force follows
    a spring's force (lift-off possible)."""
    rng = np.random.default_rng(seed)
    sy = random_structure(rng, n_bodies=n_bodies, n_friction=n_friction, pitch=pitch,
                          damping=damping, kinetic_ratio=kinetic_ratio)
    if not loaded:
        return sy
    els = list(sy.elements)
    j = next(i for i, e in enumerate(els) if type(e).__name__ == "FrictionElement")
    f = els[j]
    spring = next(e for e in els if type(e).__name__ == "Spring")
    mu = 0.3
    els[j] = LoadedFriction(f.name, f.p, f.q, mu, mu * kinetic_ratio, f.fs_max / mu,
                            (Load(spring.name, float(rng.uniform(-0.5, 0.5))),))
    return System(sy.bodies, tuple(els), sy.input_delays)


def track(seed, kind):
    rng = np.random.default_rng(seed + 1)
    h = HarmonicSum(tuple(Harmonic(float(rng.uniform(0.002, 0.01)), float(rng.uniform(3, 40)),
                                   float(rng.uniform(0, 2 * math.pi))) for _ in range(2)))
    if kind == "harmonic":
        return h, h
    ts = np.arange(-0.2, 1.3, 2e-3)
    return SampledTrack(ts, h.displacement(ts)), h


REF_STEP = 0.05  # the reference's largest step: 1/(2 pi 0.05) = 126 steps in the fastest period
REF_REFINE = 20  # how much shorter its steps are when it disagrees with Exact (`check`)


def _track_fn(exc, delays):
    """The track each channel sees, from the excitation's own formulas (a spline: scipy's
    coefficients), written out in scalar Python: the reference calls it at every stage of
    every step (numpy's per-call overhead on two channels was most of a fuzz draw)."""
    d = [float(v) for v in delays]
    if isinstance(exc, HarmonicSum):  # x = sum A sin(w t + phi), written out
        terms = [(h.amplitude, h.omega, h.phase) for h in exc.terms]

        def harmonic(t):
            u, du, ddu = [], [], []
            for di in d:
                a0 = a1 = a2 = 0.0
                for A, w, phi in terms:
                    th = w * (t - di) + phi
                    s, c = math.sin(th), math.cos(th)
                    a0 += A * s
                    a1 += A * w * c
                    a2 -= A * w * w * s
                u.append(a0)
                du.append(a1)
                ddu.append(a2)
            return np.array(u), np.array(du), np.array(ddu)

        return harmonic
    from scipy.interpolate import CubicSpline

    cs = CubicSpline(exc.t, exc.x)
    x = [float(v) for v in cs.x]
    pieces = [tuple(float(v) for v in col) for col in cs.c.T]  # (c3, c2, c1, c0) each
    lo, hi, last = x[0], x[-1], len(x) - 2

    def track(t):
        u, du, ddu = [], [], []
        for di in d:
            tau = t - di
            inside = lo <= tau <= hi
            tau = min(max(tau, lo), hi)
            k = min(max(bisect.bisect_right(x, tau) - 1, 0), last)
            c3, c2, c1, c0 = pieces[k]
            h = tau - x[k]
            u.append(((c3 * h + c2) * h + c1) * h + c0)
            du.append((3.0 * c3 * h + 2.0 * c2) * h + c1 if inside else 0.0)
            ddu.append(6.0 * c3 * h + 2.0 * c2 if inside else 0.0)
        return np.array(u), np.array(du), np.array(ddu)

    return track


def check(seed, n_bodies=2, n_friction=3, pitch=True, damping=True, kinetic_ratio=1.0,
          loaded=False, kind="harmonic", T=1.0) -> dict:
    """Run the checks; returns the measured quantities (an AssertionError names a failure)."""
    sy = structure(seed, n_bodies, n_friction, pitch, damping, kinetic_ratio, loaded)
    exc, source = track(seed, kind)
    ex = simulate(sy, exc, Exact(), t_span=T)
    out = {"events": int(ex.stats.n_events)}
    N = sy.normal_force(np.hstack([ex.q, ex.v]), ex.u, ex.du)
    lim = sy.mu_static * N
    for name, r in (("exact", ex),):
        assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.Ff)), f"{name}: not finite"
        assert np.all(np.abs(r.Ff) <= lim * (1 + 1e-9) + 1e-9), f"{name}: |Ff| above its limit"
    eb = abs(ex.energy_balance()["relative"])
    out["energy_exact"] = eb
    assert eb <= 1e-10, f"exact energy balance {eb:.1e}"
    assert ex.settings["counters"]["max_projection"] <= 1e-10, "exact: a velocity reset"
    g = ~ex.is_event
    if not loaded:
        # the independent reference: scipy DOP853 with terminal events, modes by brute force.
        # Its events are sign changes between its steps, with no guarantee: a root pair inside
        # one step (a stick of ~0.1 ms, fuzz seed 1225) passes unseen. On a disagreement it
        # runs again with steps REF_REFINE times shorter before giving its verdict; the
        # disagreement of an Exact run that is wrong does not shrink with the reference's step
        step = REF_STEP / max(sy.omega_max, max(h.omega for h in source.terms))
        ref = Reference.of(sy, _track_fn(exc, sy.input_delays))
        for refined in (False, True):
            try:
                Y, ref_events = ref.solve(np.zeros(2 * sy.n_dof), T, ex.t[g],
                                          max_step=step / REF_REFINE if refined else step)
            except RuntimeError as err:
                # the reference itself undecided (`Reference.solve`): no verdict from it,
                # reported; Karnopp's convergence below still holds Exact to account
                out["vs_reference"] = f"unavailable ({err})"
                break
            d = float(np.abs(Y[:, :sy.n_dof] - ex.q[g]).max())
            out["vs_reference"] = d
            out["reference_refined"] = refined
            if d <= 1e-8:
                break
        else:
            raise AssertionError(f"exact vs the independent reference: {d:.1e} m (also with "
                                 f"its steps {REF_REFINE} times shorter)")
    else:
        # a load-dependent normal force: the DOP853 propagator (a numerical method, no
        # guarantee: its own chattering or missed grazings are reported, not failed)
        num = simulate(sy, exc, Exact(propagation="numerical"), t_span=T, rtol=1e-12,
                       atol=1e-14, raise_on_failure=False)
        gn = ~num.is_event
        if num.stats.success and g.sum() == gn.sum():
            d = float(np.abs(ex.q[g] - num.q[gn]).max())
            out["vs_dop853"] = d
            assert d <= 1e-7, f"closed form vs DOP853: {d:.1e} m"
        else:
            out["vs_dop853"] = f"unavailable ({num.stats.status})"
    errs = []
    # (with static > kinetic, Karnopp need not converge: a stuck element whose relative
    # velocity drifts out of the band while its force lies between the kinetic and the
    # static limit breaks away for good -- the band model's own artefact; one run then checks
    # that it stays finite)
    converge = kinetic_ratio == 1.0
    for eta in (1e-4, 1e-6) if converge else (1e-4,):
        tol = dict(rtol=1e-10, atol=1e-12) if converge else {}
        r = simulate(sy, exc, Karnopp(eta), t_span=T, **tol)
        assert np.all(np.isfinite(r.q)), "karnopp: not finite"
        errs.append(float(np.abs(np.interp(ex.t[g], r.t, r.q[:, 0]) - ex.q[g, 0]).max()))
    out["karnopp_errors"] = errs
    if converge:
        assert errs[1] <= max(errs[0] * 1.01, 1e-7) and errs[1] < 1e-4, f"karnopp {errs}"
    tz = simulate(sy, exc, Regularized(1e5), t_span=T, rtol=1e-8, atol=1e-10)
    assert np.all(np.isfinite(tz.q)), "tanh: not finite"
    # (1 for constant normal forces: the product is only needed with a loaded element)
    Nt = sy.normal_force(np.hstack([tz.q, tz.v]), tz.u, tz.du) if loaded else 1.0
    assert np.all(np.abs(tz.Ff) <= sy.mu_kinetic * Nt * (1 + 1e-9) + 1e-9), "tanh: |Ff| limit"
    return out
