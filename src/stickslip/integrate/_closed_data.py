"""Per-mode data of the closed-form propagator (compiled): the mode as an exact linear system,
its particular solutions, its event rows and bounds, its cached propagators.

In a friction mode the structure is linear and time-invariant: ``y' = A y + f + B w(t)`` (y =
[q, v], w = [u, u', u''], f the slip forces). Its input is a sum of harmonics plus a piecewise
cubic, and both have closed-form responses:

* harmonics: the particular solution ``Pi s(t)``, ``s = [sin w_k t, cos w_k t]_k``, with
  ``(i w_k I - A) P_k = B beta_k``. As ``A = [[0, I], [Aq, Av]]``, ``P_k = [p, i w_k p]`` with
  ``(-w_k^2 I - i w_k Av - Aq) p = b_k``: one n x n complex solve per harmonic and mode, so the
  cost per mode is O(N n^3) with n the DOFs (not the exponential of a state that grows by two
  per harmonic). A harmonic at (or within 1e-7 of) a natural frequency of the mode has no such
  solution (resonance): it stays a forcing term, propagated with its secular growth by the
  mode's Taylor series (``Br``);
* the piecewise cubic: the generator ``p_c = [u_c, u_c', u_c'', u_c''']`` of each channel's
  polynomial part is part of the state; between its knots it is exact, at a knot it takes the
  next piece's values (exact, from the coefficients).

So the state is ``x = [y~, 1, p_1 .. p_R]`` with ``y~ = y - Pi s`` and ``x' = At x`` exactly
(`mode_closed`), and every event function is ``g = Ex x + Es s``. A mode whose stuck set leaves
a free rigid-body motion has zero eigenvalues: nothing here divides by them (the particular
solutions need ``i w`` off the spectrum only, w > 0; the exponential and the Taylor series are
exact for any At).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ._linalg import csolve_into, expm, fmax, fmin, matmul, spectral_bound
from ._trig import harmonics_at, sin_cos

H_RHO = 0.5  # cell length times the spectral bound: every component turns by <= 0.5 rad
CHEAP2 = 2e4  # cached propagators costing fewer flops than this are built at once
JMAX = 32  # most output rows one standard cell spans
RES_RCOND = 1e-7  # a harmonic this close to a mode's natural frequency is resonant
KNOT_ULPS = 64.0  # knots this many roundings of t apart are one (`knot_merge`)
EPS = 2.220446049250313e-16

#: level-1 data of each mode slot (`mode_closed`) and the pool of level-2 propagators
#: (`mode_level2`): ``l2of[slot]`` / ``owner2[l2]`` link them, ``spent`` counts the Taylor work a
#: mode has cost (ski rental: its propagators are built once they would have paid off)
ClosedCache = namedtuple("ClosedCache", [
    "Ax", "Aa", "Pi", "Br", "Ex", "Es", "Ea", "Dr", "M2h", "M4h", "Ah", "rho", "wmax", "hcell",
    "taylor_only",
    "spent", "l2of", "owner2", "used2", "Ec", "Bc", "Yr", "rotc", "rots", "J2", "hc2",
    "AdT", "AaT", "pfp", "wforce", "dslot", "dnext", "M1h"])

#: ``pfp``/``wforce``: each slot's forcing fingerprint (`_forcing_print`) and the highest
#: frequency that forces it; ``dslot``/``dnext``: a ring of the last `DONORS` slots whose
#: particular solutions were computed (not copied), looked up by their ``pfp`` (`_forcing_donor`)
DONORS = 64

#: the closed state's layout: ``x = [q, v, 1, P_0, P_1, ...]``, ``P_c`` channel c's polynomial
#: generator (its value and first three derivatives). Of At's rows only those of v are dense,
#: and only over q, v, the constant, and each channel's value and first two derivatives;
#: `_closed.layout_term` reads those rows from ``Ax`` (``Aa`` their magnitudes) for a few bodies,
#: and for many from the block `mode_closed` keeps transposed, its columns in state order
#: (``AdT[slot, c, i]``, ``AaT`` its magnitudes)


@njit(cache=True)
def new_closed_cache(slots, slots2, nx, n2, N, ne, jrows):
    """The caches, uninitialized where every entry is written before it is read (untouched
    memory costs nothing: a run pays only for the slots it fills)."""
    nsw = 2 * N
    R = (nx - n2 - 1) // 4
    e = np.empty
    return ClosedCache(
        e((slots, nx, nx)), e((slots, nx, nx)), e((slots, n2, nsw)), e((slots, n2, nsw)),
        e((slots, ne, nx)), e((slots, ne, nsw)), e((slots, ne, N)), e((slots, ne, 5 * nx)),
        e((slots, ne)), e((slots, ne)), e((slots, ne)), np.zeros(slots), np.zeros(slots),
        np.zeros(slots), np.zeros(slots, np.bool_), np.zeros(slots),
        np.full(slots, -1, np.int64), np.full(slots2, -1, np.int64), np.zeros(slots2, np.int64),
        e((slots2, nx, nx)), e((slots2, nx, nx)),
        e((slots2, jrows, n2, nx + 2 * N)), e((slots2, N)),
        e((slots2, N)), np.zeros(slots2, np.int64), np.zeros(slots2),
        e((slots, n2 + 1 + 3 * R, n2 // 2)), e((slots, n2 + 1 + 3 * R, n2 // 2)),
        e(slots), e(slots), np.full(DONORS, -1, np.int64), np.zeros(1, np.int64),
        e((slots, ne)))


@njit(cache=True)
def reset_closed_cache(cc):
    """Empty the caches for a new run, in place (`new_closed_cache`'s state): no slot owns
    cached propagators, no propagator has an owner or a stamp; every other entry is written
    before it is read."""
    cc.l2of[:] = -1
    cc.owner2[:] = -1
    cc.used2[:] = 0
    cc.dslot[:] = -1
    cc.dnext[0] = 0


@njit(cache=True, inline="always")
def _forcing_print(Acc, slot, n, n2, U, r):
    """A fingerprint of what the harmonics' particular solutions depend on: the mode's rows of
    the accelerations over q, v (the matrix of each solve) and over u, u', u'' (its right-hand
    sides). Equal rows give the equal number; `_forcing_donor` confirms a match row by row."""
    f = 0.0
    for i in range(n):
        for k in range(n2):
            f = f * 1.0000001192092896 + Acc[slot, i, k]
        for k in range(U, U + 3 * r):
            f = f * 1.0000001192092896 + Acc[slot, i, k]
    return f


@njit(cache=True, inline="always")
def _same_rows(Acc, a, b, n, n2, U, r):
    """Whether slots a and b have equal rows over q, v and u, u', u'' (`_forcing_print`'s)."""
    for i in range(n):
        for k in range(n2):
            if Acc[a, i, k] != Acc[b, i, k]:
                return False
        for k in range(U, U + 3 * r):
            if Acc[a, i, k] != Acc[b, i, k]:
                return False
    return True


@njit(cache=True, inline="always")
def _forcing_donor(cc, Acc, slot, f, n, n2, U, r):
    """A slot of this run whose particular solutions were computed from rows equal, entry for
    entry, to those of ``slot`` (so its Pi, Br and resonance are what ``slot``'s would be, to
    the bit), or -1. Modes that differ only in the direction of slip of constant-limit
    elements have equal rows (the slip forces are constants): of the vehicle's 196 modes, 64
    row sets."""
    dslot, pfp = cc.dslot, cc.pfp
    for q in range(dslot.size):
        d = dslot[q]
        # (a slot rebuilt since it entered the ring is judged by what it holds now)
        if d >= 0 and d != slot and pfp[d] == f and _same_rows(Acc, d, slot, n, n2, U, r):
            return d
    return -1


@njit(cache=True, inline="always")
def _limit_pair(load, einfo, slot, e):
    """Whether event function e is a stuck element's lower-limit function following its upper
    one (``Ls + F`` after ``Ls - F``: the same rows up to sign, the constant aside -- for a
    constant limit only; a load-dependent one moves with the state)."""
    return e > 0 and einfo[slot, e, 1] == -1 and einfo[slot, e - 1, 1] == 1 and \
        einfo[slot, e, 0] == einfo[slot, e - 1, 0] and load[einfo[slot, e, 0]] == 0


@njit(cache=True, inline="always")
def _particular(slot, Acc, Om, om, n, n2, r, U, N, Pi, Br, cc):
    """The harmonics' particular solutions of the mode in ``slot`` (``Pi``), the resonant ones'
    forcing (``Br``), whether there is one (``taylor_only``) and the highest frequency that
    forces the mode (``wforce``): one n x n complex solve per harmonic."""
    D = np.empty((n, n), np.complex128)
    p = np.empty(n, np.complex128)
    resonant = False
    wmax = 0.0
    for k in range(N):
        w = om[k]
        for i in range(n):
            for j in range(n):
                D[i, j] = complex(-Acc[slot, i, j], -w * Acc[slot, i, n + j])
            D[i, i] -= w * w
        amp = 0.0
        for i in range(n):
            sr = 0.0
            si = 0.0
            for j in range(3 * r):
                a = Acc[slot, i, U + j]
                sr += a * Om[j, 2 * k + 1]  # b = (cos column) - i (sin column)
                si -= a * Om[j, 2 * k]
            p[i] = sr + 1j * si
            amp = fmax(amp, abs(sr) + abs(si))
        if amp > 0.0:
            wmax = fmax(wmax, w)
        for i in range(n2):
            Br[slot, i, 2 * k] = 0.0
            Br[slot, i, 2 * k + 1] = 0.0
        # Re(b e^{iwt}) = Re b cos - Im b sin: kept as forcing if the solve is singular
        for i in range(n):
            Br[slot, n + i, 2 * k] = -p[i].imag
            Br[slot, n + i, 2 * k + 1] = p[i].real
        rc = csolve_into(D, p)
        if rc < RES_RCOND and amp > 0.0:
            resonant = True
            for i in range(n2):
                Pi[slot, i, 2 * k] = 0.0
                Pi[slot, i, 2 * k + 1] = 0.0
        else:
            for i in range(n):
                pv = 1j * w * p[i]
                Pi[slot, i, 2 * k] = -p[i].imag
                Pi[slot, i, 2 * k + 1] = p[i].real
                Pi[slot, n + i, 2 * k] = -pv.imag
                Pi[slot, n + i, 2 * k + 1] = pv.real
                Br[slot, n + i, 2 * k] = 0.0
                Br[slot, n + i, 2 * k + 1] = 0.0
    cc.taylor_only[slot] = resonant
    cc.wforce[slot] = wmax


@njit(cache=True)
def mode_closed(slot, em, ci, mc, cc, t_span):
    """Level-1 closed-form data of the mode in ``slot`` (its z-rows ``Acc``, ``Ev`` built):
    ``Ax`` (At over x) and ``Aa = |At|``, ``Pi`` (particular solutions), ``Br`` (resonant
    forcing, y~' += Br s), ``Ex``/``Es`` (event rows over x and s) and ``Ea`` (each harmonic's
    amplitude in each event function), ``Dr`` (per event function ``[Ex At, |Ex At^2|,
    |Ex At^4|, Ex At^2, Ex At^3]``: its derivatives' rows and their bounds' rows),
    ``M1h``/``M2h``/``M4h``/``Ah`` (the harmonics' bounds of the first, second and fourth
    derivatives and the size of each event function), ``rho`` (a bound of At's spectral
    radius), the cell length ``hcell`` and ``taylor_only`` (a resonant harmonic: no cached
    propagators)."""
    # every array read out of its tuple once: inside the loops each read was an atomic
    # reference-count increment and decrement (with csolve_into's, the vehicle's share of
    # them fell from 8.4 % to 3.8 % of its solve, perf)
    Acc, Ev, nev, einfo = mc.Acc, mc.Ev, mc.nev, mc.einfo
    Ax, Pi, Br, Ex, Es, Ea, Dr = cc.Ax, cc.Pi, cc.Br, cc.Ex, cc.Es, cc.Ea, cc.Dr
    Aa, AdT, AaT, M1h, M2h, M4h, Ah = cc.Aa, cc.AdT, cc.AaT, cc.M1h, cc.M2h, cc.M4h, cc.Ah
    om, Om, load = ci.om, ci.Om, em.load
    n = em.n
    n2 = 2 * n
    r = em.r
    nz = em.nz
    N = om.size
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
    for i in range(nx):
        for k in range(nx):
            Aa[slot, i, k] = abs(Ax[slot, i, k])
    c = 0
    for col in range(nx):  # the dense columns: q, v, the constant, each channel's p, p', p''
        if col > n2 and (col - n2 - 1) % 4 == 3:
            continue
        for i in range(n):
            AdT[slot, c, i] = Ax[slot, n + i, col]
            AaT[slot, c, i] = abs(Ax[slot, n + i, col])
        c += 1
    # particular solutions of the harmonics: P = [p, i w p], (-w^2 I - i w Av - Aq) p = b --
    # copied from a slot with the same rows if there is one
    fp = _forcing_print(Acc, slot, n, n2, U, r)
    donor = _forcing_donor(cc, Acc, slot, fp, n, n2, U, r)
    if donor >= 0:
        for i in range(n2):
            for c in range(2 * N):
                Pi[slot, i, c] = Pi[donor, i, c]
                Br[slot, i, c] = Br[donor, i, c]
        cc.taylor_only[slot] = cc.taylor_only[donor]
        cc.wforce[slot] = cc.wforce[donor]
    else:
        _particular(slot, Acc, Om, om, n, n2, r, U, N, Pi, Br, cc)
        q = cc.dnext[0]
        cc.dslot[q] = slot
        cc.dnext[0] = (q + 1) % DONORS
    cc.pfp[slot] = fp
    wmax = cc.wforce[slot]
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
        if _limit_pair(load, einfo, slot, e):  # the negated harmonic part of its pair
            for c in range(2 * N):
                Es[slot, e, c] = -Es[slot, e - 1, c]
            for k in range(N):
                Ea[slot, e, k] = Ea[slot, e - 1, k]
            M2h[slot, e] = M2h[slot, e - 1]
            M1h[slot, e] = M1h[slot, e - 1]
            M4h[slot, e] = M4h[slot, e - 1]
            Ah[slot, e] = Ah[slot, e - 1]
            continue
        # Es = Ev_y Pi + Ev_w Om, row by row (contiguous, vectorized)
        for c in range(2 * N):
            Es[slot, e, c] = 0.0
        for i in range(n2):
            a = Ev[slot, e, i]
            if a != 0.0:
                for c in range(2 * N):
                    Es[slot, e, c] += a * Pi[slot, i, c]
        for j in range(3 * r):
            a = Ev[slot, e, U + j]
            if a != 0.0:
                for c in range(2 * N):
                    Es[slot, e, c] += a * Om[j, c]
        m1 = 0.0
        m2 = 0.0
        m4 = 0.0
        ah = 0.0
        for k in range(N):
            a = math.sqrt(Es[slot, e, 2 * k] ** 2 + Es[slot, e, 2 * k + 1] ** 2)
            Ea[slot, e, k] = a
            if a > 0.0:
                # a harmonic seen by an event function directly (e.g. the track velocity in a
                # relative velocity) bounds the cell like one that forces the state does
                wmax = fmax(wmax, om[k])
            w2 = om[k] ** 2
            m1 += a * om[k]
            m2 += a * w2
            m4 += a * w2 * w2
            ah += a
        M1h[slot, e] = m1
        M2h[slot, e] = m2
        M4h[slot, e] = m4
        Ah[slot, e] = ah
    # Ex At^k, k = 1..4 (the derivatives' rows and their bounds' rows), as row-vector chains
    # (ne nx^2 each, no matrix powers); a stuck element's two limit functions differ only by
    # sign there (Ls is a constant), so the second is the negated first
    A = Ax[slot]
    r0 = np.empty(nx)
    r1 = np.empty(nx)
    for e in range(ne):
        if _limit_pair(load, einfo, slot, e):
            for k in range(nx):
                Dr[slot, e, k] = -Dr[slot, e - 1, k]
                Dr[slot, e, nx + k] = Dr[slot, e - 1, nx + k]
                Dr[slot, e, 2 * nx + k] = Dr[slot, e - 1, 2 * nx + k]
                Dr[slot, e, 3 * nx + k] = -Dr[slot, e - 1, 3 * nx + k]
                Dr[slot, e, 4 * nx + k] = -Dr[slot, e - 1, 4 * nx + k]
            continue
        for k in range(nx):
            r0[k] = Ex[slot, e, k]
        for p_ in range(1, 5):
            for k in range(nx):
                r1[k] = 0.0
            for i in range(nx):
                a = r0[i]
                if a != 0.0:
                    for k in range(nx):
                        r1[k] += a * A[i, k]
            for k in range(nx):
                v = r1[k]
                r0[k] = v
                if p_ == 1:
                    Dr[slot, e, k] = v
                elif p_ == 2:
                    Dr[slot, e, nx + k] = abs(v)
                    Dr[slot, e, 3 * nx + k] = v
                elif p_ == 3:
                    Dr[slot, e, 4 * nx + k] = v
                else:
                    Dr[slot, e, 2 * nx + k] = abs(v)
    rb = spectral_bound(Ax[slot, :nx, :nx])
    cc.rho[slot] = rb
    cc.wmax[slot] = wmax
    cc.hcell[slot] = H_RHO / max(rb, wmax, 1.0 / t_span)
    cc.spent[slot] = 0.0
    if cc.l2of[slot] >= 0:  # its old propagators belonged to another mode
        cc.owner2[cc.l2of[slot]] = -1
    cc.l2of[slot] = -1


@njit(cache=True)
def mode_level2(slot, l2, nx, n2, N, dt, J, hc, om, cc):
    """Cached propagators of the mode in ``slot`` (level-2 slot ``l2``): ``Ec = expm(At hc)``,
    ``Bc = expm(|At| hc)`` (the componentwise bound of the state over a cell), the rotation of
    the harmonics over a cell, and for ``J`` output rows per cell (``hc = J dt``) the row
    propagators ``Yr[l2, j-1] = [expm(At j dt)[:2n], Pi Rot(j dt)]`` over ``[x_a, s_a]``
    (``Yr[l2, j-1, i, k]``: each output's row contiguous, a dot product the compiler splits
    into vector accumulators -- `_closed.rows_cached`). With rows, ``Ec`` is the J-th power of
    ``expm(At dt)`` (one exponential, not two)."""
    Pi, Ec, Bc, Yr = cc.Pi, cc.Ec, cc.Bc, cc.Yr
    A = cc.Ax[slot, :nx, :nx].copy()
    B = expm(cc.Aa[slot, :nx, :nx] * hc)
    for i in range(nx):
        for k in range(nx):
            Bc[l2, i, k] = B[i, k]
    for k in range(N):
        s, c = sin_cos(om[k] * hc)
        cc.rotc[l2, k] = c
        cc.rots[l2, k] = s
    if J <= 1:
        E = expm(A * hc)
        for i in range(nx):
            for k in range(nx):
                Ec[l2, i, k] = E[i, k]
        return
    E1 = expm(A * dt)
    Y = E1.copy()
    Yn = np.empty((nx, nx))
    for j in range(1, J):
        for i in range(n2):
            for k in range(nx):
                Yr[l2, j - 1, i, k] = Y[i, k]
        for k in range(N):
            s, c = sin_cos(om[k] * j * dt)
            for i in range(n2):
                a = Pi[slot, i, 2 * k]
                b = Pi[slot, i, 2 * k + 1]
                # Pi_k [sin(th + wt), cos(th + wt)] = Pi_k Rot [sin th, cos th]
                Yr[l2, j - 1, i, nx + 2 * k] = a * c - b * s
                Yr[l2, j - 1, i, nx + 2 * k + 1] = a * s + b * c
        matmul(Y, E1, Yn)
        Y[:, :] = Yn
    for i in range(nx):
        for k in range(nx):
            Ec[l2, i, k] = Y[i, k]


@njit(cache=True, inline="always")
def set_harmonics(om, t, s):
    """``s = [sin w_k t, cos w_k t]_k`` (`_trig.harmonics_at`: vectorized, to rounding)."""
    harmonics_at(om, t, s)


@njit(cache=True, inline="always")
def knot_search(bk, c, t, right, kc):
    """``np.searchsorted(bk[c], t, side="right" if right else "left")``, on the row in place
    (a row view is a reference count; this runs at every cell of a sampled track), tried first
    at the hint ``kc[c]`` and its neighbours -- the channel's last answer: cells move on a knot
    at a time -- then by bisection; ``kc[c]`` becomes the answer (any hint gives it)."""
    nk = bk.shape[1]
    h = kc[c]
    for q in range(3):
        k = h + (0 if q == 0 else (1 if q == 1 else -1))
        if 0 <= k <= nk:
            lo_ok = k == 0 or bk[c, k - 1] < t or (right and bk[c, k - 1] == t)
            hi_ok = k == nk or not (bk[c, k] < t or (right and bk[c, k] == t))
            if lo_ok and hi_ok:
                kc[c] = k
                return k
    lo = 0
    hi = nk
    while lo < hi:
        mid = (lo + hi) >> 1
        if bk[c, mid] < t or (right and bk[c, mid] == t):
            lo = mid + 1
        else:
            hi = mid
    kc[c] = lo
    return lo


@njit(cache=True, inline="always")
def poly_state(R, bk, coef, t, tsel, x, n2, left, kc):
    """The generator ``p_c`` (value and three derivatives) of each channel's polynomial part
    at t, exact from the piece's coefficients, into ``x``; the piece is the one at ``tsel``
    (t, or t moved by `knot_merge` so that knots within rounding of t count as passed or not
    yet): at a knot the piece that starts there (or, with ``left``, the one that ends there).
    ``kc``: `knot_search`'s hints."""
    for c in range(R):
        nk = bk.shape[1]
        kk = knot_search(bk, c, tsel, not left, kc) - 1
        if kk < 0:
            row = 0
            d = 0.0
        elif kk >= nk - 1:
            row = nk
            d = 0.0
        else:
            row = kk + 1
            d = t - bk[c, kk]
        a0 = coef[row, 0]
        a1 = coef[row, 1]
        a2 = coef[row, 2]
        a3 = coef[row, 3]
        base = n2 + 1 + 4 * c
        x[base] = a0 + d * (a1 + d * (a2 + d * a3))
        x[base + 1] = a1 + d * (2.0 * a2 + 3.0 * d * a3)
        x[base + 2] = 2.0 * a2 + 6.0 * d * a3
        x[base + 3] = 6.0 * a3


@njit(cache=True, inline="always")
def knot_merge(t):
    """Knots closer than this to t are at t: the closed propagator takes every channel's
    knot within it at one instant. Knots computed as sample time plus wheelset delay meet
    only to rounding (the Manchester vehicle's second and third wheelsets a few ulps apart
    at 30 m/s, and the fourth's with the output rows): each such pair cost a cell a few ulps
    long. Moving a piece's start by 64 ulps of t changes the input by less than its own
    rounding there (an instant is only known to a few ulps)."""
    return KNOT_ULPS * EPS * fmax(1.0, abs(t))


@njit(cache=True, inline="always")
def next_knot(R, bk, t, kc):
    """The first knot time (over all channels, delays included) strictly after ``t``
    (``kc``: `knot_search`'s hints)."""
    best = np.inf
    for c in range(R):
        kk = knot_search(bk, c, t, True, kc)
        if kk < bk.shape[1]:
            best = fmin(best, bk[c, kk])
    return best
