"""The peers a competent Python user would write for the seed's 2-DOF case: lean right-hand
sides for scipy's ``solve_ivp`` (plain floats and ``math``, every constant folded in, the
Karnopp stick forces written out for two elements -- no arrays, no enumeration per call).

Nothing is imported from stickslip. The general, structure-independent peer (the box problem
by enumeration with numpy, ``tests/reference/scipy_rk.py``) is what the tests compare
against; the benchmarks time both and quote ratios against these lean ones.

Model (``docs/design.md``): ``m1 y1'' = -Fel1 - F1 + Fel2 + F2``, ``m2 y2'' = -Fel2 - F2``,
``Fel1 = k1 (y1 - x)``, ``Fel2 = k2 (y2 - y1)``, ``vrel1 = y1' - x'``, ``vrel2 = y2' - y1'``.
"""

from __future__ import annotations

import math

from scipy.integrate import solve_ivp

M1, M2, K1, K2, FS1, FS2 = 3000.0, 10000.0, 2.5e6, 2.5e6, 5000.0, 5000.0
# Delassus matrix W^T M^-1 W of the two stages: relative accelerations a = c - G F
G11, G12, G22 = 1.0 / M1, -1.0 / M1, 1.0 / M1 + 1.0 / M2


def tanh_rhs(A: float, w: float, C: float = 9000.0):
    """``f(t, y)`` for the regularized law ``Ff = FslipMax tanh(C vrel)``."""
    sin, cos, tanh = math.sin, math.cos, math.tanh
    Aw = A * w

    def f(t, y):
        y1, y2, v1, v2 = y
        wt = w * t
        fel1 = K1 * (y1 - A * sin(wt))
        fel2 = K2 * (y2 - y1)
        f1 = FS1 * tanh(C * (v1 - Aw * cos(wt)))
        f2 = FS2 * tanh(C * (v2 - v1))
        return [v1, v2, (-fel1 - f1 + fel2 + f2) / M1, (-fel2 - f2) / M2]

    return f


def _clip(x, lim):
    return lim if x > lim else (-lim if x < -lim else x)


def _box2(c1, c2):
    """Both stages stuck: the two-element box problem ``a = c - G F``, ``|F_j| <= FS_j`` with
    ``a_j = 0`` inside, ``F_j = +-FS_j`` with ``+-a_j >= 0`` at a limit (unique: G is PD)."""
    det = G11 * G22 - G12 * G12
    f1 = (G22 * c1 - G12 * c2) / det
    f2 = (G11 * c2 - G12 * c1) / det
    if abs(f1) <= FS1 and abs(f2) <= FS2:
        return f1, f2
    for s1 in (FS1, -FS1):  # primary at a limit, secondary stuck
        f2 = (c2 - G12 * s1) / G22
        if abs(f2) <= FS2 and s1 * (c1 - G11 * s1 - G12 * f2) >= 0.0:
            return s1, f2
    for s2 in (FS2, -FS2):  # secondary at a limit, primary stuck
        f1 = (c1 - G12 * s2) / G11
        if abs(f1) <= FS1 and s2 * (c2 - G12 * f1 - G22 * s2) >= 0.0:
            return f1, s2
    for s1 in (FS1, -FS1):  # both at limits
        for s2 in (FS2, -FS2):
            if s1 * (c1 - G11 * s1 - G12 * s2) >= 0.0 and s2 * (c2 - G12 * s1 - G22 * s2) >= 0.0:
                return s1, s2
    raise RuntimeError("box problem without solution")


def karnopp_rhs(A: float, w: float, eta: float = 1e-6):
    """``f(t, y)`` for the Karnopp switch model with the consistent stick forces (zero relative
    acceleration; in the band's outer half ``-rate (|g| - eta/2) sign(g)``, rate half the
    highest friction-free natural frequency or the track's: docs/treatments.md)."""
    sin, cos = math.sin, math.cos
    Aw, Aw2 = A * w, A * w * w
    # friction-free natural frequencies: w^2 = eigenvalues of M^-1 K (2 x 2, closed form)
    a, d, b = (K1 + K2) / M1, K2 / M2, K2 / M1
    tr, det = a + d, a * d - b * K2 / M2
    rate = 0.5 * max(math.sqrt(0.5 * tr + math.sqrt(0.25 * tr * tr - det)), w)
    half = 0.5 * eta

    def f(t, y):
        y1, y2, v1, v2 = y
        wt = w * t
        s = sin(wt)
        fel1 = K1 * (y1 - A * s)
        fel2 = K2 * (y2 - y1)
        g1 = v1 - Aw * cos(wt)
        g2 = v2 - v1
        st1, st2 = -eta < g1 < eta, -eta < g2 < eta
        f1 = FS1 if g1 > 0.0 else -FS1
        f2 = FS2 if g2 > 0.0 else -FS2
        if st1 or st2:
            a1 = (-fel1 + fel2) / M1  # friction-free accelerations
            # friction-free relative accelerations (x'' = -A w^2 sin), less the target
            c1 = a1 + Aw2 * s
            c2 = -fel2 / M2 - a1
            if abs(g1) > half:
                c1 += rate * (g1 - half if g1 > 0.0 else g1 + half)
            if abs(g2) > half:
                c2 += rate * (g2 - half if g2 > 0.0 else g2 + half)
            if st1 and st2:
                f1, f2 = _box2(c1, c2)
            elif st1:
                f1 = _clip((c1 - G12 * f2) / G11, FS1)
            else:
                f2 = _clip((c2 - G12 * f1) / G22, FS2)
        return [v1, v2, (-fel1 - f1 + fel2 + f2) / M1, (-fel2 - f2) / M2]

    return f


def solve(treatment: str, A: float = 0.02, w: float = 5.0, t_end: float = 10.0,
          method: str = "RK23", rtol: float = 1e-8, atol: float = 1e-6):
    """``solve_ivp`` of the seed case from rest with the lean RHS of ``treatment``."""
    f = tanh_rhs(A, w) if treatment == "tanh" else karnopp_rhs(A, w)
    return solve_ivp(f, (0.0, t_end), [0.0, 0.0, 0.0, 0.0], method=method, rtol=rtol, atol=atol)
