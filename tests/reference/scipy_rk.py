"""Independent reference: the seed's 2-DOF model as a plain-Python RHS for scipy's solve_ivp.

This is what a Python user would write without stickslip (and what the seed did in MATLAB with
ode23): numpy scalar arithmetic, Newton's laws written out by hand for the bogie and carbody
(DESIGN.md §1), nothing imported from stickslip. The tests compare against it; the benchmarks
time it as the peer.

Karnopp's stick forces are the consistent ones: for the stuck set S, the forces that make the
stuck stages' relative accelerations zero -- in the band's outer half ``-rate (|g| - eta/2)
sign(g)``, ``rate`` half the friction-free structure's highest natural frequency or the
track's (docs/treatments.md) -- each saturated at FsMax, found by enumerating the 3^|S|
assignments (free / +FsMax / -FsMax) of the two-element box problem.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.integrate import solve_ivp

SEED = dict(m1=3000.0, m2=10000.0, k1=2.5e6, k2=2.5e6, fs1=5000.0, fs2=5000.0)


def _accel(y1, y2, F1, F2, x, p):
    fel1 = p["k1"] * (y1 - x)
    fel2 = p["k2"] * (y2 - y1)
    a1 = (-fel1 - F1 + fel2 + F2) / p["m1"]
    a2 = (-fel2 - F2) / p["m2"]
    return a1, a2


def make_tanh_rhs(A, omega, C=9000.0, p=SEED):
    """``f(t, y)`` for ``y = [y1, y2, v1, v2]`` with ``Ff = FslipMax tanh(C vrel)``."""

    def f(t, y):
        x = A * np.sin(omega * t)
        xd = A * omega * np.cos(omega * t)
        y1, y2, v1, v2 = y
        F1 = p["fs1"] * np.tanh(C * (v1 - xd))
        F2 = p["fs2"] * np.tanh(C * (v2 - v1))
        a1, a2 = _accel(y1, y2, F1, F2, x, p)
        return np.array([v1, v2, a1, a2])

    return f


def relax_rate(omega, p=SEED):
    """Half the highest of the friction-free natural frequencies (eigenvalues of M^-1 K,
    rad/s) and the track's frequency."""
    K = np.array([[p["k1"] + p["k2"], -p["k2"]], [-p["k2"], p["k2"]]])
    w2 = np.linalg.eigvals(np.diag([1.0 / p["m1"], 1.0 / p["m2"]]) @ K).real
    return 0.5 * max(float(np.sqrt(w2.max())), omega)


def karnopp_forces(t, y, A, omega, eta, p=SEED):
    """Friction forces ``(F1, F2)`` of the Karnopp switch model at state y."""
    x = A * np.sin(omega * t)
    xd = A * omega * np.cos(omega * t)
    xdd = -A * omega**2 * np.sin(omega * t)
    y1, y2, v1, v2 = y
    g = np.array([v1 - xd, v2 - v1])
    lim = np.array([p["fs1"], p["fs2"]])
    stuck = np.abs(g) < eta
    F = np.where(stuck, 0.0, lim * np.sign(g))
    if not stuck.any():
        return F

    def rel_acc(F):
        a1, a2 = _accel(y1, y2, F[0], F[1], x, p)
        return np.array([a1 - xdd, a2 - a1])

    # relative accelerations are affine in F: gdot = c - Gm F; a stuck one's target is 0, or
    # -rate (|g| - eta/2) sign(g) in the band's outer half (it enters c: c - target - Gm F = 0)
    c = rel_acc(np.zeros(2))
    Gm = np.column_stack([c - rel_acc(np.eye(2)[j]) for j in range(2)])
    S = np.flatnonzero(stuck)
    outer = np.sign(g) * np.maximum(np.abs(g) - 0.5 * eta, 0.0)
    cS = c + relax_rate(omega, p) * outer - Gm[:, ~stuck] @ F[~stuck]
    for choice in itertools.product((0, 1, -1), repeat=S.size):
        Fs = np.array([lim[j] * ch for j, ch in zip(S, choice)], dtype=float)
        free = [k for k, ch in enumerate(choice) if ch == 0]
        if free:
            fi = [S[k] for k in free]
            bound = [S[k] for k, ch in enumerate(choice) if ch != 0]
            rhs = cS[fi] - (Gm[np.ix_(fi, bound)] @ Fs[[k for k in range(S.size) if choice[k]]]
                            if bound else 0.0)
            Fs[free] = np.linalg.solve(Gm[np.ix_(fi, fi)], rhs)
        a = cS[S] - Gm[np.ix_(S, S)] @ Fs
        ok = all(
            (abs(Fs[k]) <= lim[S[k]] * (1 + 1e-12)) if ch == 0 else (ch * a[k] >= -1e-9 * (1 + abs(cS[S[k]])))
            for k, ch in enumerate(choice)
        )
        if ok:
            F[S] = Fs
            return F
    raise RuntimeError("box problem without solution")  # cannot happen: G is positive definite


def make_karnopp_rhs(A, omega, eta=1e-6, p=SEED):
    """``f(t, y)`` of the Karnopp switch model (slip outside |vrel| < eta, consistent stick)."""

    def f(t, y):
        F1, F2 = karnopp_forces(t, y, A, omega, eta, p)
        x = A * np.sin(omega * t)
        a1, a2 = _accel(y[0], y[1], F1, F2, x, p)
        return np.array([y[2], y[3], a1, a2])

    return f


def solve_seed(treatment, A=0.02, omega=5.0, t_end=10.0, rtol=1e-8, atol=1e-6, C=9000.0,
               eta=1e-6, method="RK23", dense_output=False):
    """solve_ivp on the seed case from rest; ``treatment`` is "tanh" or "karnopp"."""
    f = make_tanh_rhs(A, omega, C) if treatment == "tanh" else make_karnopp_rhs(A, omega, eta)
    return solve_ivp(f, (0.0, t_end), np.zeros(4), method=method, rtol=rtol, atol=atol,
                     dense_output=dense_output)
