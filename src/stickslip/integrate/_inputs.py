"""Compiled evaluation of the track input (`KernelInput`, see ``contracts.py``).

A track signal ``x(t)`` is a sum of harmonics (frequencies ``om``; ``Om`` (3r, 2N) gives each
channel's u, u', u'' as ``Om [sin w_k t, cos w_k t]_k``, delays and phases folded in) plus a
piecewise cubic (``knots`` t_0 < ... < t_K and ``coef`` rows ``[a0, a1, a2, a3]``: row 0
holds before t_0, row i + 1 is ``a0 + a1 d + a2 d^2 + a3 d^3`` with ``d = t - t_i`` on
``[t_i, t_{i+1})``, row K + 1 holds after t_K); either part may be empty. Channel i sees
``x(t - delays[i])``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def segment(knots, tt):
    """Row of ``coef`` in force at ``tt`` and the local time ``d`` of that row."""
    nk = knots.size
    if tt < knots[0]:
        return 0, 0.0
    if tt >= knots[nk - 1]:
        return nk, 0.0
    k = np.searchsorted(knots, tt, side="right") - 1
    return k + 1, tt - knots[k]


@njit(cache=True, inline="always")
def input_eval(om, Om, knots, coef, delays, t, out, off):
    """Track input of every channel at time t, ``u_i = x(t - delays_i)``, and its derivatives,
    written to ``out[off + i]``, ``out[off + r + i]``, ``out[off + 2r + i]``: the harmonics as
    ``Om [sin w_k t, cos w_k t]_k`` (one sine and cosine per harmonic, whatever the number of
    channels), the piecewise cubic from its coefficients."""
    r = delays.size
    for i in range(3 * r):
        out[off + i] = 0.0
    for k in range(om.size):
        sn = math.sin(om[k] * t)
        cs = math.cos(om[k] * t)
        for i in range(3 * r):
            out[off + i] += Om[i, 2 * k] * sn + Om[i, 2 * k + 1] * cs
    if knots.size > 0:
        for i in range(r):
            row, d = segment(knots, t - delays[i])
            a0, a1, a2, a3 = coef[row, 0], coef[row, 1], coef[row, 2], coef[row, 3]
            out[off + i] += a0 + d * (a1 + d * (a2 + d * a3))
            out[off + r + i] += a1 + d * (2.0 * a2 + 3.0 * d * a3)
            out[off + 2 * r + i] += 2.0 * a2 + 6.0 * d * a3
