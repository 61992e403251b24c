"""Rows of an exact run (compiled, outside the timed solve): forces, accelerations, works.

`exact_rows` evaluates, at every recorded row, the track input, the accelerations, the relative
velocities (exactly 0 while stuck) and the friction forces of the row's mode. `exact_works`
integrates the powers (track input ``sum F_e beta_e . u'``, friction ``sum Ff_j vrel_j``,
viscous ``sum c_d vrel_d^2``) over every row interval: it propagates the row's state in the
interval's mode with the closed form (pieces no longer than a cell, split at the input's knots)
and integrates the powers by Gauss-Legendre on each piece, with the fewest of 4, 6, 8 or 12
points whose remainder bound is below rounding (`gauss_rules`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _closed as CL
from . import _closed_data as CD
from ._poly import KMAX
from ._modes import (
    STICK, build_mode, fill_input, fill_z_row, find_slot, new_mode_cache, slip_columns,
)
from ._linalg import dot, fmax, fmin
from ._trig import harmonics_into
from .contracts import ExactRows

#: the Gauss-Legendre rules `exact_works` chooses from, and the largest remainder it accepts
#: relative to ``h max|p|``
GAUSS_POINTS = (4, 6, 8, 12)
GAUSS_TOL = 1e-22


def gauss_rules():
    """``(x, w, n, c)``: the nodes and weights of the `GAUSS_POINTS`-point rules on [-1, 1]
    (rows, zero-padded), their point counts, and their remainder constants: an n-point rule
    on a piece of length h errs by ``c_n h^(2n+1) max|p^(2n)|``, ``c_n = (n!)^4 / ((2n + 1)
    ((2n)!)^3)``. A power is a product of two of the mode's signals, each a sum of
    exponentials and harmonics of rates up to ``w = max(rho, w_max)``: its 2n-th derivative is
    at most ``(2 w)^(2n)`` times its scale, so the rule with ``c_n (2 w h)^(2n) <=
    GAUSS_TOL`` is exact to rounding (with 1e5 to spare for signals whose terms cancel). On a
    cell (w h <= 0.5) 12 points always qualify (8.8e-39); on the seed's 1 ms rows 6 do."""
    k = len(GAUSS_POINTS)
    x = np.zeros((k, max(GAUSS_POINTS)))
    w = np.zeros_like(x)
    c = np.zeros(k)
    for i, n in enumerate(GAUSS_POINTS):
        x[i, :n], w[i, :n] = np.polynomial.legendre.leggauss(n)
        c[i] = math.factorial(n) ** 4 / ((2 * n + 1) * math.factorial(2 * n) ** 3)
    return x, w, np.array(GAUSS_POINTS, np.int64), c


@njit(cache=True)
def exact_rows(em, ki, ts, ys, modes, slots):
    """``ExactRows`` (work empty) at every row: u, u', accelerations, vrel, Ff (``slots``:
    the modes cached, as many as the solve's: with 32 the 6-DOF vehicle built its 196 modes
    608 times over)."""
    n = em.n
    m = em.m
    r = em.r
    N = ts.size
    mc = new_mode_cache(n, m, em.nz, slots)
    z = np.zeros(em.nz)
    sv = np.zeros(2 * ki.om.size)
    u = np.empty((N, r))
    du = np.empty((N, r))
    acc = np.empty((N, n))
    vrel = np.empty((N, m))
    Ff = np.empty((N, m))
    mode = np.zeros(max(m, 1), np.int8)
    prev = np.zeros(max(m, 1), np.int8)
    row = 0
    slot = -1
    while row < N:  # the rows, until a row's mode has to be built (which allocates)
        row, slot, build = _row_values(em, ki, mc, ts, ys, modes, z, sv, mode, prev, u, du,
                                       acc, vrel, Ff, row, slot)
        if build:
            build_mode(mode, em, slot, mc)
    return ExactRows(u, du, acc, vrel, Ff, np.zeros((0, 3)))


@njit(cache=True, _nrt=False)
def _row_values(em, ki, mc, ts, ys, modes, z, sv, mode, prev, u, du, acc, vrel, Ff, row0, slot):
    """`exact_rows`' loop from ``row0`` in the mode of ``slot``: returns ``(N, slot, False)``
    when done, or ``(row, slot, True)`` when the mode of that row (``mode``) is not cached
    and ``slot`` is reserved for it: the caller builds it and calls again from that row.
    Compiled without reference counting (it allocates nothing): with it, each inlined
    helper given an array cost an atomic increment and decrement."""
    n = em.n
    m = em.m
    r = em.r
    nz = em.nz
    n2 = 2 * n
    N = ts.size
    F, Acc = mc.F, mc.Acc
    Ls, Gz, vd = em.Ls, em.Gz, em.vd
    om, Om, knots, coef, delays = ki.om, ki.Om, ki.knots, ki.coef, ki.delays
    for row in range(row0, N):
        same = slot >= 0
        for j in range(m):
            mode[j] = modes[row, j]
            same = same and mode[j] == prev[j]
        fill_z_row(ts, ys, row, n2, om, Om, knots, coef, delays, z, sv)
        if vd != 0:
            slip_columns(em, z, mode)
        if not same:  # modes hold over many rows: look the mode up only when it changes
            slot, found = find_slot(mode, m, mc)
            for j in range(m):
                prev[j] = mode[j]
            if not found:
                return row, slot, True
        for i in range(r):
            u[row, i] = z[n2 + i]
            du[row, i] = z[n2 + r + i]
        for i in range(n):
            acc[row, i] = dot(Acc[slot, i], z, nz, 0, False, False)
        for j in range(m):
            f = dot(F[slot, j], z, nz, 0, False, False)
            if mode[j] == STICK:
                # a stick force is within its limit by construction and equals it at breakaway;
                # clip the rounding (~1e-13 relative) so that |Ff| <= limit holds exactly
                lim = fmax(dot(Ls[j], z, nz, 0, False, False), 0.0)
                f = fmin(fmax(f, -lim), lim)
                vrel[row, j] = 0.0
            else:
                vrel[row, j] = dot(Gz[j], z, nz, 0, False, False)
            Ff[row, j] = f
    return N, slot, False


@njit(cache=True, inline="always")
def _powers(m, Vf, Gz, Tf, Tv, Dv, cd, z, slot, F, mode, out):
    """The powers at z: track input, friction, viscous (`exact_works`; ``Vf`` ... ``cd``:
    the `ExactModel`'s arrays)."""
    nz = z.size
    p_in = 0.0
    p_fr = 0.0
    for j in range(m):
        f = 0.0
        vt = 0.0
        g = 0.0
        for k in range(nz):
            f += F[slot, j, k] * z[k]
            vt += Vf[j, k] * z[k]
            g += Gz[j, k] * z[k]
        p_in += f * vt
        if mode[j] != STICK:
            p_fr += f * g
    for e in range(Tf.shape[0]):
        a = 0.0
        b = 0.0
        for k in range(nz):
            a += Tf[e, k] * z[k]
            b += Tv[e, k] * z[k]
        p_in += a * b
    p_vi = 0.0
    for d in range(Dv.shape[0]):
        a = 0.0
        for k in range(nz):
            a += Dv[d, k] * z[k]
        p_vi += cd[d] * a * a
    out[0] = p_in
    out[1] = p_fr
    out[2] = p_vi


@njit(cache=True)
def exact_works(em, ki, ci, ts, ys, modes, t_span, slots, gl_x, gl_w, gl_n, gl_c):
    """Cumulative works (N, 3) in J: track, friction, viscous (module docstring; ``slots``:
    `exact_rows`'; ``gl_*``: `gauss_rules`)."""
    n = em.n
    m = em.m
    nz = em.nz
    n2 = 2 * n
    N = ts.size
    R = ci.R
    nx = n2 + 1 + 4 * R
    nsw = 2 * ci.om.size
    ne = max(3 * m, 1)
    mc = new_mode_cache(n, m, nz, slots)
    cc = CD.new_closed_cache(slots, 1, nx, n2, ci.om.size, ne, 1)
    works = np.zeros((N, 3))
    z = np.zeros(nz)
    x = np.zeros(nx)
    X = np.zeros((KMAX, nx))
    acc = np.zeros(n)
    sv = np.zeros(nsw)
    sn = np.zeros(nsw)
    pw = np.zeros(3)
    mode = np.zeros(max(m, 1), np.int8)
    kc = np.zeros(max(ci.bk.shape[0], 1), np.int64)  # `_closed_data.knot_search`'s hints
    row = 0
    while True:  # the rows, until a row's mode has to be built (which allocates)
        row, slot = _work_rows(em, ki, ci, ts, ys, modes, gl_x, gl_w, gl_n, gl_c, mc, cc, works,
                               z, x, X, acc, sv, sn, pw, mode, kc, row)
        if row < 0:
            return works
        build_mode(mode, em, slot, mc)
        CD.mode_closed(slot, em, ci, mc, cc, t_span)


@njit(cache=True, _nrt=False)
def _work_rows(em, ki, ci, ts, ys, modes, gl_x, gl_w, gl_n, gl_c, mc, cc, works, z, x, X, acc,
               sv, sn, pw, mode, kc, row0):
    """`exact_works`' loop over the row intervals from ``row0``: returns ``(-1, -1)`` when
    done, or the row whose mode is not cached and the slot reserved for it (``mode`` set):
    the caller builds it and calls again from that row. Compiled without reference counting
    (it allocates nothing): with it, each call of a compiled helper cost an atomic increment
    and decrement per array passed."""
    m = em.m
    n2 = 2 * em.n
    N = ts.size
    R = ci.R
    nx = x.size  # (`exact_works`' arrays: the closed state, the harmonics)
    nsw = sv.size
    om, Om, knots, coef, delays = ki.om, ki.Om, ki.knots, ki.coef, ki.delays
    bk, ccoef = ci.bk, ci.coef
    F, vd = mc.F, em.vd
    Vf, Gz, Tf, Tv, Dv, cd = em.Vf, em.Gz, em.Tf, em.Tv, em.Dv, em.cd
    Ax, AdT, Br, taylor_only, wmax, Pi, hcell, rho = (cc.Ax, cc.AdT, cc.Br, cc.taylor_only,
                                                      cc.wmax, cc.Pi, cc.hcell, cc.rho)
    for row in range(row0, N - 1):
        for c_ in range(3):
            works[row + 1, c_] = works[row, c_]
        ta = ts[row]
        tb = ts[row + 1]
        if not tb > ta:
            continue
        for j in range(m):
            mode[j] = modes[row, j]
        slot, found = find_slot(mode, m, mc)
        if not found:
            return row, slot
        # the closed state at the row
        harmonics_into(om, ta, sv)
        # (the sums over the harmonics in `_linalg.dot`'s four partial sums: with 200
        # harmonics one chain of dependent additions per entry was most of the time)
        for i in range(n2):
            x[i] = ys[row, i] - dot(Pi[slot, i], sv, nsw, 0, False, False)
        x[n2] = 1.0
        CD.poly_state(R, bk, ccoef, ta, ta, x, n2, False, kc)
        t = ta
        while t < tb:
            te = fmin(tb, t + hcell[slot])
            if R > 0:
                te = fmin(te, CD.next_knot(R, bk, t, kc))
            h = te - t
            K = CL.taylor(Ax, AdT, Br, taylor_only, wmax, slot, x, sv, om, h, X, nx, n2, acc)
            th = 2.0 * fmax(rho[slot], wmax[slot]) * h
            g = 0
            while g + 1 < gl_n.size and gl_c[g] * th ** (2 * gl_n[g]) > GAUSS_TOL:
                g += 1
            for q in range(gl_n[g]):
                sq = 0.5 * (gl_x[g, q] + 1.0)
                tq = t + sq * h
                harmonics_into(om, tq, sn)
                for i in range(n2):
                    z[i] = CL.pval_col(X, K, i, sq) + dot(Pi[slot, i], sn, nsw, 0, False,
                                                             False)
                fill_input(tq, om, Om, knots, coef, delays, z, n2, True, sn)
                if vd != 0:
                    slip_columns(em, z, mode)
                _powers(m, Vf, Gz, Tf, Tv, Dv, cd, z, slot, F, mode, pw)
                for c_ in range(3):
                    works[row + 1, c_] += 0.5 * h * gl_w[g, q] * pw[c_]
            # on to the next piece: the state at its start (the generator exact at knots)
            for i in range(nx):
                x[i] = CL.pval_col(X, K, i, 1.0)
            t = te
            harmonics_into(om, t, sv)
            if R > 0:
                CD.poly_state(R, bk, ccoef, t, t, x, n2, False, kc)
    return -1, -1


@njit(cache=True)
def row_works(em, ki, ts, ys, modes, slots):
    """Cumulative works (N, 3) in J by the trapezoid rule over the rows: for nonlinear slip
    modes (Stribeck, viscous, learned), which the exact integrals of `exact_works` cannot follow
    (second order in the output interval)."""
    n = em.n
    m = em.m
    nz = em.nz
    n2 = 2 * n
    N = ts.size
    mc = new_mode_cache(n, m, nz, slots)
    z = np.zeros(nz)
    sv = np.zeros(2 * ki.om.size)
    pw = np.zeros(3)
    prev = np.zeros(3)
    works = np.zeros((N, 3))
    mode = np.zeros(max(m, 1), np.int8)
    om, Om, knots, coef, delays = ki.om, ki.Om, ki.knots, ki.coef, ki.delays
    F, vd = mc.F, em.vd
    Vf, Gz, Tf, Tv, Dv, cd = em.Vf, em.Gz, em.Tf, em.Tv, em.Dv, em.cd
    for row in range(N):
        for j in range(m):
            mode[j] = modes[row, j]
        slot, found = find_slot(mode, m, mc)
        if not found:
            build_mode(mode, em, slot, mc)
        fill_z_row(ts, ys, row, n2, om, Om, knots, coef, delays, z, sv)
        if vd != 0:
            slip_columns(em, z, mode)
        _powers(m, Vf, Gz, Tf, Tv, Dv, cd, z, slot, F, mode, pw)
        if row > 0:
            h = ts[row] - ts[row - 1]
            for c_ in range(3):
                works[row, c_] = works[row - 1, c_] + 0.5 * h * (prev[c_] + pw[c_])
        for c_ in range(3):
            prev[c_] = pw[c_]
    return works
