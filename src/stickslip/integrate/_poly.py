"""Polynomials of one propagation cell (compiled): Taylor vectors and the first root of an
event function, with a guarantee that no root is skipped.

In a cell ``[t_a, t_a + h]`` every event function is ``g(sigma) = sum_k c_k sigma^k + r(sigma)``
(``sigma`` in [0, 1] the cell fraction, ``c_k`` its Taylor coefficients, ``|r| <= rem`` the
truncation and rounding bound). `first_root` finds the first ``sigma`` where ``g`` can reach 0:
an interval is excluded only when a *lower bound* of the polynomial on it -- its value and slope
at the left end minus the largest possible curvature, ``min(Q(lo), Q(lo) + Q'(lo) w -
M w^2 / 2)`` with ``M >= max |Q''|`` from the coefficients' magnitudes -- stays above ``rem``;
otherwise it is split. A root that the function only touches is found like any other (its
interval never passes the test); two roots inside one interval cannot hide. At a restart the
root at ``sigma = 0`` is known: the function is *deflated* -- ``Q = g / sigma^d``, ``d`` its
number of vanishing leading coefficients -- so the search looks for the next root, not the one
it starts on.
"""

from __future__ import annotations

from numba import njit

from ._linalg import fmax, fmin

KMAX = 40  # most Taylor terms of a cell (about 20 suffice for rho h <= 0.5)


@njit(cache=True, inline="always")
def settled(nrm, big, small):
    """The Taylor series' stopping rule: ``(big, small)`` after a term of size ``nrm`` --
    the largest term so far, and how many terms in a row fell below 1e-17 of it (two end
    the series)."""
    big = fmax(big, nrm)
    return big, small + 1 if nrm <= 1e-17 * big else 0


@njit(cache=True, inline="always")
def pval(c, off, K, s):
    """``sum_{k < K} c[off + k] s^k``."""
    v = 0.0
    for k in range(K - 1, -1, -1):
        v = v * s + c[off + k]
    return v


@njit(cache=True, inline="always")
def pder(c, off, K, s):
    v = 0.0
    for k in range(K - 1, 0, -1):
        v = v * s + k * c[off + k]
    return v


@njit(cache=True, inline="always")
def curvature_bound(c, off, K, hi):
    """``sum_k k (k-1) |c_k| hi^(k-2)``: bounds ``|Q''|`` on [0, hi]."""
    v = 0.0
    for k in range(K - 1, 1, -1):
        v = v * hi + k * (k - 1) * abs(c[off + k])
    return v


@njit(cache=True)
def _refine(c, off, K, lo, hi):
    """A root of Q in ``[lo, hi]`` given ``Q(lo) > 0 >= Q(hi)``: safeguarded Newton, to a
    bracket of a few ulps of the cell fraction. Returns a point where ``Q <= 0``.

    Newton converges from one side, so the bracket's other end would stay where it was: once
    the Newton step falls below the bracket tolerance, the next point is a tolerance across
    (doubling if rounding noise keeps it on the same side), which closes the bracket in one or
    two evaluations instead of the ~45 bisections it would take from the far end."""
    flo = pval(c, off, K, lo)
    fhi = pval(c, off, K, hi)
    s = lo + (hi - lo) * flo / (flo - fhi) if flo != fhi else 0.5 * (lo + hi)
    nudge = 1.0
    for _ in range(200):
        f = pval(c, off, K, s)
        if f <= 0.0:
            hi = s
        else:
            lo = s
        tol = 4e-16 * fmax(1.0, hi)
        if hi - lo <= tol:
            break
        d = pder(c, off, K, s)
        sn = s - f / d if d != 0.0 else 0.5 * (lo + hi)
        if abs(sn - s) < 0.5 * tol:
            sn = s + nudge * tol if f > 0.0 else s - nudge * tol
            nudge *= 2.0
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        s = sn
    return hi


@njit(cache=True)
def first_root(c, off, K, rem, stack):
    """The first ``s`` in (0, 1] where ``Q(s) = sum_k c[off + k] s^k`` can reach zero, given
    ``Q(0) > rem``; -1 if it cannot. ``rem`` bounds what Q may miss of the true function.
    ``stack``: work array (>= 2 * 64) of interval ends."""
    if pval(c, off, K, 0.0) <= rem:
        return 0.0
    if K <= 1:
        return -1.0
    stack[0] = 0.0
    stack[1] = 1.0
    top = 1
    while top > 0:
        top -= 1
        lo = stack[2 * top]
        hi = stack[2 * top + 1]
        w = hi - lo
        qlo = pval(c, off, K, lo)
        dlo = pder(c, off, K, lo)
        M = curvature_bound(c, off, K, hi)
        lb = fmin(qlo, qlo + dlo * w - 0.5 * M * w * w)
        if lb > rem:
            continue
        qhi = pval(c, off, K, hi)
        if qhi <= 0.0 and dlo + M * w <= 0.0:
            # Q decreases on all of [lo, hi] (Q' <= Q'(lo) + M w <= 0): its only root there is
            # the first one
            return _refine(c, off, K, lo, hi)
        mid = 0.5 * (lo + hi)
        if w < 1e-15 or top >= 62:
            # a touch below rem that cannot be resolved further: a (grazing) root here
            return hi if qhi <= rem else mid
        # right half below, left half on top (processed first: the first root wins)
        stack[2 * top] = mid
        stack[2 * top + 1] = hi
        top += 1
        stack[2 * top] = lo
        stack[2 * top + 1] = mid
        top += 1
    return -1.0


@njit(cache=True)
def leading_zeros(c, off, K, scale, off_s):
    """How many leading coefficients ``c[off + k]`` are zero within their rounding scale
    ``scale[off_s + k]`` (the size of the terms that make them): the degree of a root at 0."""
    for k in range(K):
        if abs(c[off + k]) > 64.0 * 2.220446049250313e-16 * scale[off_s + k] + 1e-300:
            return k
    return K



@njit(cache=True)
def hermite_min(f0, d0, f1, d1):
    """The minimum over [0, 1] of the cubic Hermite interpolant of values ``f0, f1`` and
    slopes ``d0, d1`` (per unit of the interval) at its ends."""
    a = 2.0 * (f0 - f1) + d0 + d1
    b = 3.0 * (f1 - f0) - 2.0 * d0 - d1
    c = d0
    lowest = fmin(f0, f1)
    # stationary points of H: 3a s^2 + 2b s + c = 0
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            sq = disc ** 0.5
            for r in ((-b + sq) / (3.0 * a), (-b - sq) / (3.0 * a)):
                if 0.0 < r < 1.0:
                    lowest = fmin(lowest, ((a * r + b) * r + c) * r + f0)
    elif b != 0.0:
        r = -c / (2.0 * b)
        if 0.0 < r < 1.0:
            lowest = fmin(lowest, (b * r + c) * r + f0)
    return lowest
