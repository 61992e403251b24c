"""Closed-form propagation between events, for harmonic and piecewise-polynomial inputs.

In a friction mode the structure is linear and time-invariant: ``y' = A y + f + B w(t)`` (y =
[q, v], w = [u, u', u''], f the slip forces). Its input is a sum of harmonics plus a piecewise
cubic, and both have closed-form responses:

* harmonics: the particular solution ``Pi s(t)``, ``s = [sin w_k t, cos w_k t]_k``, with
  ``Pi_k`` from ``(i w_k I - A) P_k = B beta_k`` -- one small complex solve per harmonic and
  mode, so the cost per mode is O(N n^2 + n^3), not the exponential of a state that grows by
  two per harmonic. A harmonic at (or within 1e-7 of) a natural frequency of the mode has no
  such solution (resonance): it stays a forcing term, propagated with its secular growth by
  the mode's Taylor series;
* the piecewise cubic: the generator ``p_c = [u_c, u_c', u_c'', u_c''']`` of each channel's
  polynomial part is part of the state; between its knots it is exact, at a knot it takes the
  next piece's values (exact, from the coefficients).

So the state is ``x = [y~, 1, p_1 .. p_R]`` with ``y~ = y - Pi s`` and ``x' = At x`` exactly
(`mode_closed`). Cells: in each cell ``[t_a, t_a + h]`` (h <= 0.5 / rho, rho a bound of the
spectral radius of At and of the highest harmonic) the state is advanced either by a cached
``expm(At h)`` (standard cells, aligned with the output grid, built for a mode once its use pays
for it) or by the Taylor series of At (`_poly.taylor_vectors`). Every event function is
``g = Ex x + Es s``: in a standard cell a root is excluded when both ends are positive and
exceed the largest dip the function's curvature allows (``M2 h^2 / 8`` with ``M2`` bounded from
``|Ex At^2| expm(|At| h) |x_a|`` and the harmonics' ``w^2``), otherwise -- and in every Taylor
cell -- the function's Taylor polynomial is searched by `_poly.first_root`, which cannot skip a
root. ``docs/exact.md`` gives the argument.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..codes import MAX_STEPS, STEP_TOO_SMALL, SUCCESS
from ._linalg import csolve, expm, matmul, spectral_bound
from ._modes import STICK, fill_z, gridtime
from ._poly import KMAX, first_root, hermite_min, leading_zeros, pder, pval, taylor_vectors

H_RHO = 0.5  # cell length times the spectral bound: every component turns by <= 0.5 rad
CHEAP2 = 2e5  # cached propagators costing fewer flops than this are built at once
JMAX = 32  # most output rows one standard cell spans
RES_RCOND = 1e-7  # a harmonic this close to a mode's natural frequency is resonant
EPS = 2.220446049250313e-16


#: level-1 data of each mode slot (`mode_closed`) and the pool of level-2 propagators
#: (`mode_level2`): ``l2of[slot]`` / ``owner2[l2]`` link them, ``spent`` counts the Taylor work a
#: mode has cost (ski rental: its propagators are built once they would have paid off)
ClosedCache = namedtuple("ClosedCache", [
    "Ax", "Pi", "Br", "Ex", "Es", "Dr", "M2h", "M4h", "Ah", "rho", "wmax", "hcell",
    "taylor_only",
    "spent", "l2of", "owner2", "used2", "Ec", "Bc", "Yr", "rotc", "rots", "J2", "hc2"])

#: the propagator's work arrays: closed states at the cell ends, harmonics, Taylor vectors and
#: their magnitudes, polynomial coefficients and scales, the root stack, event values and slopes
#: at the cell ends, zero tolerances, the bound of |x| over a cell, the row vector
ClosedWork = namedtuple("ClosedWork", [
    "x", "xb", "sv", "sb", "srow", "wrow", "X", "Xa", "Pc", "Sc", "stack", "ga", "gb", "da",
    "db", "gtol", "xbar"])


@njit(cache=True)
def new_closed_cache(slots, slots2, nx, n2, N, ne, jrows):
    nsw = max(2 * N, 1)
    return ClosedCache(
        np.zeros((slots, nx, nx)), np.zeros((slots, n2, nsw)), np.zeros((slots, n2, nsw)),
        np.zeros((slots, ne, nx)), np.zeros((slots, ne, nsw)), np.zeros((slots, ne, 5 * nx)),
        np.zeros((slots, ne)), np.zeros((slots, ne)), np.zeros((slots, ne)), np.zeros(slots),
        np.zeros(slots),
        np.zeros(slots), np.zeros(slots, np.bool_), np.zeros(slots),
        np.full(slots, -1, np.int64), np.full(slots2, -1, np.int64), np.zeros(slots2, np.int64),
        np.zeros((slots2, nx, nx)), np.zeros((slots2, nx, nx)),
        np.zeros((slots2, jrows, nx + 2 * N, n2)), np.zeros((slots2, max(N, 1))),
        np.zeros((slots2, max(N, 1))), np.zeros(slots2, np.int64), np.zeros(slots2))


@njit(cache=True)
def new_closed_work(nx, N, ne):
    nsw = max(2 * N, 1)
    return ClosedWork(
        np.zeros(nx), np.zeros(nx), np.zeros(nsw), np.zeros(nsw), np.zeros(nsw),
        np.zeros(nx + 2 * N), np.zeros((KMAX, nx)), np.zeros((KMAX, nx)), np.zeros(KMAX),
        np.zeros(KMAX), np.zeros(160), np.zeros(ne), np.zeros(ne), np.zeros(ne), np.zeros(ne),
        np.zeros(ne), np.zeros(nx))


@njit(cache=True)
def harmonic_forcing(Om, k, r):
    """Complex amplitudes ``beta`` (3r) of the input vector's harmonic k:
    ``w_k(t) = Re(beta e^{i w t})`` with ``Om[:, 2k]`` the sin and ``Om[:, 2k+1]`` the cos
    column."""
    b = np.empty(3 * r, np.complex128)
    for i in range(3 * r):
        b[i] = Om[i, 2 * k + 1] - 1j * Om[i, 2 * k]
    return b


@njit(cache=True)
def mode_closed(slot, em, ci, mc, cc, t_span):
    """Level-1 closed-form data of the mode in ``slot`` (its z-rows ``Acc``, ``Ev`` built):
    ``Ax`` (At over x), ``Pi`` (particular solutions), ``Br`` (resonant forcing, y~' += Br s),
    ``Ex``/``Es`` (event rows over x and s), ``Dr`` (per event function ``[Ex At, |Ex At^2|,
    |Ex At^4|, Ex At^2, Ex At^3]``: its derivatives' rows and their bounds' rows),
    ``M2h``/``M4h``/``Ah`` (the harmonics' bounds of those derivatives and the size of each
    event function), ``rho``, the cell
    length ``hcell`` and ``taylor_only`` (a resonant harmonic: no cached propagators)."""
    Acc, Ev, nev = mc.Acc, mc.Ev, mc.nev
    Ax, Pi, Br, Ex, Es, Dr, M4h, Ah = cc.Ax, cc.Pi, cc.Br, cc.Ex, cc.Es, cc.Dr, cc.M4h, cc.Ah
    M2h = cc.M2h
    rho, hcell, taylor_only = cc.rho, cc.hcell, cc.taylor_only
    n = em.n
    n2 = 2 * n
    r = em.r
    nz = em.nz
    N = ci.om.size
    R = ci.R
    nx = n2 + 1 + 4 * R
    U = n2  # z columns of u, u', u''
    for i in range(nx):
        for k in range(nx):
            Ax[slot, i, k] = 0.0
    for i in range(n):
        Ax[slot, i, n + i] = 1.0
        for k in range(n2):
            Ax[slot, n + i, k] = Acc[slot, i, k]
        Ax[slot, n + i, n2] = Acc[slot, i, nz - 1]
        for c in range(R):
            base = n2 + 1 + 4 * c
            Ax[slot, n + i, base] = Acc[slot, i, U + c]
            Ax[slot, n + i, base + 1] = Acc[slot, i, U + r + c]
            Ax[slot, n + i, base + 2] = Acc[slot, i, U + 2 * r + c]
    for c in range(R):
        base = n2 + 1 + 4 * c
        Ax[slot, base, base + 1] = 1.0
        Ax[slot, base + 1, base + 2] = 1.0
        Ax[slot, base + 2, base + 3] = 1.0
    # particular solutions of the harmonics
    A = np.empty((n2, n2), np.complex128)
    resonant = False
    wmax = 0.0
    for k in range(N):
        w = ci.om[k]
        for i in range(n2):
            for j in range(n2):
                A[i, j] = -Ax[slot, i, j]
            A[i, i] += 1j * w
        beta = harmonic_forcing(ci.Om, k, r)
        bb = np.zeros(n2, np.complex128)
        for i in range(n):
            s = 0.0 + 0.0j
            for j in range(3 * r):
                s += Acc[slot, i, U + j] * beta[j]
            bb[n + i] = s
        P, rc = csolve(A, bb)
        amp = 0.0
        for i in range(n2):
            amp = max(amp, abs(bb[i]))
        if amp > 0.0:
            wmax = max(wmax, w)
        if rc < RES_RCOND and amp > 0.0:
            resonant = True
            for i in range(n2):
                Pi[slot, i, 2 * k] = 0.0
                Pi[slot, i, 2 * k + 1] = 0.0
                Br[slot, i, 2 * k] = -bb[i].imag  # Re(bb e^{iwt}) = Re bb cos - Im bb sin
                Br[slot, i, 2 * k + 1] = bb[i].real
        else:
            for i in range(n2):
                Pi[slot, i, 2 * k] = -P[i].imag
                Pi[slot, i, 2 * k + 1] = P[i].real
                Br[slot, i, 2 * k] = 0.0
                Br[slot, i, 2 * k + 1] = 0.0
    taylor_only[slot] = resonant
    # event rows over x and over s
    ne = nev[slot]
    for e in range(ne):
        for k in range(nx):
            Ex[slot, e, k] = 0.0
        for k in range(n2):
            Ex[slot, e, k] = Ev[slot, e, k]
        Ex[slot, e, n2] += Ev[slot, e, nz - 1]
        for c in range(R):
            base = n2 + 1 + 4 * c
            Ex[slot, e, base] = Ev[slot, e, U + c]
            Ex[slot, e, base + 1] = Ev[slot, e, U + r + c]
            Ex[slot, e, base + 2] = Ev[slot, e, U + 2 * r + c]
        m2 = 0.0
        m4 = 0.0
        ah = 0.0
        for k in range(N):
            for col in range(2):
                s = 0.0
                for i in range(n2):
                    s += Ev[slot, e, i] * Pi[slot, i, 2 * k + col]
                for j in range(3 * r):
                    s += Ev[slot, e, U + j] * ci.Om[j, 2 * k + col]
                Es[slot, e, 2 * k + col] = s
            a = math.hypot(Es[slot, e, 2 * k], Es[slot, e, 2 * k + 1])
            m2 += a * ci.om[k] ** 2
            m4 += a * ci.om[k] ** 4
            ah += a
        M2h[slot, e] = m2
        M4h[slot, e] = m4
        Ah[slot, e] = ah
    # Ex At (the derivative) and |Ex At^4| (the fourth derivative's bound)
    A1 = Ax[slot, :nx, :nx].copy()
    A2 = np.empty((nx, nx))
    A3 = np.empty((nx, nx))
    A4 = np.empty((nx, nx))
    matmul(A1, A1, A2)
    matmul(A2, A1, A3)
    matmul(A2, A2, A4)
    for e in range(ne):
        for k in range(nx):
            s1 = 0.0
            s2 = 0.0
            s3 = 0.0
            s4 = 0.0
            for i in range(nx):
                s1 += Ex[slot, e, i] * A1[i, k]
                s2 += Ex[slot, e, i] * A2[i, k]
                s3 += Ex[slot, e, i] * A3[i, k]
                s4 += Ex[slot, e, i] * A4[i, k]
            Dr[slot, e, k] = s1
            Dr[slot, e, nx + k] = abs(s2)
            Dr[slot, e, 2 * nx + k] = abs(s4)
            Dr[slot, e, 3 * nx + k] = s2
            Dr[slot, e, 4 * nx + k] = s3
    rb = spectral_bound(Ax[slot, :nx, :nx].copy())
    rho[slot] = rb
    cc.wmax[slot] = wmax
    hcell[slot] = H_RHO / max(rb, wmax, 1.0 / t_span)
    cc.spent[slot] = 0.0
    if cc.l2of[slot] >= 0:  # its old propagators belonged to another mode
        cc.owner2[cc.l2of[slot]] = -1
    cc.l2of[slot] = -1


@njit(cache=True)
def mode_level2(slot, l2, nx, n2, N, dt, J, hc, om, cc):
    """Cached propagators of the mode in ``slot`` (level-2 slot ``l2``): ``Ec = expm(At hc)``,
    ``Bc = expm(|At| hc)`` (the componentwise bound of the state over a cell), the rotation of
    the harmonics over a cell, and for ``J`` output rows per cell the row propagators
    ``Yr[l2, j-1] = [expm(At j dt)[:2n], Pi Rot(j dt)]`` over ``[x_a, s_a]``, stored
    transposed (``Yr[l2, j-1, k, i]``: consecutive outputs side by side, so a row is a few
    vector operations)."""
    Ax, Pi, Ec, Bc, Yr, rotc, rots = cc.Ax, cc.Pi, cc.Ec, cc.Bc, cc.Yr, cc.rotc, cc.rots
    A = Ax[slot, :nx, :nx].copy()
    E = expm(A * hc)
    Ab = np.abs(A) * hc
    B = expm(Ab)
    for i in range(nx):
        for k in range(nx):
            Ec[l2, i, k] = E[i, k]
            Bc[l2, i, k] = B[i, k]
    for k in range(N):
        rotc[l2, k] = math.cos(om[k] * hc)
        rots[l2, k] = math.sin(om[k] * hc)
    if J > 1:
        E1 = expm(A * dt)
        Y = np.empty((n2, nx))
        Yn = np.empty((n2, nx))
        for i in range(n2):
            for k in range(nx):
                Y[i, k] = E1[i, k]
        for j in range(1, J):
            for i in range(n2):
                for k in range(nx):
                    Yr[l2, j - 1, k, i] = Y[i, k]
            for k in range(N):
                c = math.cos(om[k] * j * dt)
                s = math.sin(om[k] * j * dt)
                for i in range(n2):
                    a = Pi[slot, i, 2 * k]
                    b = Pi[slot, i, 2 * k + 1]
                    # Pi_k [sin(th + wt), cos(th + wt)] = Pi_k Rot [sin th, cos th]
                    Yr[l2, j - 1, nx + 2 * k, i] = a * c - b * s
                    Yr[l2, j - 1, nx + 2 * k + 1, i] = a * s + b * c
            if j + 1 < J:
                matmul(Y, E1, Yn)
                for i in range(n2):
                    for k in range(nx):
                        Y[i, k] = Yn[i, k]


@njit(cache=True, inline="always")
def set_harmonics(om, t, s):
    for k in range(om.size):
        s[2 * k] = math.sin(om[k] * t)
        s[2 * k + 1] = math.cos(om[k] * t)


@njit(cache=True)
def poly_state(ci, t, x, n2, left=False):
    """The generator ``p_c`` (value and three derivatives) of each channel's polynomial part
    at t, exact from the piece's coefficients, into ``x``; at a knot the piece that starts
    there (or, with ``left``, the one that ends there)."""
    for c in range(ci.R):
        bk = ci.bk[c]
        nk = bk.size
        if left:
            kk = np.searchsorted(bk, t, side="left") - 1
        else:
            kk = np.searchsorted(bk, t, side="right") - 1
        if kk < 0:
            row = 0
            d = 0.0
        elif kk >= nk - 1:
            row = nk
            d = 0.0
        else:
            row = kk + 1
            d = t - bk[kk]
        a0 = ci.coef[row, 0]
        a1 = ci.coef[row, 1]
        a2 = ci.coef[row, 2]
        a3 = ci.coef[row, 3]
        base = n2 + 1 + 4 * c
        x[base] = a0 + d * (a1 + d * (a2 + d * a3))
        x[base + 1] = a1 + d * (2.0 * a2 + 3.0 * d * a3)
        x[base + 2] = 2.0 * a2 + 6.0 * d * a3
        x[base + 3] = 6.0 * a3


@njit(cache=True)
def next_knot(ci, t):
    """The first knot time (over all channels, delays included) strictly after ``t``."""
    best = np.inf
    for c in range(ci.R):
        bk = ci.bk[c]
        kk = np.searchsorted(bk, t, side="right")
        if kk < bk.size:
            best = min(best, bk[kk])
    return best


@njit(cache=True)
def harmonic_coefficients(Es, slot, e, s, om, h, K, P, off):
    """Add the Taylor coefficients (in the cell fraction) of the harmonic part of event
    function ``e`` at ``s = s(t_a)`` over a cell of length ``h`` to ``P[off:off + K]``."""
    for k in range(om.size):
        a = Es[slot, e, 2 * k]
        b = Es[slot, e, 2 * k + 1]
        if a == 0.0 and b == 0.0:
            continue
        sn = s[2 * k]
        cs = s[2 * k + 1]
        c0 = a * sn + b * cs  # value
        d0 = a * cs - b * sn  # derivative / w
        wh = om[k] * h
        f = 1.0
        for j in range(K):
            q = j % 4
            v = c0 if q == 0 else (d0 if q == 1 else (-c0 if q == 2 else -d0))
            P[off + j] += f * v
            f *= wh / (j + 1)


@njit(cache=True)
def harmonic_scale(Es, slot, e, om, h, K, S, off):
    """Rounding scale of each harmonic Taylor coefficient: ``|amplitude| (w h)^k / k!``."""
    for k in range(om.size):
        a = math.hypot(Es[slot, e, 2 * k], Es[slot, e, 2 * k + 1])
        wh = om[k] * h
        f = 1.0
        for j in range(K):
            S[off + j] += f * a
            f *= wh / (j + 1)


@njit(cache=True)
def abs_taylor(Ax, slot, x, h, Xa, K, nx):
    """``Xa[k] = (h^k / k!) |At|^k |x0|``: the size of the terms that make each Taylor vector
    (their rounding scale; cancellation inside ``At^k x0`` cannot hide from it)."""
    for i in range(nx):
        Xa[0, i] = abs(x[i])
    for k in range(1, K):
        f = h / k
        for i in range(nx):
            s = 0.0
            for j in range(nx):
                s += abs(Ax[slot, i, j]) * Xa[k - 1, j]
            Xa[k, i] = s * f


@njit(cache=True)
def event_polynomial(Ex, Es, slot, e, X, Xa, K, nx, s, om, h, P, S):
    """Taylor coefficients ``P[:K]`` of event function e over a cell (state Taylor vectors X,
    harmonics at the cell start s) and the rounding scale ``S[:K]`` of each (from ``Xa``)."""
    for k in range(K):
        v = 0.0
        sc = 0.0
        for i in range(nx):
            v += Ex[slot, e, i] * X[k, i]
            sc += abs(Ex[slot, e, i]) * Xa[k, i]
        P[k] = v
        S[k] = sc
    harmonic_coefficients(Es, slot, e, s, om, h, K, P, 0)
    harmonic_scale(Es, slot, e, om, h, K, S, 0)


@njit(cache=True)
def cell_root(Ex, Es, slot, e, X, Xa, K, nx, s, om, h, deflate, P, S, stack):
    """First root in (0, 1] (cell fraction) of event function e on a cell; -1 if none; 0 if
    it goes negative at once (a deflated function whose first nonzero coefficient is
    negative). ``deflate``: 0 no, 1 at zero within rounding, 2 known to start at zero."""
    event_polynomial(Ex, Es, slot, e, X, Xa, K, nx, s, om, h, P, S)
    d = 0
    if deflate > 0:
        d = leading_zeros(P, 0, K, S, 0)
        if deflate == 2 and d <= 1:
            # known to start at zero: a breakaway or reversal with equal static and kinetic
            # limits starts with g' = 0 too (the force is continuous there), computed as the
            # cancellation of every force on the bodies: zero within 1e3 roundings, as in
            # `deflated_clear`
            d = 1
            if abs(P[1]) <= 6.4e4 * EPS * S[1] + 1e-300:
                d = 2 + leading_zeros(P, 2, K - 2, S, 2)
        if d >= K:
            return -1.0  # identically zero here: it neither rises nor falls
        if P[d] < 0.0:
            return 0.0
    # rounding bound of what the polynomial misses: the scale of its largest terms
    big = 0.0
    for k in range(K):
        big = max(big, S[k])
    rem = 64.0 * EPS * big + 1e-300
    if d == 0:
        return first_root(P, 0, K, rem, stack)
    return first_root(P, d, K - d, rem, stack) if pval(P, d, K - d, 0.0) > rem else \
        first_root(P, d, K - d, 0.0, stack)


# ---------------------------------------------------------------------------------------------
# advancing: cells, rows, the exclusion test, the root search
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def taylor(cc, slot, x, sv, om, h, X, nx, n2):
    """Taylor vectors of the closed state over a cell, as many as the fastest harmonic needs
    too (the event functions' harmonic parts are expanded to the same order; the state's
    series may end sooner, e.g. a nilpotent mode: its further vectors are zero)."""
    N = om.size
    if cc.taylor_only[slot]:
        K = _taylor_forced(cc, slot, x, sv, om, h, X, nx, n2)
    else:
        K = taylor_vectors(cc.Ax[slot], x, h, X, nx)
    wh = cc.wmax[slot] * h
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


@njit(cache=True)
def _taylor_forced(cc, slot, x, sv, om, h, X, nx, n2):
    """Taylor vectors with a resonant harmonic: its forcing ``Br s(t)`` enters the recursion
    with the harmonics' exact derivatives."""
    Ax, Br = cc.Ax, cc.Br
    N = om.size
    big = 0.0
    for i in range(nx):
        X[0, i] = x[i]
        big = max(big, abs(x[i]))
    small = 0
    K = 1
    for k in range(1, KMAX):
        f = h / k
        nrm = 0.0
        for i in range(nx):
            s = 0.0
            for j in range(nx):
                s += Ax[slot, i, j] * X[k - 1, j]
            if i < n2:
                # (k-1)-th Taylor coefficient of s(t) in the cell fraction: rotated by k-1
                # quarter turns, times (w h)^(k-1) / (k-1)!
                for q in range(N):
                    a = Br[slot, i, 2 * q]
                    b = Br[slot, i, 2 * q + 1]
                    if a == 0.0 and b == 0.0:
                        continue
                    sn = sv[2 * q]
                    cs = sv[2 * q + 1]
                    wh = om[q] * h
                    fac = 1.0
                    for jj in range(k - 1):
                        fac *= wh / (jj + 1)
                    r4 = (k - 1) % 4
                    ds = sn if r4 == 0 else (cs if r4 == 1 else (-sn if r4 == 2 else -cs))
                    dc = cs if r4 == 0 else (-sn if r4 == 1 else (-cs if r4 == 2 else sn))
                    s += (a * ds + b * dc) * fac / h
            s *= f
            X[k, i] = s
            nrm = max(nrm, abs(s))
        K = k + 1
        big = max(big, nrm)
        if nrm <= 1e-17 * big:
            small += 1
            if small >= 2:
                break
        else:
            small = 0
    return K


@njit(cache=True, inline="always")
def value_slope(cc, slot, e, x, sv, om, nx):
    """Event function e and its time derivative at the closed state x, harmonics sv."""
    Ex, Es, Dr = cc.Ex, cc.Es, cc.Dr
    v = 0.0
    d = 0.0
    for i in range(nx):
        v += Ex[slot, e, i] * x[i]
        d += Dr[slot, e, i] * x[i]
    for k in range(om.size):
        a = Es[slot, e, 2 * k]
        b = Es[slot, e, 2 * k + 1]
        v += a * sv[2 * k] + b * sv[2 * k + 1]
        d += om[k] * (a * sv[2 * k + 1] - b * sv[2 * k])
    return v, d


@njit(cache=True)
def deflated_clear(cc, slot, e, x, sv, om, xbar, h, nx):
    """Whether event function e, at zero at the cell start, provably stays positive on the
    whole cell (0, h]: its first derivative c1 clearly positive with ``c1 - M2 h / 2 > 0``,
    or c1 zero within rounding and ``g2 / 2 + min(0, g3 h / 6) - M4 h^2 / 24 > 0`` (g2, g3
    its second and third derivatives: a breakaway with equal static and kinetic limits starts
    with g = g' = 0). M2, M4 bound the second and fourth derivatives over the cell (from the
    bound ``xbar`` of |x|)."""
    Dr = cc.Dr
    Es = cc.Es
    d1 = 0.0
    d2 = 0.0
    d3 = 0.0
    a1 = 0.0
    a2 = 0.0
    m2 = cc.M2h[slot, e]
    m4 = cc.M4h[slot, e]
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
        amp = math.hypot(a, b)
        d1 += w * (a * cs - b * sn)
        d2 -= w * w * (a * sn + b * cs)
        d3 -= w * w * w * (a * cs - b * sn)
        a1 += w * amp
        a2 += w * w * amp
    tol1 = 6.4e4 * EPS * a1 + 1e-300  # 1e3 roundings: "clearly" nonzero
    if d1 > tol1:
        return d1 - 0.5 * m2 * h > 0.0
    if d1 < -tol1:
        return False
    if d2 <= 6.4e4 * EPS * a2 + 1e-300:
        return False
    return 0.5 * d2 + min(0.0, d3 * h / 6.0) - m4 * h * h / 24.0 > 0.0


@njit(cache=True)
def enter(ci, t, y, slot, ne, nx, n2, cc, w, za, kz):
    """The closed state at (t, y) in the mode of ``slot``: ``x = [y - Pi s, 1, p]``, and the
    event functions there: value, slope, zero tolerance and at-zero flag ``za`` (1: within
    rounding, 2: known to start at zero -- ``kz``, the relative velocity of an element that
    just broke away or reversed)."""
    x, sv = w.x, w.sv
    nsw = 2 * ci.om.size
    set_harmonics(ci.om, t, sv)
    for i in range(n2):
        s = y[i]
        for k in range(nsw):
            s -= cc.Pi[slot, i, k] * sv[k]
        x[i] = s
    x[n2] = 1.0
    poly_state(ci, t, x, n2)
    for e in range(ne):
        v, d = value_slope(cc, slot, e, x, sv, ci.om, nx)
        sc = 0.0
        for i in range(nx):
            sc += abs(cc.Ex[slot, e, i] * x[i])
        sc += cc.Ah[slot, e]
        w.ga[e] = v
        w.da[e] = d
        # rounding of the value, and its slope times the rounding of the time itself (an
        # event instant is known to a few ulps of t: the function there to that much)
        w.gtol[e] = 64.0 * EPS * sc + 8.0 * EPS * abs(d * t) + 1e-300
        za[e] = 2 if kz[e] else (1 if abs(v) <= w.gtol[e] else 0)


@njit(cache=True)
def rows_cached(Yr, l2, nj, w, ys, row):
    """``ys[row + j] = Yr[l2, j] . w`` for j < nj (``w = [x, s]`` at the cell start): the
    output rows inside a standard cell. Four outputs at a time in scalar accumulators --
    independent chains the CPU overlaps and the compiler packs into one vector (the old
    row kernel: 2.5x faster than one dot product per output, measured)."""
    nw = w.size
    n2 = ys.shape[1]
    nb = n2 - n2 % 4
    for j in range(nj):
        r = row + j
        for i in range(0, nb, 4):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            for k in range(nw):
                wk = w[k]
                a0 += Yr[l2, j, k, i] * wk
                a1 += Yr[l2, j, k, i + 1] * wk
                a2 += Yr[l2, j, k, i + 2] * wk
                a3 += Yr[l2, j, k, i + 3] * wk
            ys[r, i] = a0
            ys[r, i + 1] = a1
            ys[r, i + 2] = a2
            ys[r, i + 3] = a3
        for i in range(nb, n2):
            a0 = 0.0
            for k in range(nw):
                a0 += Yr[l2, j, k, i] * w[k]
            ys[r, i] = a0


@njit(cache=True, inline="always")
def pval_col(X, K, i, s):
    v = 0.0
    for k in range(K - 1, -1, -1):
        v = v * s + X[k, i]
    return v


@njit(cache=True)
def mechanical(x, sv, cc, slot, n2, y):
    """``y = y~ + Pi s``: the mechanical state from the closed one."""
    nsw = sv.size
    for i in range(n2):
        s = x[i]
        for k in range(nsw):
            s += cc.Pi[slot, i, k] * sv[k]
        y[i] = s


@njit(cache=True)
def stuck_torn(em, ki, t, y, mode, n2, torn):
    """Mark the stuck elements whose relative velocity left zero (an input's velocity jump);
    True if there is one."""
    z = np.zeros(em.nz)
    fill_z(t, y, n2, ki, z)
    anyt = False
    for j in range(em.m):
        if mode[j] == STICK:
            g = 0.0
            sc = 0.0
            for i in range(em.nz):
                g += em.Gz[j, i] * z[i]
                sc += abs(em.Gz[j, i] * z[i])
            if abs(g) > 1e3 * 64.0 * EPS * sc + 1e-300:
                torn[j] = True
                anyt = True
    return anyt


@njit(cache=True)
def advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne, cc, w,
            za, kz, fire, torn, ts, ys, ms, isev, nrow, kg, counters):
    """Advance in the mode of ``slot`` from (t, y) to the first event or t1 (module docstring):
    returns ``(status, t, nrow, kg, have_event)`` with y, ``fire`` (the functions firing) and
    ``torn`` (stuck elements an input's velocity jump tore loose) set at the event."""
    x, xb, sv, sb, srow, wrow = w.x, w.xb, w.sv, w.sb, w.srow, w.wrow
    X, Xa, Pc, Sc, stack = w.X, w.Xa, w.Pc, w.Sc, w.stack
    ga, gb, da, db, gtol, xbar = w.ga, w.gb, w.da, w.db, w.gtol, w.xbar
    Ec, Bc, Yr, Ex, Es, Dr, M4h = cc.Ec, cc.Bc, cc.Yr, cc.Ex, cc.Es, cc.Dr, cc.M4h
    m = em.m
    n2 = 2 * em.n
    N = ci.om.size
    nsw = 2 * N
    R = ci.R
    nx = n2 + 1 + 4 * R
    om = ci.om
    enter(ci, t, y, slot, ne, nx, n2, cc, w, za, kz)
    hc = cc.hcell[slot]
    forced = cc.taylor_only[slot]
    # a standard cell: J output intervals (dt_out <= hcell), 1/nsub of one, or hcell
    if record:
        if dt_out <= hc:
            J = min(JMAX, int(hc / dt_out))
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
    cost2 = 60.0 * nx * nx * nx + J * n2 * (nx + nsw) * nx
    tknot = next_knot(ci, t) if R > 0 else np.inf
    isub = 0  # with nsub > 1: sub-cells done in the current output interval
    if record and nsub > 1:
        T0 = gridtime(kg - 1, nint, t0, t1, dt_out)
        isub = int(math.floor((t - T0) / hstd + 1e-9))
    n_cells = counters[0]
    while True:
        if n_cells >= max_cells:
            counters[0] = n_cells
            return MAX_STEPS, t, nrow, kg, False
        n_cells += 1
        # ---- where this cell ends ---------------------------------------------------------
        tg = gridtime(kg, nint, t0, t1, dt_out) if record else t1
        if record:
            if nsub == 1:
                at_grid = t == gridtime(kg - 1, nint, t0, t1, dt_out)
                aligned = at_grid and kg - 1 + J < nint
                if aligned:
                    tb = gridtime(kg - 1 + J, nint, t0, t1, dt_out)
                elif at_grid:  # the run's last rows: one Taylor cell over them
                    tb = min(t + hc, t1)
                else:  # after an event: to the next row, where standard cells resume
                    tb = tg
            else:
                T0 = gridtime(kg - 1, nint, t0, t1, dt_out)
                tb = T0 + (isub + 1) * hstd if isub + 1 < nsub else tg
                aligned = kg < nint and abs(t - (T0 + isub * hstd)) <= 1e-12 * hstd
        else:
            aligned = t + hstd < t1
            tb = t + hstd if aligned else t1
        if tb - t > hc * (1.0 + 1e-12):
            tb = t + hc
            aligned = False
        if tknot <= tb:
            if tknot < tb:
                aligned = False
            tb = tknot
        if tb > t1:
            tb = t1
            aligned = False
        h = tb - t
        if not h > 0.0:
            counters[0] = n_cells
            return STEP_TOO_SMALL, t, nrow, kg, False
        # ---- propagate: cached propagators (standard cells) or the Taylor series -----------
        l2 = cc.l2of[slot]
        use2 = aligned and not forced and abs(h - hstd) <= 1e-12 * hstd
        if use2 and l2 < 0 and (cc.spent[slot] >= cost2 or cost2 <= CHEAP2):
            # the mode has paid for its cached propagators (ski rental), or they are cheap
            l2 = 0
            for q in range(cc.owner2.size):
                if cc.owner2[q] < 0:
                    l2 = q
                    break
                if cc.used2[q] < cc.used2[l2]:
                    l2 = q
            if cc.owner2[l2] >= 0:
                cc.l2of[cc.owner2[l2]] = -1
            cc.owner2[l2] = slot
            cc.l2of[slot] = l2
            cc.J2[l2] = J if (record and nsub == 1) else 1
            cc.hc2[l2] = hstd
            mode_level2(slot, l2, nx, n2, N, dt_out, cc.J2[l2], hstd, om, cc)
            counters[6] += 1
        use2 = use2 and l2 >= 0
        if l2 >= 0:
            cc.used2[l2] = n_cells
        K = 0
        if use2:
            for i in range(nx):
                v = 0.0
                for k in range(nx):
                    v += Ec[l2, i, k] * x[k]
                xb[i] = v
            for k in range(N):
                c = cc.rotc[l2, k]
                s_ = cc.rots[l2, k]
                a = sv[2 * k]
                b = sv[2 * k + 1]
                sb[2 * k] = a * c + b * s_
                sb[2 * k + 1] = b * c - a * s_
            if n_cells & 63 == 0:
                set_harmonics(om, tb, sb)  # the cached rotations drift: re-synchronize
            for i in range(nx):
                v = 0.0
                for k in range(nx):
                    v += Bc[l2, i, k] * abs(x[k])
                xbar[i] = v
        else:
            K = taylor(cc, slot, x, sv, om, h, X, nx, n2)
            counters[7] += 1
            cc.spent[slot] += K * nx * nx
            for i in range(nx):
                v = 0.0
                a = 0.0
                for k in range(K - 1, -1, -1):
                    v += X[k, i]
                    a += abs(X[k, i])
                xb[i] = v
                xbar[i] = 1.000001 * a
            set_harmonics(om, tb, sb)
        if R > 0:
            # the generator exactly from the coefficients (no drift); at a knot the piece that
            # ends there (its left limit) -- the next piece is taken on below
            poly_state(ci, tb, xb, n2, tb == tknot)
        # ---- the exclusion test --------------------------------------------------------------
        # a function is excluded on the cell when the cubic Hermite interpolant of its values
        # and slopes at both ends stays above the largest error the interpolant can make,
        # h^4 M4 / 384 (M4 bounds the fourth derivative on the cell: |Ex At^4| times the bound
        # of |x| over the cell, plus the harmonics' w^4); the others are searched on their
        # Taylor polynomial, which cannot skip a root
        need = False
        h4 = h * h * h * h / 384.0
        for e in range(ne):
            v, d = value_slope(cc, slot, e, xb, sb, om, nx)
            gb[e] = v
            db[e] = d
            bad = za[e] > 0 or forced or v <= gtol[e]
            if not bad:
                m4 = M4h[slot, e]
                for i in range(nx):
                    m4 += Dr[slot, e, 2 * nx + i] * xbar[i]
                bad = hermite_min(ga[e], da[e] * h, v, d * h) <= m4 * h4 + gtol[e]
            elif za[e] > 0 and not forced and v > gtol[e]:
                bad = not deflated_clear(cc, slot, e, x, sv, om, xbar, h, nx)
            fire[e] = bad  # (here: "to be searched"; no event has fired yet)
            need = need or bad
        sig = -1.0
        estar = -1
        if need:
            if K == 0:
                K = taylor(cc, slot, x, sv, om, h, X, nx, n2)
            counters[8] += 1
            abs_taylor(cc.Ax, slot, x, h, Xa, K, nx)
            for e in range(ne):
                if not fire[e]:
                    continue
                r_ = cell_root(Ex, Es, slot, e, X, Xa, K, nx, sv, om, h, za[e], Pc, Sc, stack)
                if r_ >= 0.0 and (sig < 0.0 or r_ < sig):
                    sig = r_
                    estar = e
        te = tb if sig < 0.0 else min(t + sig * h, tb)
        # ---- output rows inside the cell (up to the event) --------------------------------
        if record:
            if use2 and cc.J2[l2] > 1:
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
                    set_harmonics(om, tj, srow)
                    sq = (tj - t) / h
                    for i in range(n2):
                        v = pval_col(X, K, i, sq)
                        for k in range(nsw):
                            v += cc.Pi[slot, i, k] * srow[k]
                        ys[nrow + nj, i] = v
                    ts[nrow + nj] = tj
                    nj += 1
            for r_ in range(nrow, nrow + nj):
                for q in range(m):
                    ms[r_, q] = mode[q]
                isev[r_] = False
            nrow += nj
            kg += nj
        if sig >= 0.0:
            # ---- the event: the state there, and which functions fire together -------------
            for i in range(nx):
                xb[i] = pval_col(X, K, i, sig)
            set_harmonics(om, te, sb)
            # those whose polynomial is, at the root, within its own rounding plus its slope
            # times the rounding of the instant fire with it (two roots closer than that are
            # one instant, decided jointly). Not within the first root's uncertainty: a
            # grazing first root is uncertain by far more than rounding, and a neighbour
            # still moving there must not be stopped with it (a velocity jump)
            window = 8.0 * EPS * max(abs(te), h) / h
            for e in range(ne):
                if e == estar:
                    fire[e] = True
                    continue
                v, d = value_slope(cc, slot, e, xb, sb, om, nx)
                if v > 1e3 * (gtol[e] + abs(d) * h * window) and za[e] == 0:
                    fire[e] = False  # clearly positive at the event
                    continue
                event_polynomial(Ex, Es, slot, e, X, Xa, K, nx, sv, om, h, Pc, Sc)
                v = pval(Pc, 0, K, sig)
                tol_e = 64.0 * EPS * pval(Sc, 0, K, sig) + 1e-300
                fire[e] = za[e] != 2 and v <= tol_e + abs(pder(Pc, 0, K, sig)) * window
                if not fire[e]:
                    r2 = cell_root(Ex, Es, slot, e, X, Xa, K, nx, sv, om, h, za[e], Pc, Sc,
                                   stack)
                    fire[e] = r2 >= 0.0 and r2 <= sig + window
            mechanical(xb, sb, cc, slot, n2, y)
            counters[0] = n_cells
            return SUCCESS, te, nrow, kg, True
        # ---- no event in the cell: move on ----------------------------------------------------
        for i in range(nx):
            x[i] = xb[i]
        for k in range(nsw):
            sv[k] = sb[k]
        for e in range(ne):
            ga[e] = gb[e]
            da[e] = db[e]
            # a function still within rounding of zero (a restart a few ulps before a row,
            # say) stays deflated: its root here is the one it started on
            za[e] = 1 if abs(gb[e]) <= gtol[e] + 8.0 * EPS * abs(db[e] * tb) else 0
        t = tb
        if record:
            if nsub > 1:
                isub += 1
            if kg <= nint and t == gridtime(kg, nint, t0, t1, dt_out):
                mechanical(x, sv, cc, slot, n2, ys[nrow])
                ts[nrow] = t
                for q in range(m):
                    ms[nrow, q] = mode[q]
                isev[nrow] = False
                nrow += 1
                kg += 1
                isub = 0
        if t >= t1:
            mechanical(x, sv, cc, slot, n2, y)
            counters[0] = n_cells
            return SUCCESS, t, nrow, kg, False
        if t == tknot:
            # a knot: the next polynomial piece starts; value, slope or curvature may jump,
            # so the event functions are evaluated afresh (a function pushed below zero, or a
            # stuck element torn loose by a velocity jump, is an event now)
            mechanical(x, sv, cc, slot, n2, y)
            for e in range(ne):
                kz[e] = False
            enter(ci, t, y, slot, ne, nx, n2, cc, w, za, kz)
            tknot = next_knot(ci, t)
            jump = False
            for e in range(ne):
                fire[e] = ga[e] < -gtol[e]
                jump = jump or fire[e]
            if stuck_torn(em, ki, t, y, mode, n2, torn) or jump:
                counters[0] = n_cells
                return SUCCESS, t, nrow, kg, True
