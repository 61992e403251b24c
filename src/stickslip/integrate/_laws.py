"""A learned slip law's network in the compiled kernels (one column of the slip-law table
``sl``, `stickslip.learned.LearnedLaw.table_column`): shared by the RK kernels (`_rk`) and the
exact treatment's slip columns (`_modes.slip_columns`)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def learned_magnitude(sl, j, av, s):
    """Element j's learned slip-force magnitude at speed ``av`` (m/s) slipping in direction
    ``s`` (+-1): ``f_scale (w2 . tanh(wv av / v_scale + ws s + b1) + b2)``."""
    H = int(sl[3, j])
    x = av / sl[4, j]
    acc = sl[6, j]
    for k in range(H):
        acc += sl[7 + 3 * H + k, j] * math.tanh(
            sl[7 + k, j] * x + sl[7 + H + k, j] * s + sl[7 + 2 * H + k, j])
    return sl[5, j] * acc
