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

import numpy as np
from numba import njit

from ._linalg import csolve, expm, matmul, spectral_bound
from ._poly import KMAX, first_root, leading_zeros, pval, taylor_vectors

H_RHO = 0.5  # cell length times the spectral bound: every component turns by <= 0.5 rad
JMAX = 32  # most output rows one standard cell spans
RES_RCOND = 1e-7  # a harmonic this close to a mode's natural frequency is resonant
EPS = 2.220446049250313e-16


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
def mode_closed(slot, em, ci, Acc, Ev, nev, Ax, Pi, Br, Ex, Es, D2, M2h, Ah, rho, hcell,
                taylor_only, t_span):
    """Level-1 closed-form data of the mode in ``slot`` (its z-rows ``Acc``, ``Ev`` built):
    ``Ax`` (At over x), ``Pi`` (particular solutions), ``Br`` (resonant forcing, y~' += Br s),
    ``Ex``/``Es`` (event rows over x and s), ``D2`` (|Ex At^2|), ``M2h``/``Ah`` (harmonic
    bounds of the second derivative and of the size of each event function), ``rho``, the cell
    length ``hcell`` and ``taylor_only`` (a resonant harmonic: no cached propagators)."""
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
            m2 += a * ci.om[k] * ci.om[k]
            ah += a
        M2h[slot, e] = m2
        Ah[slot, e] = ah
    # |Ex At^2| for the curvature bound
    A2 = np.empty((nx, nx))
    matmul(Ax[slot, :nx, :nx], Ax[slot, :nx, :nx], A2)
    for e in range(ne):
        for k in range(nx):
            s = 0.0
            for i in range(nx):
                s += Ex[slot, e, i] * A2[i, k]
            D2[slot, e, k] = abs(s)
    rb = spectral_bound(Ax[slot, :nx, :nx].copy())
    rho[slot] = rb
    hcell[slot] = H_RHO / max(rb, wmax, 1.0 / t_span)


@njit(cache=True)
def mode_level2(slot, l2, nx, n2, N, dt, J, hc, om, Ax, Pi, Ec, Bc, Yr, rotc, rots):
    """Cached propagators of the mode in ``slot`` (level-2 slot ``l2``): ``Ec = expm(At hc)``,
    ``Bc = expm(|At| hc)`` (the componentwise bound of the state over a cell), the rotation of
    the harmonics over a cell, and for ``J`` output rows per cell the row propagators
    ``Yr[l2, j-1] = [expm(At j dt)[:2n], Pi Rot(j dt)]`` over ``[x_a, s_a]``."""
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
                    Yr[l2, j - 1, i, k] = Y[i, k]
            for k in range(N):
                c = math.cos(om[k] * j * dt)
                s = math.sin(om[k] * j * dt)
                for i in range(n2):
                    a = Pi[slot, i, 2 * k]
                    b = Pi[slot, i, 2 * k + 1]
                    # Pi_k [sin(th + wt), cos(th + wt)] = Pi_k Rot [sin th, cos th]
                    Yr[l2, j - 1, i, nx + 2 * k] = a * c - b * s
                    Yr[l2, j - 1, i, nx + 2 * k + 1] = a * s + b * c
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
        if deflate == 2 and d == 0:
            d = 1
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
