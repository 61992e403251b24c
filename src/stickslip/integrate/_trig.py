"""Sine and cosine of many harmonics at one instant, compiled and vectorized.

Every closed-form cell, event and output row needs ``sin(w_k t)`` and ``cos(w_k t)`` of every
harmonic of the track; on a 200-harmonic track the scalar libm calls were a third of a run.
`harmonics_at` computes them in one loop that LLVM vectorizes: the argument is reduced by
pi/2 in three parts (Cody-Waite: the first two parts have 33 significant bits, so their
products with the quadrant count are exact while it stays below 2**20) and the reduced
argument, within pi/4, goes through fdlibm's minimax polynomials of sine and cosine. The
result is within about one rounding of the exact value (absolute, for |w t| <= `REDUCE_MAX`;
``tests/integrate/test_trig.py`` holds it against numpy). Larger arguments fall back to
``math.sin``/``math.cos``.
"""

from __future__ import annotations

import math

from numba import njit

from ._linalg import fmax

TWO_OVER_PI = 0.63661977236758134308
PIO2_1 = 1.57079632673412561417e+00  # pi/2, first 33 bits
PIO2_2 = 6.07710050630396597660e-11  # the next 33 bits
PIO2_3 = 2.02226624879595063154e-21  # the rest
#: quadrant counts below 2**20 keep ``n * PIO2_1`` and ``n * PIO2_2`` exact
REDUCE_MAX = 2.0**19 * math.pi

S1 = -1.66666666666666324348e-01
S2 = 8.33333333332248946124e-03
S3 = -1.98412698298579493134e-04
S4 = 2.75573137070700676789e-06
S5 = -2.50507602534068634195e-08
S6 = 1.58969099521155010221e-10
C1 = 4.16666666666666019037e-02
C2 = -1.38888888888741095749e-03
C3 = 2.48015872894767294178e-05
C4 = -2.75573143513906633035e-07
C5 = 2.08757232129817482790e-09
C6 = -1.13596475577881948265e-11


@njit(cache=True, inline="always")
def sincos(x):
    """(sin x, cos x) for |x| <= REDUCE_MAX, branch-free (selects, so a loop vectorizes)."""
    n = math.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3
    z = r * r
    s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
    c = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))))
    q = n - 4.0 * math.floor(0.25 * n)  # the quadrant, 0..3
    sn = s if q == 0.0 else (c if q == 1.0 else (-s if q == 2.0 else -c))
    cs = c if q == 0.0 else (-s if q == 1.0 else (-c if q == 2.0 else s))
    return sn, cs


@njit(cache=True, inline="always")
def sin_cos(x):
    """(sin x, cos x) for any x: `sincos` within its range, libm beyond."""
    if abs(x) <= REDUCE_MAX:
        return sincos(x)
    return math.sin(x), math.cos(x)


@njit(cache=True, _nrt=False)
def harmonics_at(om, t, s):
    """``s[2k] = sin(om[k] t)``, ``s[2k + 1] = cos(om[k] t)`` for every harmonic."""
    harmonics_into(om, t, s)


@njit(cache=True, inline="always")
def harmonics_into(om, t, s):
    """`harmonics_at` inlined: in a loop compiled with reference counting, each call of a
    compiled function passing arrays costs an atomic increment and decrement per array --
    three times the sines' own cost on the seed's rows (perf)."""
    big = 0.0
    for k in range(om.size):
        big = fmax(big, abs(om[k]))
    if big * abs(t) <= REDUCE_MAX:
        for k in range(om.size):
            sn, cs = sincos(om[k] * t)
            s[2 * k] = sn
            s[2 * k + 1] = cs
    else:
        for k in range(om.size):
            s[2 * k] = math.sin(om[k] * t)
            s[2 * k + 1] = math.cos(om[k] * t)
