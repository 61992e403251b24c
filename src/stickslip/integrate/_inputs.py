"""Compiled evaluation of the track input (``KernelInput``, see ``contracts.py``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def input_eval(kind, data, delays, t, out, off):
    """Track input of every channel at time t, ``u_i = x(t - delays_i)``, and its derivatives,
    written to ``out[off + i]``, ``out[off + r + i]``, ``out[off + 2r + i]``."""
    r = delays.size
    for i in range(r):
        tt = t - delays[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        if kind == 0:  # sum of harmonics: rows [amplitude, omega, phase]
            for h in range(data.shape[0]):
                a = data[h, 0]
                w = data[h, 1]
                arg = w * tt + data[h, 2]
                sn = math.sin(arg)
                s0 += a * sn
                s1 += a * w * math.cos(arg)
                s2 -= a * w * w * sn
        else:  # cubic spline: rows [t_k, a0, a1, a2, a3]
            nk = data.shape[0]
            if tt < data[0, 0]:  # before the first sample: hold it (at t[0] the spline runs)
                s0 = data[0, 1]
            elif tt >= data[nk - 1, 0]:
                s0 = data[nk - 1, 1]
            else:
                k = np.searchsorted(data[:, 0], tt, side="right") - 1
                d = tt - data[k, 0]
                a0, a1, a2, a3 = data[k, 1], data[k, 2], data[k, 3], data[k, 4]
                s0 = a0 + d * (a1 + d * (a2 + d * a3))
                s1 = a1 + d * (2.0 * a2 + 3.0 * d * a3)
                s2 = 2.0 * a2 + 6.0 * d * a3
        out[off + i] = s0
        out[off + r + i] = s1
        out[off + 2 * r + i] = s2
