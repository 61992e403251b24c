"""Compiled evaluation of the track input (`KernelInput`, see ``contracts.py``).

A track signal ``x(t)`` is a sum of harmonics (rows ``[amplitude, omega, phase]`` of ``harm``)
plus a piecewise cubic (``knots`` t_0 < ... < t_K and ``coef`` rows ``[a0, a1, a2, a3]``: row 0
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
def input_eval(harm, knots, coef, delays, t, out, off):
    """Track input of every channel at time t, ``u_i = x(t - delays_i)``, and its derivatives,
    written to ``out[off + i]``, ``out[off + r + i]``, ``out[off + 2r + i]``."""
    r = delays.size
    for i in range(r):
        tt = t - delays[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for h in range(harm.shape[0]):
            a = harm[h, 0]
            w = harm[h, 1]
            arg = w * tt + harm[h, 2]
            sn = math.sin(arg)
            s0 += a * sn
            s1 += a * w * math.cos(arg)
            s2 -= a * w * w * sn
        if knots.size > 0:
            row, d = segment(knots, tt)
            a0, a1, a2, a3 = coef[row, 0], coef[row, 1], coef[row, 2], coef[row, 3]
            s0 += a0 + d * (a1 + d * (a2 + d * a3))
            s1 += a1 + d * (2.0 * a2 + 3.0 * d * a3)
            s2 += 2.0 * a2 + 6.0 * d * a3
        out[off + i] = s0
        out[off + r + i] = s1
        out[off + 2 * r + i] = s2
