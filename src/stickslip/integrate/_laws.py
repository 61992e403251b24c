"""The slip laws in the compiled kernels, from the slip-law table ``sl`` (one column per
element, `System._slip_table`): Stribeck's drop and a learned law's network
(`stickslip.learned.LearnedLaw.table_column`), shared by the RK kernels (`_rk._slip`) and the
exact treatment's slip columns (`_modes.slip_excess`)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def stribeck_drop(sl, j, av, fs, fk):
    """Element j's Stribeck excess over its Coulomb level at speed ``av`` (m/s):
    ``(fs - fk) exp(-(av / vs)^delta)`` (0 for a Coulomb element, ``vs = 0``)."""
    if sl[0, j] > 0.0:
        return (fs - fk) * math.exp(-(av / sl[0, j]) ** sl[1, j])
    return 0.0


@njit(cache=True, _nrt=False)
def learned_magnitude(sl, j, av, s, xr):
    """Element j's learned slip-force magnitude at speed ``av`` (m/s) slipping in direction
    ``s`` (+-1) at relative displacement ``xr`` (m):
    ``f_scale (w2 . tanh(wv av / v_scale + ws s + wx xr / x_scale + b1) + b2)``. Table rows:
    3 hidden units H, 4 v_scale, 5 f_scale, 6 b2, 7 x_scale (0: no displacement input), then
    wv, ws, b1, w2, wx (H each)."""
    H = int(sl[3, j])
    x = av / sl[4, j]
    d = xr / sl[7, j] if sl[7, j] > 0.0 else 0.0
    acc = sl[6, j]
    for k in range(H):
        acc += sl[8 + 3 * H + k, j] * math.tanh(
            sl[8 + k, j] * x + sl[8 + H + k, j] * s + sl[8 + 4 * H + k, j] * d
            + sl[8 + 2 * H + k, j])
    return sl[5, j] * acc


@njit(cache=True, _nrt=False)
def relative_displacement(R, row, n, r, z):
    """An element's relative displacement ``z_P - z_Q = W q + beta u`` (m) from its relative
    velocity row ``R[row]`` over ``z = [q, v, u, u', u'', ...]`` (whose coefficients on v and
    u' are W and beta): those coefficients applied to q and u."""
    d = 0.0
    for i in range(n):
        d += R[row, n + i] * z[i]
    for c in range(r):
        d += R[row, 2 * n + r + c] * z[2 * n + c]
    return d
