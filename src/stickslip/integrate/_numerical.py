"""Numerical propagation between events: DOP853 with dense output (compiled).

The exact treatment's cross-check (``Exact(propagation="numerical")``) and the propagator for
what has no closed form. In a mode the right-hand side is ``y' = [v, Acc z(t, y)]`` (the mode's
rows over ``z``); scipy's DOP853 (Hairer's dop853.f) with its step control, step for step, projected back onto the stuck
elements' constraints after every step; every
event function is sampled at 8 points of each step's 7th-order dense output, a sign change (or a
sampled minimum near zero, searched by golden section) is refined by regula falsi to 1e-14 s. A
function at zero when the mode starts (the root the restart sits on) is deflated: its samples
are divided by the cell fraction, so the search looks for the next root. Not a guarantee like
the closed form's: numerical, to its tolerances.

The stepper and its per-evaluation helpers (`_rhs`, `_g`, `_gd`, `_dense`, `_root`) are
compiled without numba's reference counting (``_nrt=False``, as `_closed.advance`): they
allocate nothing, and every read of an array out of the model's or the input's tuple cost an
atomic increment and decrement -- 70 % of a solve (perf, the seed at 13 846 evaluations of the
right-hand side; 19-24 ms before, 6-7 ms after, the least and the median of 15 runs).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..codes import MAX_STEPS, STEP_TOO_SMALL, SUCCESS
from ._closed_data import next_knot
from ._inputs import SLOPE_ULPS, piece, slope_scale
from ._linalg import fmax, fmin
from ._modes import STICK, fill_z_piece, project, rowdot
from ._rk import initial_step, initial_step_h0, step_factor

Tableau = namedtuple("Tableau", ["A", "B", "C", "E3", "E5", "D"])
Workspace = namedtuple("Workspace", ["K", "ytmp", "ynew", "yold", "Fd", "wtmp", "smp", "ga",
                                     "gtol", "gw", "du", "kc"])


def dop853_tableau() -> Tableau:
    """scipy's DOP853 coefficients (Hairer's dop853.f): ``A`` (16, 16) including the three
    extra stages of the dense output, ``B`` (12), ``C`` (16), ``E3``/``E5`` (13), ``D`` (4, 16)."""
    from scipy.integrate._ivp import dop853_coefficients as dc

    c = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731
    return Tableau(c(dc.A), c(dc.B), c(dc.C[:dc.N_STAGES_EXTENDED]), c(dc.E3), c(dc.E5),
                   c(dc.D))


@njit(cache=True)
def stages(tab):
    return tab.B.size


@njit(cache=True)
def new_workspace(n2, nst, ne, tab, r):
    nK = max(tab.A.shape[0], nst + 1)
    return Workspace(np.zeros((nK, n2)), np.zeros(n2), np.zeros(n2), np.zeros(n2),
                     np.zeros((7, n2)), np.zeros(n2), np.zeros((max(ne, 1), 9)),
                     np.zeros(max(ne, 1)), np.zeros(max(ne, 1)), np.zeros(max(ne, 1)),
                     np.zeros(max(r, 1)), np.zeros(max(r, 1), np.int64))


@njit(cache=True, _nrt=False)
def _rhs(t, tp, y, slot, Acc, n, ki, z, out, row, em, mode):
    fill_z_piece(t, tp, y, 2 * n, ki, z, em, mode, False, ki.om)
    for i in range(n):
        out[row, i] = y[n + i]
        s = 0.0
        for k in range(z.size):
            s += Acc[slot, i, k] * z[k]
        out[row, n + i] = s


@njit(cache=True, _nrt=False)
def _dense(Fd, y_old, sig, out):
    """DOP853's 7th-order interpolant (scipy ``Dop853DenseOutput``) at the step fraction sig."""
    ny = y_old.size
    for i in range(ny):
        v = 0.0
        for r in range(Fd.shape[0] - 1, -1, -1):
            v += Fd[r, i]
            if (Fd.shape[0] - 1 - r) % 2 == 0:
                v *= sig
            else:
                v *= 1.0 - sig
        out[i] = v + y_old[i]


@njit(cache=True, _nrt=False)
def _g(t, tp, y, slot, e, Ev, n2, ki, z, em, mode):
    fill_z_piece(t, tp, y, n2, ki, z, em, mode, False, ki.om)
    s = 0.0
    for k in range(z.size):
        s += Ev[slot, e, k] * z[k]
    return s


@njit(cache=True, _nrt=False)
def _gd(Fd, yold, t, h, sig, slot, e, Ev, n2, ki, z, em, mode, w, deflate):
    """Event function e on the dense output at the step fraction sig (divided by sig when
    deflated)."""
    _dense(Fd, yold, sig, w)
    v = _g(t + sig * h, t, w, slot, e, Ev, n2, ki, z, em, mode)
    return v / sig if deflate else v


@njit(cache=True, _nrt=False)
def _root(Fd, yold, t, h, slot, e, Ev, n2, ki, z, em, mode, w, deflate, lo, hi, flo, fhi):
    """Root in [lo, hi] (``flo > 0 >= fhi``): regula falsi (Illinois), bisection safeguard,
    to 1e-14 s."""
    side = 0
    for _ in range(200):
        if (hi - lo) * h <= 1e-14:
            break
        s = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not (lo < s < hi):
            s = 0.5 * (lo + hi)
        f = _gd(Fd, yold, t, h, s, slot, e, Ev, n2, ki, z, em, mode, w, deflate)
        if f > 0.0:
            lo = s
            flo = f
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi = s
            fhi = f
            if side == 1:
                flo *= 0.5
            side = 1
        if f == 0.0:
            return s
    return hi


@njit(cache=True)
def knot_slope_jumps(ki, tl, t, du):
    """Each channel's input-slope jump at the knot t (the piece in force at ``tl`` before it,
    the one at t after), zero within the slopes' rounding (`_inputs.slope_scale`). Returns
    whether any channel's slope jumps."""
    anyj = False
    for c in range(ki.delays.size):
        du[c] = 0.0
        rl, dl = piece(ki.knots, ki.delays[c], t, tl)
        rr, dr = piece(ki.knots, ki.delays[c], t, t)
        if rl == rr:
            continue
        c_ = ki.coef
        sl = c_[rl, 1] + dl * (2.0 * c_[rl, 2] + 3.0 * dl * c_[rl, 3])
        sr = c_[rr, 1] + dr * (2.0 * c_[rr, 2] + 3.0 * dr * c_[rr, 3])
        scale = slope_scale(c_, rl, dl) + abs(sr)
        if abs(sr - sl) > SLOPE_ULPS * 2.220446049250313e-16 * scale:
            du[c] = sr - sl
            anyj = True
    return anyj


@njit(cache=True)
def at_knot(em, ki, tl, t, y, mode, slot, ne, mc, nw, z, za, fire, torn):
    """At a knot t that a step ended on: where an input's slope jumps, the relative velocity of
    every element attached to it jumps (the bodies' velocities are continuous). A stuck element
    so moved is torn loose, a slipping one driven through rest reverses (both decided again by
    the mode selection, ``torn``); a stick-force or normal-force function pushed below zero by
    the jump fires. Returns whether there is an event here; sets ``ga``/``za`` afresh."""
    n2 = 2 * em.n
    r = em.r
    Ev = mc.Ev
    ga, gtol, du = nw.ga, nw.gtol, nw.du
    jumped = knot_slope_jumps(ki, tl, t, du)
    fill_z_piece(t, t, y, n2, ki, z, em, mode, False, ki.om)
    ev = False
    if jumped:
        for j in range(em.m):
            dv = 0.0
            for c in range(r):
                dv += em.Gz[j, n2 + r + c] * du[c]
            if dv == 0.0:
                continue
            if mode[j] == STICK or (mode[j] * rowdot(em.Gz, j, z) <= 0.0
                                    and (mode[j] == 1 or mode[j] == -1)):
                torn[j] = True
                ev = True
    for e in range(ne):
        v = 0.0
        sc = 0.0
        for k in range(z.size):
            v += Ev[slot, e, k] * z[k]
            sc += abs(Ev[slot, e, k] * z[k])
        j = mc.einfo[slot, e, 0]
        old = ga[e]
        ga[e] = v
        gtol[e] = 64.0 * 2.220446049250313e-16 * sc + 1e-300
        fire[e] = (jumped and not torn[j] and v < -gtol[e] and old - v > 1e3 * gtol[e])
        ev = ev or fire[e]
        if abs(v) <= gtol[e]:
            za[e] = 1
    return ev


@njit(cache=True, _nrt=False)
def advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne, mc,
            rtol, atol, hmax, tab, nw, z, za, kz, fire, torn, ts, ys, ms, isev, nrow, kg,
            counters):
    """DOP853 in the mode of ``slot`` from (t, y) to the first event or t1. Steps end at the
    input's knots (`at_knot`). Returns ``(status, t, nrow, kg, have_event)`` with y, ``fire``
    and ``torn`` set at the event."""
    Acc, Ev, Gi = mc.Acc, mc.Ev, mc.Gi
    ga, gtol = nw.ga, nw.gtol
    n = em.n
    m = em.m
    n2 = 2 * n
    RA, RB, RC, RE3, RE5, RD = tab.A, tab.B, tab.C, tab.E3, tab.E5, tab.D
    nst = RB.size
    K = nw.K
    ytmp, ynew, yold, Fd, wtmp, smp = nw.ytmp, nw.ynew, nw.yold, nw.Fd, nw.wtmp, nw.smp
    # event functions at the start; a function at zero is unarmed (its root is here)
    for e in range(ne):
        v = 0.0
        sc = 0.0
        fill_z_piece(t, t, y, n2, ki, z, em, mode, False, ki.om)
        for k in range(z.size):
            v += Ev[slot, e, k] * z[k]
            sc += abs(Ev[slot, e, k] * z[k])
        ga[e] = v
        gtol[e] = 64.0 * 2.220446049250313e-16 * sc + 1e-300
        za[e] = 2 if kz[e] else (1 if abs(v) <= gtol[e] else 0)
    _rhs(t, t, y, slot, Acc, n, ki, z, K, 0, em, mode)
    counters[2] += 1
    # scipy select_initial_step
    d0 = 0.0
    d1 = 0.0
    for i in range(n2):
        sc = atol[i] + abs(y[i]) * rtol
        d0 += (y[i] / sc) ** 2
        d1 += (K[0, i] / sc) ** 2
    d0 = math.sqrt(d0 / n2)
    d1 = math.sqrt(d1 / n2)
    h0 = initial_step_h0(d0, d1, t1 - t)
    for i in range(n2):
        ytmp[i] = y[i] + h0 * K[0, i]
    _rhs(t + h0, t, ytmp, slot, Acc, n, ki, z, K, 1, em, mode)
    counters[2] += 1
    d2 = 0.0
    for i in range(n2):
        sc = atol[i] + abs(y[i]) * rtol
        d2 += ((K[1, i] - K[0, i]) / sc) ** 2
    d2 = math.sqrt(d2 / n2) / h0
    # a step below 1/2 rad of the fastest mode (hmax), so that 8 samples resolve the functions
    max_step = min(hmax, t1 - t0)
    h_abs = initial_step(h0, d1, d2, 7, t1 - t, max_step)
    exponent = -1.0 / 8.0
    n_steps = counters[0]
    gw = nw.gw
    stuck = False
    for j in range(em.m):
        stuck = stuck or mode[j] == 0
    while t < t1:
        if n_steps >= max_cells:
            counters[0] = n_steps
            return MAX_STEPS, t, nrow, kg, False
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        tk = next_knot(ci.R, ci.bk, t, nw.kc)
        h_want = h_abs
        clipped = False
        while True:
            if h_abs < min_step:
                counters[0] = n_steps
                return STEP_TOO_SMALL, t, nrow, kg, False
            t_new = fmin(t + h_abs, t1)
            clipped = tk < t_new
            if clipped:
                t_new = tk
            h = t_new - t
            h_abs = h
            for s in range(1, nst):
                for i in range(n2):
                    acc = 0.0
                    for j in range(s):
                        acc += RA[s, j] * K[j, i]
                    ytmp[i] = y[i] + h * acc
                _rhs(t + RC[s] * h, t, ytmp, slot, Acc, n, ki, z, K, s, em, mode)
            for i in range(n2):
                acc = 0.0
                for j in range(nst):
                    acc += RB[j] * K[j, i]
                ynew[i] = y[i] + h * acc
            _rhs(t + h, t, ynew, slot, Acc, n, ki, z, K, nst, em, mode)
            counters[2] += nst
            e5 = 0.0
            e3 = 0.0
            for i in range(n2):
                sc = atol[i] + fmax(abs(y[i]), abs(ynew[i])) * rtol
                a5 = 0.0
                a3 = 0.0
                for j in range(nst + 1):
                    a5 += RE5[j] * K[j, i]
                    a3 += RE3[j] * K[j, i]
                e5 += (a5 / sc) ** 2
                e3 += (a3 / sc) ** 2
            if e5 == 0.0 and e3 == 0.0:
                error_norm = 0.0
            else:
                error_norm = h * e5 / math.sqrt((e5 + 0.01 * e3) * n2)
            h_abs *= step_factor(error_norm, exponent, rejected)
            if error_norm < 1.0:
                break
            rejected = True
            counters[1] += 1
        if clipped and not rejected:
            h_abs = fmax(h_abs, h_want)  # a step cut short at a knot: keep the step size
        n_steps += 1
        # dense output (scipy DOP853._dense_output_impl)
        for s in range(nst + 1, RA.shape[0]):
            for i in range(n2):
                acc = 0.0
                for j in range(s):
                    acc += RA[s, j] * K[j, i]
                ytmp[i] = y[i] + h * acc
            _rhs(t + RC[s] * h, t, ytmp, slot, Acc, n, ki, z, K, s, em, mode)
        counters[2] += RA.shape[0] - nst - 1
        for i in range(n2):
            yold[i] = y[i]
            dy = ynew[i] - y[i]
            Fd[0, i] = dy
            Fd[1, i] = h * K[0, i] - dy
            Fd[2, i] = 2.0 * dy - h * (K[nst, i] + K[0, i])
            for rr in range(4):
                acc = 0.0
                for j in range(RA.shape[0]):
                    acc += RD[rr, j] * K[j, i]
                Fd[3 + rr, i] = h * acc
        # events: every function sampled at 8 points of the step
        sig = -1.0
        estar = -1
        for e in range(ne):
            # a function at zero when the mode starts is unarmed: it is armed once it has risen
            # above its tolerance (numerical samples cannot resolve a deflated root), and a
            # clearly negative sample before that is a short rise and fall, or a wrong mode
            smp[e, 0] = ga[e]
            fire[e] = False  # (here: it falls from the step's start; see the event below)
            for q in range(1, 9):
                smp[e, q] = _gd(Fd, yold, t, h, q / 8.0, slot, e, Ev, n2, ki, z, em, mode,
                                wtmp, False)
            for q in range(1, 9):
                if za[e] > 0:
                    if smp[e, q] > gtol[e]:
                        za[e] = 0  # armed from this sample on
                    elif smp[e, q] < -1e3 * gtol[e]:
                        # clearly negative: either it rose and fell back before a sample saw
                        # it (a slip shorter than an eighth of the step: 0.38 ms in a 10-ms
                        # step was measured), or it never rose -- the mode was wrong from its
                        # start. Halving towards the start tells them apart
                        s_neg = q / 8.0
                        f_neg = smp[e, q]
                        s_ = s_neg
                        rose = False
                        for _ in range(44):
                            s_ *= 0.5
                            f_ = _gd(Fd, yold, t, h, s_, slot, e, Ev, n2, ki, z, em, mode,
                                     wtmp, False)
                            if f_ > gtol[e]:
                                rose = True
                                break
                            if f_ < -1e3 * gtol[e]:
                                s_neg = s_
                                f_neg = f_
                        if rose:  # its first root after the start lies in (s_, s_neg]
                            rt = _root(Fd, yold, t, h, slot, e, Ev, n2, ki, z, em, mode, wtmp,
                                       False, s_, s_neg, f_, f_neg)
                            if sig < 0.0 or rt < sig:
                                sig = rt
                                estar = e
                        else:
                            sig = 0.0
                            estar = e
                            fire[e] = True
                        break
                    continue
                if smp[e, q] <= 0.0:
                    rt = _root(Fd, yold, t, h, slot, e, Ev, n2, ki, z, em, mode, wtmp, False,
                               (q - 1) / 8.0, q / 8.0, smp[e, q - 1], smp[e, q])
                    if sig < 0.0 or rt < sig:
                        sig = rt
                        estar = e
                    break
            else:
                # a sampled minimum near zero: golden-section search for a dip below it
                qm = 1
                for q in range(1, 8):
                    if smp[e, q] < smp[e, qm]:
                        qm = q
                scale = 0.0
                for q in range(9):
                    scale = fmax(scale, abs(smp[e, q]))
                if za[e] == 0 and smp[e, qm] < smp[e, qm - 1] and smp[e, qm] < smp[e, qm + 1] \
                        and smp[e, qm] < 1e-2 * scale:
                    a_ = (qm - 1) / 8.0
                    b_ = (qm + 1) / 8.0
                    gr = 0.6180339887498949
                    c_ = b_ - gr * (b_ - a_)
                    d_ = a_ + gr * (b_ - a_)
                    gmin = smp[e, qm]
                    smin = qm / 8.0
                    for _ in range(60):
                        fc = _gd(Fd, yold, t, h, c_, slot, e, Ev, n2, ki, z, em, mode, wtmp,
                                 False)
                        fd_ = _gd(Fd, yold, t, h, d_, slot, e, Ev, n2, ki, z, em, mode, wtmp,
                                  False)
                        if fc < fd_:
                            b_ = d_
                            if fc < gmin:
                                gmin = fc
                                smin = c_
                        else:
                            a_ = c_
                            if fd_ < gmin:
                                gmin = fd_
                                smin = d_
                        if gmin <= 0.0 or (b_ - a_) * h < 1e-12:
                            break
                        c_ = b_ - gr * (b_ - a_)
                        d_ = a_ + gr * (b_ - a_)
                    if gmin <= 0.0:
                        rt = _root(Fd, yold, t, h, slot, e, Ev, n2, ki, z, em, mode, wtmp, False,
                                   (qm - 1) / 8.0, smin, smp[e, qm - 1], gmin)
                        if sig < 0.0 or rt < sig:
                            sig = rt
                            estar = e
        te = t_new if sig < 0.0 else fmin(t + sig * h, t_new)
        # output rows up to te
        if record:
            while kg <= nint:
                tg = t1 if kg >= nint else t0 + kg * dt_out
                if tg > te or (sig >= 0.0 and tg >= te):
                    break
                if tg >= t_new:
                    for i in range(n2):
                        ys[nrow, i] = ynew[i]
                else:
                    _dense(Fd, yold, (tg - t) / h, wtmp)
                    for i in range(n2):
                        ys[nrow, i] = wtmp[i]
                ts[nrow] = tg
                for j in range(m):
                    ms[nrow, j] = mode[j]
                isev[nrow] = False
                nrow += 1
                kg += 1
        if sig < 0.0:
            tl = t
            t = t_new
            for i in range(n2):
                y[i] = ynew[i]
                K[0, i] = K[nst, i]
            for e in range(ne):
                ga[e] = smp[e, 8]
            if clipped:
                # a knot: the next piece starts (its slope may jump)
                for e in range(ne):
                    fire[e] = False
                if at_knot(em, ki, tl, t, y, mode, slot, ne, mc, nw, z, za, fire, torn):
                    counters[0] = n_steps
                    return SUCCESS, t, nrow, kg, True
                _rhs(t, t, y, slot, Acc, n, ki, z, K, 0, em, mode)
                counters[2] += 1
            if stuck:
                # back onto g_S = 0 (the integrator drifts off at its tolerance), and f again
                fill_z_piece(t, t, y, n2, ki, z, em, mode, False, ki.om)
                project(z, slot, mode, em, Gi, gw)
                for i in range(n2):
                    y[i] = z[i]
                _rhs(t, t, y, slot, Acc, n, ki, z, K, 0, em, mode)
                counters[2] += 1
            continue
        # an event at te: the state, and the functions firing with it (within 1e-11 s)
        if te >= t_new:
            for i in range(n2):
                wtmp[i] = ynew[i]
        else:
            _dense(Fd, yold, sig, wtmp)
        s2 = fmin(1.0, sig + 1e-11 / h)
        for e in range(ne):
            v = _g(te, t, wtmp, slot, e, Ev, n2, ki, z, em, mode)
            v2 = _gd(Fd, yold, t, h, s2, slot, e, Ev, n2, ki, z, em, mode, ytmp, False)
            tol = 1e3 * gtol[e]
            if sig == 0.0 and abs(smp[e, 0]) <= gtol[e]:
                # an event where the step starts (a mode wrong from its start): of the
                # functions at zero there, those falling from it fire together; one rising
                # sits on the root it started on (firing it too, the selection repeated the
                # mode endlessly: a false chattering)
                fire[e] = fire[e] or e == estar
            else:
                fire[e] = e == estar or ((v <= tol or v2 <= 0.0) if za[e] == 0 else v < -tol)
        for i in range(n2):
            y[i] = wtmp[i]
        counters[0] = n_steps
        return SUCCESS, te, nrow, kg, True
    counters[0] = n_steps
    return SUCCESS, t, nrow, kg, False
