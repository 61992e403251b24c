"""Closed-form propagation between events (compiled), for harmonic and piecewise-polynomial
inputs: cells, output rows, the exclusion test and the root search.

Each mode is an exact linear system ``x' = At x`` with event functions ``g = Ex x + Es s``
(`_closed_data`). Cells: in each cell ``[t_a, t_a + h]`` (h <= 0.5 / rho, rho a bound of the
spectral radius of At and of the highest harmonic) the state is advanced either by a cached
``expm(At h)`` (standard cells, aligned with the output grid, built for a mode once its use pays
for it) or by the Taylor series of At (`taylor_vectors`). In every cell each event function
is either *excluded* -- the cubic Hermite interpolant of its values and slopes at both ends stays
above the largest error the interpolant can make, ``h^4 M4 / 384`` with M4 a rigorous bound of
its fourth derivative on the cell -- or its Taylor polynomial (with a rounding bound) is
searched by `_poly.first_root`, which cannot skip a root. A function that starts at zero (a
restart) is *deflated*. ``docs/exact.md`` gives the argument why no root pair can be missed.

`advance` is compiled without numba's reference counting (``_nrt=False``): it allocates
nothing -- the one allocating step of a cell, building a mode's cached propagators, is the
caller's (`advance` returns `LEVEL2` before that cell and resumes after). With it, every array
read out of a tuple or passed to an inlined helper inside the cell loop cost an atomic
increment and decrement: 13-31 % of a solve (the least of repeated runs, six cases).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..codes import MAX_STEPS, STEP_TOO_SMALL, SUCCESS
from ._closed_data import (
    CHEAP2, EPS, JMAX, knot_merge, knot_search, next_knot, poly_state, set_harmonics,
)
from ._inputs import SLOPE_ULPS, slope_scale
from ._linalg import dot, fmax, fmin
from ._modes import EV_ZERO, STICK, gridtime
from ._trig import sin_cos
from ._poly import (
    KMAX, first_root, hermite_min, leading_zeros, pder, pval, settled,
)

#: `advance`'s status "build the cached propagators of level-2 slot ``cc.l2of[slot]``, then call
#: me again with ``resume``" (internal: never a run's status)
LEVEL2 = -1
ZERO_ULPS = 64.0  # a value within this many roundings of its terms' scale is zero
CLEAR_ULPS = 6.4e4  # a slope beyond 1e3 times that is clearly nonzero
ROW_DOTS = 12  # `layout_term`: DOFs up to which the rows of v' are dot products
#: an event function at least this many times its largest possible fall over a cell above
#: zero is not evaluated on the cell (`advance`)
FAR = 4.0

#: the propagator's work arrays: closed states at the cell ends, harmonics, Taylor vectors and
#: their magnitudes, polynomial coefficients and scales, the root stack, event values and slopes
#: at the cell ends, zero tolerances, the bound of |x| over a cell, the row vector, three
#: per-harmonic scratch rows (values, slopes, powers), each channel's slope before a knot and
#: each harmonic's turn over one output interval (cos, sin), and the instant whose harmonics
#: ``sb`` holds as `set_harmonics` computes them (NaN if none: an event's, reused by the loop's
#: inputs and the restart), each channel's knot-search hint, a row's Taylor part, and for the
#: event functions far from zero (``far``: their values not evaluated since, `advance`) a
#: lower bound of each at the current instant (``lb``)
ClosedWork = namedtuple("ClosedWork", [
    "x", "xb", "sv", "sb", "srow", "wrow", "X", "Xa", "Pc", "Sc", "stack", "ga", "gb", "da",
    "db", "gtol", "xbar", "hv", "hd", "hp", "ul", "rc", "rs", "acc", "tsb", "kc", "yr", "lb",
    "far"])


@njit(cache=True)
def new_closed_work(nx, N, ne, R):
    nsw = 2 * N
    z = np.zeros
    return ClosedWork(
        z(nx), z(nx), z(nsw), z(nsw), z(nsw), z(nx + nsw), z((KMAX, nx)), z((KMAX, nx)),
        z(KMAX), z(KMAX), z(160), z(ne), z(ne), z(ne), z(ne), z(ne), z(nx), z(N), z(N), z(N),
        z(R), z(N), z(N), z((nx - 1 - 4 * R) // 2), np.full(1, np.nan),
        np.zeros(max(R, 1), np.int64), z(nx), z(ne), np.zeros(ne, np.bool_))


@njit(cache=True)
def row_turns(w, om, dt_out):
    """Each harmonic's turn over one output interval (``w.rc``, ``w.rs``: cos, sin), once per
    run: `advance` turns the harmonics from row to row by it."""
    for k in range(om.size):
        w.rs[k], w.rc[k] = sin_cos(om[k] * dt_out)


# ---------------------------------------------------------------------------------------------
# polynomials of a cell
# ---------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def harmonic_terms(Es, Ea, slot, e, s, om, h, K, P, S, hv, hd, hp):
    """Add the Taylor coefficients (in the cell fraction) of the harmonic part of event function
    ``e`` at ``s = s(t_a)`` over a cell of length ``h`` to ``P[:K]``, and their rounding scale
    ``|amplitude| (w h)^k / k!`` to ``S[:K]``. ``hv``/``hd``/``hp``: scratch (N,)."""
    N = om.size
    if N == 0:
        return
    for k in range(N):
        a = Es[slot, e, 2 * k]
        b = Es[slot, e, 2 * k + 1]
        sn = s[2 * k]
        cs = s[2 * k + 1]
        hv[k] = a * sn + b * cs  # value
        hd[k] = a * cs - b * sn  # derivative / w
        hp[k] = 1.0
    for j in range(K):
        q = j % 4
        acc = dot(hp, hv if q == 0 or q == 2 else hd, N, 0, False, False)
        sc = dot(Ea[slot, e], hp, N, 0, False, False)
        P[j] += acc if q < 2 else -acc
        S[j] += sc
        f = h / (j + 1)
        for k in range(N):
            hp[k] *= om[k] * f


@njit(cache=True, inline="always")
def layout_term(Ax, AdT, slot, X, k, f, n, n2, nx, acc, Br, forced, sv, om, h):
    """``X[k] = f At X[k-1]`` from the layout of At (`_closed_data.ClosedCache`): q' = v, the
    rows of v', each channel's generator shifted, the rows of the constant and of the third
    derivatives zero: from a fifth of the products on a four-channel vehicle (174 of 841).
    The rows of v': up to `ROW_DOTS` DOFs, one `_linalg.dot` per row of ``Ax`` (At's rows,
    contiguous; four partial sums side by side); beyond, the block stored transposed
    (``AdT``), its rows accumulated side by side over the columns, which pays once the rows
    fill several vector registers (the 24-body chain; measured both ways at run-time sizes:
    6 DOFs with 4 channels 137 -> 93 ns a term, 2 DOFs 30 -> 17, 24 DOFs 373 vs 489). With
    ``forced`` (a resonant harmonic) the forcing ``Br s(t)`` enters v' with the harmonics'
    exact derivatives. Returns the term's largest magnitude."""
    nrm = 0.0
    if n <= ROW_DOTS:
        for i in range(n):
            acc[i] = dot(Ax[slot, n + i], X[k - 1], nx, 0, False, False)
    else:
        for i in range(n):
            acc[i] = 0.0
        for c in range(n2 + 1):  # the dense columns in `_closed_data.mode_closed`'s order
            xc = X[k - 1, c]
            for i in range(n):
                acc[i] += AdT[slot, c, i] * xc
        c = n2 + 1
        for base in range(n2 + 1, nx, 4):
            for q in range(3):
                xc = X[k - 1, base + q]
                for i in range(n):
                    acc[i] += AdT[slot, c, i] * xc
                c += 1
    if forced:
        # (k-1)-th Taylor coefficient of s(t) in the cell fraction: rotated by k-1 quarter
        # turns, times (w h)^(k-1) / (k-1)!
        r4 = (k - 1) % 4
        for q in range(om.size):
            sn = sv[2 * q]
            cs = sv[2 * q + 1]
            wh = om[q] * h
            fac = 1.0
            for jj in range(k - 1):
                fac *= wh / (jj + 1)
            ds = sn if r4 == 0 else (cs if r4 == 1 else (-sn if r4 == 2 else -cs))
            dc = cs if r4 == 0 else (-sn if r4 == 1 else (-cs if r4 == 2 else sn))
            for i in range(n):
                a = Br[slot, n + i, 2 * q]
                b = Br[slot, n + i, 2 * q + 1]
                if a != 0.0 or b != 0.0:
                    acc[i] += (a * ds + b * dc) * fac
    for i in range(n):
        a = X[k - 1, n + i] * f
        b = acc[i] * f
        X[k, i] = a
        X[k, n + i] = b
        nrm = fmax(fmax(nrm, abs(a)), abs(b))
    X[k, n2] = 0.0
    for base in range(n2 + 1, nx, 4):
        for q in range(3):
            a = X[k - 1, base + q + 1] * f
            X[k, base + q] = a
            nrm = fmax(nrm, abs(a))
        X[k, base + 3] = 0.0
    return nrm


@njit(cache=True, _nrt=False)
def taylor_vectors(Ax, AdT, Br, forced, slot, x0, sv, om, h, X, n, nx, acc):
    """``X[k] = (h^k / k!) At^k x0`` (k = 0, 1, ...; `layout_term`, with a resonant harmonic's
    forcing if ``forced``) until two consecutive terms fall below 1e-17 of the largest;
    ``x(t_a + sigma h) = sum_k X[k] sigma^k``. Returns the number of terms. ``X`` is
    (KMAX, >= nx)."""
    n2 = 2 * n
    big = 0.0
    for i in range(nx):
        X[0, i] = x0[i]
        big = fmax(big, abs(x0[i]))
    small = 0
    K = 1
    for k in range(1, KMAX):
        nrm = layout_term(Ax, AdT, slot, X, k, h / k, n, n2, nx, acc, Br, forced, sv, om, h)
        K = k + 1
        big, small = settled(nrm, big, small)
        if small >= 2:
            break
    return K


@njit(cache=True, inline="always")
def abs_taylor(Aa, AaT, slot, x, h, Xa, K, nx, n, acc):
    """``Xa[k] = (h^k / k!) |At|^k |x0|``: the size of the terms that make each Taylor vector
    (their rounding scale; cancellation inside ``At^k x0`` cannot hide from it)."""
    for i in range(nx):
        Xa[0, i] = abs(x[i])
    for k in range(1, K):
        layout_term(Aa, AaT, slot, Xa, k, h / k, n, 2 * n, nx, acc, AaT, False, x, x, h)


@njit(cache=True, inline="always")
def event_polynomial(Ex, Es, Ea, slot, e, X, Xa, K, nx, s, om, h, P, S, hv, hd, hp):
    """Taylor coefficients ``P[:K]`` of event function e over a cell (state Taylor vectors X,
    harmonics at the cell start s) and the rounding scale ``S[:K]`` of each (from ``Xa``)."""
    for k in range(K):
        P[k] = dot(Ex[slot, e], X[k], nx, 0, False, False)
        S[k] = dot(Ex[slot, e], Xa[k], nx, 0, True, False)
    harmonic_terms(Es, Ea, slot, e, s, om, h, K, P, S, hv, hd, hp)


@njit(cache=True, inline="always")
def cell_root(Ex, Es, Ea, slot, e, X, Xa, K, nx, s, om, h, deflate, P, S, stack, hv, hd, hp):
    """First root in (0, 1] (cell fraction) of event function e on a cell; -1 if none; 0 if
    it goes negative at once (a deflated function whose first nonzero coefficient is
    negative). ``deflate``: 0 no, 1 at zero within rounding, 2 known to start at zero."""
    event_polynomial(Ex, Es, Ea, slot, e, X, Xa, K, nx, s, om, h, P, S, hv, hd, hp)
    # rounding bound of what the polynomial misses: the scale of its largest terms
    big = 0.0
    for k in range(K):
        big = fmax(big, S[k])
    rem = ZERO_ULPS * EPS * big + 1e-300
    d = 0
    if deflate > 0 or P[0] <= rem:
        # at zero at the cell start (known, or within the polynomial's rounding): its root
        # here is the one it starts on -- the direction it leaves zero decides
        d = leading_zeros(P, 0, K, S, 0)
        if d == 0 and (deflate == 2 or P[0] <= rem):
            d = 1
        if deflate == 2 and d == 1 and abs(P[1]) <= CLEAR_ULPS * EPS * S[1] + 1e-300:
            # a breakaway or reversal with equal static and kinetic limits starts with g' = 0
            # too (the force is continuous there), computed as the cancellation of every
            # force on the bodies: zero within 1e3 roundings, as in `deflated_clear`
            d = 2 + leading_zeros(P, 2, K - 2, S, 2)
        if d >= K:
            return -1.0  # identically zero here: it neither rises nor falls
        if P[d] < 0.0:
            return 0.0
    if d == 0:
        return first_root(P, 0, K, rem, stack)
    return first_root(P, d, K - d, rem, stack) if pval(P, d, K - d, 0.0) > rem else \
        first_root(P, d, K - d, 0.0, stack)


@njit(cache=True, inline="always")
def taylor(Ax, AdT, Br, taylor_only, wmax, slot, x, sv, om, h, X, nx, n2, acc):
    """Taylor vectors of the closed state over a cell, as many as the fastest harmonic needs
    too (the event functions' harmonic parts are expanded to the same order; the state's
    series may end sooner, e.g. a nilpotent mode: its further vectors are zero)."""
    K = taylor_vectors(Ax, AdT, Br, taylor_only[slot], slot, x, sv, om, h, X, n2 // 2, nx, acc)
    wh = wmax[slot] * h
    f = 1.0
    Kh = 1
    while Kh < KMAX and f > 1e-18:
        f *= wh / Kh
        Kh += 1
    while K < Kh:
        for i in range(nx):
            X[K, i] = 0.0
        K += 1
    return K


# ---------------------------------------------------------------------------------------------
# event functions at a point: value and slope, the deflated exclusion test
# ---------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def harmonic_vd(Es, slot, e, sv, om, k):
    """Harmonic k's term of event function e and of its time derivative (`value_slope`)."""
    a = Es[slot, e, 2 * k]
    b = Es[slot, e, 2 * k + 1]
    return a * sv[2 * k] + b * sv[2 * k + 1], om[k] * (a * sv[2 * k + 1] - b * sv[2 * k])


@njit(cache=True, inline="always")
def value_slope(Ex, Es, Dr, slot, e, x, sv, om, nx):
    """Event function e and its time derivative at the closed state x, harmonics sv (the
    harmonics in two partial sums each, even and odd ones, like `dot`)."""
    v = dot(Ex[slot, e], x, nx, 0, False, False)
    d = dot(Dr[slot, e], x, nx, 0, False, False)
    v0 = 0.0
    v1 = 0.0
    d0 = 0.0
    d1 = 0.0
    N = om.size
    k = 0
    while k + 2 <= N:
        p, q = harmonic_vd(Es, slot, e, sv, om, k)
        v0 += p
        d0 += q
        p, q = harmonic_vd(Es, slot, e, sv, om, k + 1)
        v1 += p
        d1 += q
        k += 2
    if k < N:
        p, q = harmonic_vd(Es, slot, e, sv, om, k)
        v0 += p
        d0 += q
    return v + (v0 + v1), d + (d0 + d1)


@njit(cache=True, inline="always")
def deflated_clear(Es, Ea, Dr, M2h, M4h, slot, e, x, sv, om, xbar, h, nx):
    """Whether event function e, at zero at the cell start, provably stays positive on the
    whole cell (0, h]: its first derivative c1 clearly positive with ``c1 - M2 h / 2 > 0``,
    or c1 zero within rounding and ``g2 / 2 + min(0, g3 h / 6) - M4 h^2 / 24 > 0`` (g2, g3
    its second and third derivatives: a breakaway with equal static and kinetic limits starts
    with g = g' = 0). M2, M4 bound the second and fourth derivatives over the cell (from the
    bound ``xbar`` of |x|)."""
    d1 = 0.0
    d2 = 0.0
    d3 = 0.0
    a1 = 0.0
    a2 = 0.0
    m2 = M2h[slot, e]
    m4 = M4h[slot, e]
    for i in range(nx):
        d1 += Dr[slot, e, i] * x[i]
        d2 += Dr[slot, e, 3 * nx + i] * x[i]
        d3 += Dr[slot, e, 4 * nx + i] * x[i]
        a1 += abs(Dr[slot, e, i] * x[i])
        a2 += abs(Dr[slot, e, 3 * nx + i] * x[i])
        m2 += Dr[slot, e, nx + i] * xbar[i]
        m4 += Dr[slot, e, 2 * nx + i] * xbar[i]
    for k in range(om.size):
        a = Es[slot, e, 2 * k]
        b = Es[slot, e, 2 * k + 1]
        sn = sv[2 * k]
        cs = sv[2 * k + 1]
        w = om[k]
        amp = Ea[slot, e, k]
        d1 += w * (a * cs - b * sn)
        d2 -= w * w * (a * sn + b * cs)
        d3 -= w * w * w * (a * cs - b * sn)
        a1 += w * amp
        a2 += w * w * amp
    tol1 = CLEAR_ULPS * EPS * a1 + 1e-300
    if d1 > tol1:
        return d1 - 0.5 * m2 * h > 0.0
    if d1 < -tol1:
        return False
    if d2 <= CLEAR_ULPS * EPS * a2 + 1e-300:
        return False
    return 0.5 * d2 + fmin(0.0, d3 * h / 6.0) - m4 * h * h / 24.0 > 0.0


@njit(cache=True, inline="always")
def excluded(Es, Ea, Dr, M2h, M4h, slot, e, x, sv, om, xbar, h, nx, ga, da, gb, db, gtol, za,
             forced):
    """Whether event function e provably has no root on the cell (module docstring): the
    cubic Hermite interpolant of its values ``ga``, ``gb`` and slopes ``da``, ``db`` at the
    ends stays above ``h^4 M4 / 384`` (M4 from the bound ``xbar`` of |x| over the cell), or,
    at zero at the start (``za``), `deflated_clear`. Never with a resonant harmonic's forcing
    (``forced``: no M4)."""
    if forced or (za == 0 and gb <= gtol):
        return False
    if za > 0:
        return gb > gtol and deflated_clear(Es, Ea, Dr, M2h, M4h, slot, e, x, sv, om, xbar, h,
                                            nx)
    m4 = M4h[slot, e] + dot(Dr[slot, e], xbar, nx, 2 * nx, False, False)
    return hermite_min(ga, da * h, gb, db * h) > m4 * (h * h * h * h / 384.0) + gtol


@njit(cache=True, inline="always")
def taylor_bound(X, K, nx, xbar):
    """``xbar = sum_k |X[k]|`` (with a margin for its rounding): a bound of |x| over the cell
    (``x(t_a + sigma h) = sum_k X[k] sigma^k``, 0 <= sigma <= 1)."""
    taylor_at(X, K, nx, 1.0, True, xbar)
    for i in range(nx):
        xbar[i] *= 1.000001


@njit(cache=True, inline="always")
def taylor_at(X, K, n, s, absolute, out):
    """``out[i] = sum_k X[k, i] s^k`` for i < n (``|X[k, i]|`` where `absolute`, a literal
    flag): Horner's rule, highest term first, term by term over the whole vector -- each
    entry's sum is one chain of K dependent steps, and the n chains run side by side (vector
    operations) instead of one after another. At ``s = 1`` it is the plain sum, the same
    numbers (``out * 1.0`` is exact)."""
    for i in range(n):
        out[i] = abs(X[K - 1, i]) if absolute else X[K - 1, i]
    for k in range(K - 2, -1, -1):
        for i in range(n):
            out[i] = out[i] * s + (abs(X[k, i]) if absolute else X[k, i])


# ---------------------------------------------------------------------------------------------
# entering a mode, rows, the mechanical state
# ---------------------------------------------------------------------------------------------
@njit(cache=True, _nrt=False)
def enter(ci, t, y, slot, ne, nx, n2, Pi, Ex, Es, Dr, Ah, x, sv, ga, da, gtol, za, kz, sb,
          tsb, kc, far):
    """The closed state at (t, y) in the mode of ``slot``: ``x = [y - Pi s, 1, p]``, and the
    event functions there: value, slope, zero tolerance and at-zero flag ``za`` (1: within
    rounding, 2: known to start at zero -- ``kz``, the relative velocity of an element that
    just broke away or reversed). The harmonics are ``sb``'s if it holds them at t
    (``tsb[0] == t``: a restart at the event just found). No function is ``far`` here."""
    om = ci.om  # read once (`advance`)
    nsw = 2 * om.size
    if tsb[0] == t:
        for k in range(nsw):
            sv[k] = sb[k]
    else:
        set_harmonics(om, t, sv)
    for i in range(n2):
        x[i] = y[i] - dot(Pi[slot, i], sv, nsw, 0, False, False)
    x[n2] = 1.0
    poly_state(ci.R, ci.bk, ci.coef, t, t + knot_merge(t), x, n2, False, kc)
    for e in range(ne):
        v, d = value_slope(Ex, Es, Dr, slot, e, x, sv, om, nx)
        sc = dot(Ex[slot, e], x, nx, 0, True, True) + Ah[slot, e]
        ga[e] = v
        da[e] = d
        # rounding of the value, and its slope times the rounding of the time itself (an
        # event instant is known to a few ulps of t: the function there to that much)
        gtol[e] = ZERO_ULPS * EPS * sc + 8.0 * EPS * abs(d * t) + 1e-300
        za[e] = 2 if kz[e] else (1 if abs(v) <= gtol[e] else 0)
        far[e] = False


@njit(cache=True, fastmath={"reassoc", "contract"}, _nrt=False)
def rows_cached(Yr, l2, nj, w, ys, row):
    """``ys[row + j] = Yr[l2, j] . w`` for j < nj (``w = [x, s]`` at the cell start): the
    output rows inside a standard cell, one contiguous dot product per output. Reassociating
    lets the compiler split each sum into several vector accumulators instead of one chain of
    dependent additions: 1.8x faster with 100 harmonics (205 terms), 1.4x on a 40-harmonic
    vehicle, even on the seed's 7 (measured). It changes the sum's rounding only, which is
    within the rows' own (the row is an output, never fed back into the state)."""
    nw = w.size
    n2 = ys.shape[1]
    for j in range(nj):
        for i in range(n2):
            a = 0.0
            for k in range(nw):
                a += Yr[l2, j, i, k] * w[k]
            ys[row + j, i] = a


@njit(cache=True, inline="always")
def pval_col(X, K, i, s):
    v = 0.0
    for k in range(K - 1, -1, -1):
        v = v * s + X[k, i]
    return v


@njit(cache=True, fastmath={"reassoc", "contract"}, _nrt=False)
def output_row(Pi, slot, yt, s, ys, row):
    """``ys[row] = yt + Pi s``: an output row from its homogeneous part and its harmonics,
    each sum reassociated into vector accumulators (as in `rows_cached`: the row is an
    output, never fed back into the state; 12 sums of 80 terms on the 40-harmonic vehicle)."""
    nsw = s.size
    for i in range(ys.shape[1]):
        a = 0.0
        for k in range(nsw):
            a += Pi[slot, i, k] * s[k]
        ys[row, i] = yt[i] + a


@njit(cache=True, inline="always")
def mechanical(x, sv, Pi, slot, n2, y):
    """``y = y~ + Pi s``: the mechanical state from the closed one."""
    nsw = sv.size
    for i in range(n2):
        y[i] = x[i] + dot(Pi[slot, i], sv, nsw, 0, False, False)


@njit(cache=True, _nrt=False)
def torn_at_knot(Gz, m, r, bk, coef, t, mode, ul, x, n2, torn, kc):
    """Mark the stuck elements an input's velocity jump at the knot t tears loose: their
    relative velocity jumps by ``Beta_j (u'+ - u'-)`` (the bodies' velocities are continuous),
    beyond the rounding of the two slopes (`_inputs.slope_scale`; ``ul``: each channel's
    slope before the knot, ``x``: the closed state after it). True if there is one. (``Gz``,
    ``m``, ``r``: the `ExactModel`'s; ``bk``, ``coef``: the `ClosedInput`'s -- arrays, not their
    tuples: this runs at every knot; ``kc``: `_closed_data.knot_search`'s hints.)"""
    R = bk.shape[0]
    anyt = False
    for j in range(m):
        if mode[j] != STICK:
            continue
        jmp = 0.0
        sc = 0.0
        for c in range(R):
            b = Gz[j, n2 + r + c]
            if b == 0.0:
                continue
            kk = knot_search(bk, c, t, False, kc) - 1
            terms = abs(ul[c])
            if 0 <= kk < bk.shape[1] - 1:
                terms = slope_scale(coef, kk + 1, t - bk[c, kk])
            ur = x[n2 + 1 + 4 * c + 1]
            jmp += b * (ur - ul[c])
            sc += abs(b) * (terms + abs(ur))
        if abs(jmp) > SLOPE_ULPS * EPS * sc + 1e-300:
            torn[j] = True
            anyt = True
    return anyt


@njit(cache=True, inline="always")
def last_end(T, step, k, limit):
    """The largest ``k' >= k`` with ``T + k' step <= limit`` (k if none): the last output row
    (``T = t0``, ``step = dt_out``) or sub-cell end (``T`` the interval's start, ``step`` the
    sub-cell) that a Taylor cell of length up to ``limit - t`` reaches."""
    kk = fmax(k, int((limit - T) / step))
    while kk > k and T + kk * step > limit:
        kk -= 1
    return kk


@njit(cache=True, inline="always")
def sub_index(t, T0, hstd):
    """The sub-cells of length ``hstd`` done at t in the output interval starting at T0."""
    return int(math.floor((t - T0) / hstd + 1e-9))


@njit(cache=True, _nrt=False)
def advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne, einfo,
            cc, w, za, kz, fire, torn, ts, ys, ms, isev, nrow, kg, counters, resume):
    """Advance in the mode of ``slot`` from (t, y) to the first event or t1 (module docstring):
    returns ``(status, t, nrow, kg, have_event)`` with y, ``fire`` (the functions firing) and
    ``torn`` (stuck elements an input's velocity jump tore loose) set at the event. Status
    `LEVEL2` at t: the next cell wants the mode's cached propagators, level-2 slot
    ``cc.l2of[slot]`` (assigned, not built); build them and call again at t with ``resume``
    (the closed state, harmonics and event values at t are then ``w``'s, not taken from y)."""
    x, xb, sv, sb, srow, wrow = w.x, w.xb, w.sv, w.sb, w.srow, w.wrow
    X, Xa, Pc, Sc, stack = w.X, w.Xa, w.Pc, w.Sc, w.stack
    ga, gb, da, db, gtol, xbar = w.ga, w.gb, w.da, w.db, w.gtol, w.xbar
    hv, hd, hp, ul, rc, rs, acc, tsb = w.hv, w.hd, w.hp, w.ul, w.rc, w.rs, w.acc, w.tsb
    kc, yr, lb, far = w.kc, w.yr, w.lb, w.far
    Ec, Bc, Yr, Ex, Es, Ea, Dr = cc.Ec, cc.Bc, cc.Yr, cc.Ex, cc.Es, cc.Ea, cc.Dr
    Br, Pi, M1h, M2h, M4h, Ah = cc.Br, cc.Pi, cc.M1h, cc.M2h, cc.M4h, cc.Ah
    Ax, Aa, AdT, AaT = cc.Ax, cc.Aa, cc.AdT, cc.AaT
    # the arrays read out of their tuples once, not inside the loops: each such read is an
    # atomic reference-count increment and decrement
    l2of, spent, owner2, used2, J2, hc2 = cc.l2of, cc.spent, cc.owner2, cc.used2, cc.J2, cc.hc2
    rotc, rots, taylor_only, wmax, hcell = cc.rotc, cc.rots, cc.taylor_only, cc.wmax, cc.hcell
    bk, coef, Gz = ci.bk, ci.coef, em.Gz
    m = em.m
    n2 = 2 * em.n
    N = ci.om.size
    nsw = 2 * N
    R = ci.R
    nx = n2 + 1 + 4 * R
    om = ci.om
    if not resume:
        enter(ci, t, y, slot, ne, nx, n2, Pi, Ex, Es, Dr, Ah, x, sv, ga, da, gtol, za, kz, sb,
              tsb, kc, far)
    hc = hcell[slot]
    forced = taylor_only[slot]
    # a standard cell: J output intervals (dt_out <= hcell), 1/nsub of one, or hcell
    if record:
        if dt_out <= hc:
            J = fmin(JMAX, int(hc / dt_out))
            hstd = J * dt_out
            nsub = 1
        else:
            J = 1
            nsub = int(math.ceil(dt_out / hc))
            hstd = dt_out / nsub
    else:
        J = 1
        nsub = 1
        hstd = hc
    # the price of a mode's cached propagators in flop-like units (three exponentials, the J
    # row propagators) -- twice their flop count: at 60 nx^3 the 10-DOF Barber wagon bought
    # propagators for modes it then left within a few cells (22-32 % slower, the 6-DOF vehicle
    # 5-12 %; the seed and 100 harmonics unchanged, measured)
    cost2 = 2.0 * (60.0 * nx * nx * nx + J * n2 * (nx + nsw) * nx)
    # a mode without cached propagators, too dear to buy them at once, goes by Taylor cells:
    # after an event, one to the last row (sub-cell end) within a cell length, not a short one
    # to the next row first (the 6-DOF vehicle's 954 events cost as many extra cells). It
    # holds for the whole call: `advance` returns as soon as the mode buys them
    by_taylor = l2of[slot] < 0 and cost2 > CHEAP2
    tknot = next_knot(R, bk, t + knot_merge(t), kc) if R > 0 else np.inf
    isub = 0  # with nsub > 1: sub-cells done in the current output interval
    if record and nsub > 1:
        T0 = gridtime(kg - 1, nint, t0, t1, dt_out)
        isub = sub_index(t, T0, hstd)
    n_cells = counters[0]
    while True:
        if n_cells >= max_cells:
            counters[0] = n_cells
            return MAX_STEPS, t, nrow, kg, False
        n_cells += 1
        tsb[0] = np.nan  # the cell changes sb
        # ---- where this cell ends ---------------------------------------------------------
        tg = gridtime(kg, nint, t0, t1, dt_out) if record else t1
        if record:
            if nsub == 1:
                at_grid = t == gridtime(kg - 1, nint, t0, t1, dt_out)
                aligned = at_grid and kg - 1 + J < nint
                if aligned:
                    tb = gridtime(kg - 1 + J, nint, t0, t1, dt_out)
                elif at_grid:  # the run's last rows: one Taylor cell over them
                    tb = fmin(t + hc, t1)
                elif by_taylor:  # after an event: one Taylor cell (above)
                    tb = gridtime(last_end(t0, dt_out, kg, t + hc), nint, t0, t1, dt_out)
                else:  # after an event: to the next row, where standard cells resume
                    tb = tg
            else:
                T0 = gridtime(kg - 1, nint, t0, t1, dt_out)
                aligned = kg < nint and abs(t - (T0 + isub * hstd)) <= 1e-12 * hstd
                nxt = isub + 1
                if by_taylor and not aligned:
                    nxt = last_end(T0, hstd, nxt, t + hc)
                tb = T0 + nxt * hstd if nxt < nsub else tg
        else:
            aligned = t + hstd < t1
            tb = t + hstd if aligned else t1
        if tb - t > hc * (1.0 + 1e-12):
            tb = t + hc
            aligned = False
        if tknot < tb - knot_merge(tb):
            aligned = False
            tb = tknot
        if tb > t1:
            tb = t1
            aligned = False
        # the cell ends at a knot: tknot itself, or within rounding of the cell's end (a row,
        # another channel's knot), which then takes the knot (`knot_merge`)
        dk = knot_merge(tb)
        atk = tknot <= tb + dk
        h = tb - t
        if not h > 0.0:
            counters[0] = n_cells
            return STEP_TOO_SMALL, t, nrow, kg, False
        # ---- propagate: cached propagators (standard cells) or the Taylor series -----------
        l2 = l2of[slot]
        use2 = aligned and not forced and abs(h - hstd) <= 1e-12 * hstd
        if use2 and l2 < 0 and (spent[slot] >= cost2 or cost2 <= CHEAP2):
            # the mode has paid for its cached propagators (ski rental), or they are cheap
            l2 = 0
            for q in range(owner2.size):
                if owner2[q] < 0:
                    l2 = q
                    break
                if used2[q] < used2[l2]:
                    l2 = q
            if owner2[l2] >= 0:
                l2of[owner2[l2]] = -1
            owner2[l2] = slot
            l2of[slot] = l2
            J2[l2] = J if (record and nsub == 1) else 1
            hc2[l2] = hstd
            counters[0] = n_cells - 1  # this cell is done after the build
            return LEVEL2, t, nrow, kg, False
        use2 = use2 and l2 >= 0
        if l2 >= 0:
            used2[l2] = n_cells
        K = 0
        if use2:
            for i in range(nx):
                xb[i] = dot(Ec[l2, i], x, nx, 0, False, False)
            for k in range(N):
                c = rotc[l2, k]
                s_ = rots[l2, k]
                a = sv[2 * k]
                b = sv[2 * k + 1]
                sb[2 * k] = a * c + b * s_
                sb[2 * k + 1] = b * c - a * s_
            if n_cells & 63 == 0:
                set_harmonics(om, tb, sb)  # the cached rotations drift: re-synchronize
            for i in range(nx):
                xbar[i] = dot(Bc[l2, i], x, nx, 0, False, True)
        else:
            K = taylor(Ax, AdT, Br, taylor_only, wmax, slot, x, sv, om, h, X, nx, n2, acc)
            counters[7] += 1
            spent[slot] += K * nx * nx
            taylor_at(X, K, nx, 1.0, False, xb)
            taylor_bound(X, K, nx, xbar)
            set_harmonics(om, tb, sb)
        if R > 0:
            # the generator exactly from the coefficients (no drift); at a knot the piece that
            # ends there (its left limit) -- the next piece is taken on below
            poly_state(R, bk, coef, tb, tb - dk if atk else tb, xb, n2, atk, kc)
        # ---- the exclusion test --------------------------------------------------------------
        # a function is excluded on the cell when the cubic Hermite interpolant of its values
        # and slopes at both ends stays above the largest error the interpolant can make,
        # h^4 M4 / 384 (M4 bounds the fourth derivative on the cell: |Ex At^4| times the bound
        # of |x| over the cell, plus the harmonics' w^4); the others are searched on their
        # Taylor polynomial, which cannot skip a root. Before that, a function far above zero
        # is excluded by the bound of its slope over the cell, M1 = |Ex At| xbar + the
        # harmonics' sum w_k |Es_k|: it falls by at most M1 h. Its values are then not
        # evaluated (``far``) and its lower bound ``lb`` is carried from cell to cell, until it
        # comes within FAR falls of zero (its values at the cell start are then evaluated) or
        # the next restart (`enter`) -- the harmonic terms are most of an evaluation
        need = False
        for e in range(ne):
            if not forced and za[e] == 0:
                lo = lb[e] if far[e] else ga[e]
                fall = (M1h[slot, e] + dot(Dr[slot, e], xbar, nx, 0, True, False)) * h * 1.000001
                if lo > FAR * fall + gtol[e]:
                    far[e] = True
                    lb[e] = lo - fall
                    fire[e] = False
                    continue
                if far[e]:
                    far[e] = False
                    ga[e], da[e] = value_slope(Ex, Es, Dr, slot, e, x, sv, om, nx)
            v, d = value_slope(Ex, Es, Dr, slot, e, xb, sb, om, nx)
            gb[e] = v
            db[e] = d
            fire[e] = not excluded(Es, Ea, Dr, M2h, M4h, slot, e, x, sv, om, xbar, h, nx, ga[e],
                                   da[e], v, d, gtol[e], za[e], forced)
            need = need or fire[e]  # (here: "to be searched"; no event has fired yet)
        sig = -1.0
        estar = -1
        if need and K == 0:
            # a standard cell: the Taylor vectors the search needs bound |x| over the cell
            # more tightly than expm(|At| h) |x_a| does -- with them, the functions that bound
            # could not exclude are tested again (1-10 % of the searches saved, measured)
            K = taylor(Ax, AdT, Br, taylor_only, wmax, slot, x, sv, om, h, X, nx, n2, acc)
            taylor_bound(X, K, nx, xbar)
            need = False
            for e in range(ne):
                if fire[e]:
                    fire[e] = not excluded(Es, Ea, Dr, M2h, M4h, slot, e, x, sv, om, xbar, h,
                                           nx, ga[e], da[e], gb[e], db[e], gtol[e], za[e],
                                           forced)
                    need = need or fire[e]
        if need:
            counters[8] += 1
            abs_taylor(Aa, AaT, slot, x, h, Xa, K, nx, n2 // 2, acc)
            for e in range(ne):
                if not fire[e]:
                    continue
                r_ = cell_root(Ex, Es, Ea, slot, e, X, Xa, K, nx, sv, om, h, za[e], Pc, Sc, stack,
                               hv, hd, hp)
                if r_ >= 0.0 and (sig < 0.0 or r_ < sig):
                    sig = r_
                    estar = e
        te = tb if sig < 0.0 else fmin(t + sig * h, tb)
        # ---- output rows inside the cell (up to the event) --------------------------------
        if record:
            if use2 and J2[l2] > 1:
                nj = 0
                for j in range(1, J):
                    tj = gridtime(kg + nj, nint, t0, t1, dt_out)
                    if tj > te or (sig >= 0.0 and tj >= te):
                        break
                    ts[nrow + nj] = tj
                    nj += 1
                if nj > 0:
                    for k in range(nx):
                        wrow[k] = x[k]
                    for k in range(nsw):
                        wrow[nx + k] = sv[k]
                    rows_cached(Yr, l2, nj, wrow, ys, nrow)
            else:
                nj = 0
                while kg + nj <= nint:
                    tj = gridtime(kg + nj, nint, t0, t1, dt_out)
                    if tj >= tb or tj > te or (sig >= 0.0 and tj >= te):
                        break
                    if nj == 0:
                        set_harmonics(om, tj, srow)
                    else:  # rows dt_out apart: the harmonics turned by one output interval
                        for k in range(N):
                            a = srow[2 * k]
                            b = srow[2 * k + 1]
                            srow[2 * k] = a * rc[k] + b * rs[k]
                            srow[2 * k + 1] = b * rc[k] - a * rs[k]
                    sq = (tj - t) / h
                    taylor_at(X, K, n2, sq, False, yr)
                    output_row(Pi, slot, yr, srow, ys, nrow + nj)
                    ts[nrow + nj] = tj
                    nj += 1
                spent[slot] += nj * n2 * (K + nsw + 20 * N)  # what cached rows would save
            for r_ in range(nrow, nrow + nj):
                for q in range(m):
                    ms[r_, q] = mode[q]
                isev[r_] = False
            nrow += nj
            kg += nj
        if sig >= 0.0:
            # ---- the event: the state there, and which functions fire together -------------
            taylor_at(X, K, nx, sig, False, xb)
            set_harmonics(om, te, sb)
            tsb[0] = te
            # those whose polynomial is, at the root, within its own rounding plus its slope
            # times the rounding of the instant fire with it (two roots closer than that are
            # one instant, decided jointly). Not within the first root's uncertainty: a
            # grazing first root is uncertain by far more than rounding, and a neighbour
            # still moving there must not be stopped with it (a velocity jump)
            window = 8.0 * EPS * fmax(abs(te), h) / h
            for e in range(ne):
                if e == estar:
                    fire[e] = True
                    continue
                if far[e]:  # above zero on the whole cell
                    fire[e] = False
                    continue
                v, d = value_slope(Ex, Es, Dr, slot, e, xb, sb, om, nx)
                if v > 1e3 * (gtol[e] + abs(d) * h * window) and za[e] == 0:
                    fire[e] = False  # clearly positive at the event
                    continue
                event_polynomial(Ex, Es, Ea, slot, e, X, Xa, K, nx, sv, om, h, Pc, Sc, hv,
                                 hd, hp)
                v = pval(Pc, 0, K, sig)
                tol_e = 64.0 * EPS * pval(Sc, 0, K, sig) + 1e-300
                fire[e] = za[e] != 2 and v <= tol_e + abs(pder(Pc, 0, K, sig)) * window
                if not fire[e]:
                    r2 = cell_root(Ex, Es, Ea, slot, e, X, Xa, K, nx, sv, om, h, za[e], Pc,
                                   Sc, stack, hv, hd, hp)
                    fire[e] = r2 >= 0.0 and r2 <= sig + window
            mechanical(xb, sb, Pi, slot, n2, y)
            counters[0] = n_cells
            return SUCCESS, te, nrow, kg, True
        # ---- no event in the cell: move on ----------------------------------------------------
        for i in range(nx):
            x[i] = xb[i]
        for k in range(nsw):
            sv[k] = sb[k]
        for e in range(ne):
            if far[e]:
                continue
            ga[e] = gb[e]
            da[e] = db[e]
            # a function still within rounding of zero (a restart a few ulps before a row,
            # say) stays deflated: its root here is the one it started on
            za[e] = 1 if abs(gb[e]) <= gtol[e] + 8.0 * EPS * abs(db[e] * tb) else 0
        t = tb
        if record:
            if nsub > 1:  # the sub-cells the cell ended in (one, or several after an event)
                isub = sub_index(t, gridtime(kg - 1, nint, t0, t1, dt_out), hstd)
            if kg <= nint and t == gridtime(kg, nint, t0, t1, dt_out):
                output_row(Pi, slot, x, sv, ys, nrow)
                ts[nrow] = t
                for q in range(m):
                    ms[nrow, q] = mode[q]
                isev[nrow] = False
                nrow += 1
                kg += 1
                isub = 0
        if t >= t1:
            mechanical(x, sv, Pi, slot, n2, y)
            counters[0] = n_cells
            return SUCCESS, t, nrow, kg, False
        if atk:
            # a knot: the next polynomial piece starts; value, slope or curvature may jump,
            # so the event functions are evaluated afresh (a function pushed below zero, or a
            # stuck element torn loose by a velocity jump, is an event now)
            mechanical(x, sv, Pi, slot, n2, y)
            for c in range(R):
                ul[c] = x[n2 + 1 + 4 * c + 1]  # the slope of the piece that ends here
            for e in range(ne):
                kz[e] = False
                if far[e]:  # its value before the knot, for the jump test below
                    gb[e], db[e] = value_slope(Ex, Es, Dr, slot, e, x, sv, om, nx)
            enter(ci, t, y, slot, ne, nx, n2, Pi, Ex, Es, Dr, Ah, x, sv, ga, da, gtol, za, kz, sb,
                  tsb, kc, far)
            tknot = next_knot(R, bk, t + dk, kc)
            jump = False
            for e in range(ne):
                # pushed below zero by a jump of the input (gb: the value before the knot);
                # a change within the rounding of the pieces' coefficients is no jump (a C2
                # spline's pieces meet to rounding) -- the function is then at zero there
                fire[e] = ga[e] < -gtol[e] and gb[e] - ga[e] > 1e3 * gtol[e]
                if ga[e] < -gtol[e] and not fire[e]:
                    za[e] = 1
                if fire[e] and einfo[slot, e, 1] == EV_ZERO:
                    # a slipping element driven through rest by the jump reverses at once
                    # (decided again from its velocity): it does not stick
                    torn[einfo[slot, e, 0]] = True
                    fire[e] = False
                jump = jump or fire[e] or torn[einfo[slot, e, 0]]
            if torn_at_knot(Gz, m, em.r, bk, coef, t, mode, ul, x, n2, torn, kc) or jump:
                counters[0] = n_cells
                return SUCCESS, t, nrow, kg, True
