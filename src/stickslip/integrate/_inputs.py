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

from ._trig import sin_cos


@njit(cache=True, inline="always")
def input_eval(om, Om, knots, coef, delays, t, out, off):
    """Track input of every channel at time t, ``u_i = x(t - delays_i)``, and its derivatives,
    written to ``out[off + i]``, ``out[off + r + i]``, ``out[off + 2r + i]``: the harmonics as
    ``Om [sin w_k t, cos w_k t]_k`` (one sine and cosine per harmonic, whatever the number of
    channels), the piecewise cubic from its coefficients."""
    input_eval_piece(om, Om, knots, coef, delays, t, t, False, om, out, off)


@njit(cache=True, inline="always")
def input_eval_piece(om, Om, knots, coef, delays, t, tp, given, s, out, off):
    """`input_eval` at t with each channel's polynomial piece the one in force at ``tp``
    (a step's start: inside a step that ends at a knot every stage sees one smooth piece, and
    the step's end its left limit), and where `given` the harmonics at t read from
    ``s = [sin w_k t, cos w_k t]_k`` (`_trig.harmonics_at`'s numbers, the same as `sin_cos`'s)
    instead of computed (s is not read otherwise)."""
    r = delays.size
    for i in range(3 * r):
        out[off + i] = 0.0
    for k in range(om.size):
        if given:
            sn = s[2 * k]
            cs = s[2 * k + 1]
        else:
            sn, cs = sin_cos(om[k] * t)
        for i in range(3 * r):
            out[off + i] += Om[i, 2 * k] * sn + Om[i, 2 * k + 1] * cs
    input_poly(knots, coef, delays, t, tp, out, off)


@njit(cache=True, inline="always")
def input_poly(knots, coef, delays, t, tp, out, off):
    """Add the piecewise cubic part of `input_eval_piece` (pieces in force at ``tp``)."""
    r = delays.size
    if knots.size > 0:
        for i in range(r):
            row, d = piece(knots, delays[i], t, tp)
            a0, a1, a2, a3 = coef[row, 0], coef[row, 1], coef[row, 2], coef[row, 3]
            out[off + i] += a0 + d * (a1 + d * (a2 + d * a3))
            out[off + r + i] += a1 + d * (2.0 * a2 + 3.0 * d * a3)
            out[off + 2 * r + i] += 2.0 * a2 + 6.0 * d * a3


@njit(cache=True, inline="always")
def piece(knots, delay, t, tp):
    """Row of ``coef`` in force at ``tp`` for a channel delayed by ``delay`` -- the last piece
    whose knot, as a time ``knots[k] + delay``, is ``<= tp`` -- and the local time of t in it
    (`_closed_data.next_knot` compares the same sums, so a step ending at a knot changes
    piece exactly there)."""
    nk = knots.size
    k = np.searchsorted(knots, tp - delay, side="right") - 1
    while k + 1 < nk and knots[k + 1] + delay <= tp:
        k += 1
    while k >= 0 and knots[k] + delay > tp:
        k -= 1
    if k < 0:
        return 0, 0.0
    if k >= nk - 1:
        return nk, 0.0
    return k + 1, t - delay - knots[k]


#: a slope change within this many roundings of its terms is no jump (a C2 spline's pieces
#: meet to rounding)
SLOPE_ULPS = 256.0


@njit(cache=True, inline="always")
def slope_scale(coef, row, d):
    """The rounding scale of the slope of piece ``row`` at local time d: its terms
    ``|a1| + 2|a2| d + 3|a3| d^2``, and -- a spline's slopes being differences of its values
    over the piece's length d -- ``|a0| / d``."""
    sc = abs(coef[row, 1]) + 2.0 * abs(coef[row, 2]) * d + 3.0 * abs(coef[row, 3]) * d * d
    if d > 0.0:
        sc += abs(coef[row, 0]) / d
    return sc


def input_scales(ki) -> tuple[float, float]:
    """``(w_max, shortest)``: the input's highest harmonic (rad/s, 0 without harmonics) and its
    shortest polynomial piece (s, inf without one) -- what a step or cell must resolve."""
    w = float(ki.om.max()) if ki.om.size else 0.0
    h = float(np.diff(ki.knots).min()) if ki.knots.size > 1 else math.inf
    return w, h
