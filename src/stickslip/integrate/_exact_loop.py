"""The one event loop of the exact treatment (compiled): advance, locate, select, commit.

``_solve(kind, ...)`` owns the events, the mode changes, the Zeno guard and the output; the
propagator -- closed form (`_closed`, harmonic and piecewise-polynomial inputs) or DOP853
(`_numerical`, the cross-check) -- is its one pluggable part: from ``(t, y, mode)`` it advances
until the first event function can reach zero (or the end), writing the output rows on the way,
and reports the state there and which functions fire. The loop then decides the new modes
jointly (`_modes.select_modes`), records the switches, projects the state onto the new stick
constraints and restarts the propagator. ``kind`` is a compile-time constant of the two entry
points `solve_closed` and `solve_numerical`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..codes import BOX_FAILED, CHATTERING, EVENT_SLIP, EVENT_STICK, MAX_EVENTS, MAX_STEPS
from ..codes import STEP_TOO_SMALL, SUCCESS
from . import _closed as CL
from . import _numerical as NU
from ._inputs import input_eval
from ._modes import (
    EV_ZERO, FIRED_NONE, FIRED_START, FIRED_TORN, STICK, build_mode, find_slot, fired_flag,
    project, select_modes,
)
from ._poly import KMAX, pder, pval, taylor_vectors
from .contracts import ExactRun

CLOSED = 0
NUMERICAL = 1
N_COUNTERS = 10
C_CELLS, C_REJ, C_NFEV, C_BUILDS, C_HITS, C_MISSES, C_PROP, C_TAYLOR, C_ROOTS, C_SEL = range(10)


@njit(cache=True)
def _gridtime(k, nint, t0, t1, dt):
    return t1 if k >= nint else t0 + k * dt


@njit(cache=True)
def _fill_z(t, y, n2, ki, z):
    for i in range(n2):
        z[i] = y[i]
    input_eval(ki.harm, ki.knots, ki.coef, ki.delays, t, z, n2)
    z[z.size - 1] = 1.0


@njit(cache=True)
def _grow(ts, ys, ms, isev, nrow, cap):
    ts2 = np.empty(cap)
    ys2 = np.empty((cap, ys.shape[1]))
    ms2 = np.empty((cap, ms.shape[1]), np.int8)
    ie2 = np.zeros(cap, np.bool_)
    ts2[:nrow] = ts[:nrow]
    ys2[:nrow] = ys[:nrow]
    ms2[:nrow] = ms[:nrow]
    ie2[:nrow] = isev[:nrow]
    return ts2, ys2, ms2, ie2


@njit(cache=True)
def _grow_events(ev_t, ev_j, ev_k, ne, cap):
    a = np.empty(cap)
    b = np.empty(cap, np.int64)
    c = np.empty(cap, np.int64)
    a[:ne] = ev_t[:ne]
    b[:ne] = ev_j[:ne]
    c[:ne] = ev_k[:ne]
    return a, b, c


@njit(cache=True)
def _put_row(ts, ys, ms, isev, row, t, y, mode, n2, m, ev):
    ts[row] = t
    for i in range(n2):
        ys[row, i] = y[i]
    for j in range(m):
        ms[row, j] = mode[j]
    isev[row] = ev


@njit(cache=True)
def solve_closed(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
                 chatter_window, slots, slots2):
    return _solve(CLOSED, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                  max_chatter, chatter_window, slots, slots2, 0.0, 0.0, 0.0, NU.empty_tableau())


@njit(cache=True)
def solve_numerical(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                    max_chatter, chatter_window, slots, rtol, atol, hmax, tab):
    return _solve(NUMERICAL, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                  max_chatter, chatter_window, slots, 1, rtol, atol, hmax, tab)


@njit(cache=True, inline="always")
def _solve(kind, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
           chatter_window, slots, slots2, rtol, atol, hmax, tab):
    n = em.n
    m = em.m
    nz = em.nz
    n2 = 2 * n
    mm = max(m, 1)
    ne_max = max(3 * m, 1)
    N = ci.om.size
    R = ci.R
    nx = n2 + 1 + 4 * R
    nsw = 2 * N
    S = slots
    # ---- the mode cache (rows over z) ------------------------------------------------------
    keys = np.zeros(S, np.int64)
    cmodes = np.zeros((S, mm), np.int8)
    used = np.full(S, -1, np.int64)
    clock = np.zeros(1, np.int64)
    F = np.zeros((S, mm, nz))
    Acc = np.zeros((S, n, nz))
    Ev = np.zeros((S, ne_max, nz))
    einfo = np.zeros((S, ne_max, 2), np.int64)
    nev = np.zeros(S, np.int64)
    Gi = np.zeros((S, mm, mm))
    # ---- the closed-form propagator's caches ------------------------------------------------
    cS = S if kind == CLOSED else 1
    Ax = np.zeros((cS, nx, nx))
    Pi = np.zeros((cS, n2, max(nsw, 1)))
    Br = np.zeros((cS, n2, max(nsw, 1)))
    Ex = np.zeros((cS, ne_max, nx))
    Es = np.zeros((cS, ne_max, max(nsw, 1)))
    D2 = np.zeros((cS, ne_max, nx))
    M2h = np.zeros((cS, ne_max))
    Ah = np.zeros((cS, ne_max))
    rho = np.zeros(cS)
    hcell = np.zeros(cS)
    taylor_only = np.zeros(cS, np.bool_)
    spent = np.zeros(cS)
    l2of = np.full(cS, -1, np.int64)
    S2 = slots2 if kind == CLOSED else 1
    owner2 = np.full(S2, -1, np.int64)
    used2 = np.zeros(S2, np.int64)
    Ec = np.zeros((S2, nx, nx))
    Bc = np.zeros((S2, nx, nx))
    Yr = np.zeros((S2, CL.JMAX - 1 if record else 1, n2, nx + nsw))
    rotc = np.zeros((S2, max(N, 1)))
    rots = np.zeros((S2, max(N, 1)))
    J2 = np.zeros(S2, np.int64)
    hc2 = np.zeros(S2)
    nsub2 = np.ones(S2, np.int64)
    # ---- output ---------------------------------------------------------------------------
    span = t1 - t0
    nint = 1
    if record:
        nint = max(1, int(math.ceil(span / dt_out - 1e-9)))
    cap = (nint + 1 if record else 2) + 64
    ts = np.empty(cap)
    ys = np.empty((cap, n2))
    ms = np.empty((cap, mm), np.int8)
    isev = np.zeros(cap, np.bool_)
    ecap = 64
    ev_t = np.empty(ecap)
    ev_j = np.empty(ecap, np.int64)
    ev_k = np.empty(ecap, np.int64)
    counters = np.zeros(N_COUNTERS, np.int64)
    diag = np.zeros(1)
    status = SUCCESS
    # ---- work -----------------------------------------------------------------------------
    z = np.zeros(nz)
    y = y0.copy()
    x = np.zeros(nx)
    xb = np.zeros(nx)
    sv = np.zeros(max(nsw, 1))
    sb = np.zeros(max(nsw, 1))
    srow = np.zeros(max(nsw, 1))
    X = np.zeros((KMAX, nx))
    Xa = np.zeros((KMAX, nx))
    Pc = np.zeros(KMAX)
    Sc = np.zeros(KMAX)
    stack = np.zeros(160)
    ga = np.zeros(ne_max)
    gb = np.zeros(ne_max)
    gtol = np.zeros(ne_max)
    za = np.zeros(ne_max, np.int8)
    kz = np.zeros(ne_max, np.bool_)
    mode_prev = np.zeros(mm, np.int8)
    fire = np.zeros(ne_max, np.bool_)
    xbar = np.zeros(nx)
    fb = np.zeros((5, mm))
    ib = np.zeros((4, mm), np.int64)
    Gw = np.zeros((mm, mm))
    Fw = np.zeros(mm)
    aw = np.zeros(mm)
    gw = np.zeros(mm)
    mode = np.zeros(mm, np.int8)
    mode_new = np.zeros(mm, np.int8)
    fired = np.zeros(mm, np.int64)
    torn = np.zeros(mm, np.bool_)
    nst = NU.stages(tab)
    nw = NU.new_workspace(n2, nst, ne_max, tab)

    # ---- start: every element at rest is decided jointly ------------------------------------
    t = t0
    _fill_z(t, y, n2, ki, z)
    for j in range(m):
        fired[j] = FIRED_START
        mode[j] = STICK
    if select_modes(z, mode, fired, em, mode_new, fb, ib, Gw, Fw, aw) < 0:
        status = BOX_FAILED
    counters[C_SEL] += 1
    for j in range(m):
        mode[j] = mode_new[j]
    slot, found = find_slot(mode, m, keys, cmodes, used, clock)
    build_mode(mode, em, slot, F, Acc, Ev, einfo, nev, Gi)
    counters[C_BUILDS] += 1
    counters[C_MISSES] += 1
    if kind == CLOSED:
        CL.mode_closed(slot, em, ci, Acc, Ev, nev, Ax, Pi, Br, Ex, Es, D2, M2h, Ah, rho,
                       hcell, taylor_only, span)
        l2of[slot] = -1
        spent[slot] = 0.0
    diag[0] = max(diag[0], project(z, slot, mode, em, Gi, gw))
    for i in range(n2):
        y[i] = z[i]
    _put_row(ts, ys, ms, isev, 0, t, y, mode, n2, m, False)
    nrow = 1
    kg = 1  # next grid row
    n_events = 0
    chatter = 0
    t_last = -np.inf
    while status == SUCCESS:
        # ---- advance to the next event (or the end) ----------------------------------------
        if kind == CLOSED:
            res = _advance_closed(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y,
                                  mode, slot, Acc, Ev, einfo, nev, Ax, Pi, Br, Ex, Es, D2,
                                  M2h, Ah, rho, hcell, taylor_only, spent, l2of, owner2,
                                  used2, Ec, Bc, Yr, rotc, rots, J2, hc2, nsub2, x, xb, sv, sb,
                                  srow, X, Xa, Pc, Sc, stack, ga, gb, gtol, za, kz, fire, torn,
                                  xbar, ts, ys, ms, isev, nrow, kg, counters)
        else:
            res = NU.advance(em, ki, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot,
                             F, Acc, Ev, einfo, nev, Gi, rtol, atol, hmax, tab, nw, z, ga, gtol,
                             za, kz, fire, ts, ys, ms, isev, nrow, kg, counters)
        st, t, nrow, kg, have_event = res
        if st != SUCCESS:
            status = st
            break
        if not have_event:
            break
        # ---- an event at t: which elements, then the joint decision --------------------------
        for j in range(m):
            fired[j] = FIRED_TORN if torn[j] else FIRED_NONE
            torn[j] = False
        for e in range(nev[slot]):
            if fire[e]:
                fired[einfo[slot, e, 0]] = fired_flag(einfo[slot, e, 1])
        # room for the two event rows and every grid row still to come
        need_rows = nrow + 4 + (nint + 1 - kg if record else 2)
        if need_rows >= ts.size:
            ts, ys, ms, isev = _grow(ts, ys, ms, isev, nrow, need_rows + ts.size // 4 + 8)
        _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
        nrow += 1
        _fill_z(t, y, n2, ki, z)
        if select_modes(z, mode, fired, em, mode_new, fb, ib, Gw, Fw, aw) < 0:
            status = BOX_FAILED
            break
        counters[C_SEL] += 1
        # Zeno / chattering: mode selections piling up at one instant
        if t - t_last <= chatter_window * max(1.0, abs(t)):
            chatter += 1
        else:
            chatter = 0
        t_last = t
        if chatter >= max_chatter:
            status = CHATTERING
            break
        nswitch = 0
        for j in range(m):
            if mode_new[j] != mode[j]:
                nswitch += 1
        if n_events + nswitch > max_events:
            status = MAX_EVENTS
            break
        for j in range(m):
            mode_prev[j] = mode[j]
        for j in range(m):
            if mode_new[j] != mode[j]:
                if n_events == ecap:
                    ecap *= 2
                    ev_t, ev_j, ev_k = _grow_events(ev_t, ev_j, ev_k, n_events, ecap)
                ev_t[n_events] = t
                ev_j[n_events] = j
                ev_k[n_events] = EVENT_STICK if mode_new[j] == STICK else EVENT_SLIP
                n_events += 1
                mode[j] = mode_new[j]
        if nswitch > 0:
            slot, found = find_slot(mode, m, keys, cmodes, used, clock)
            if found:
                counters[C_HITS] += 1
            else:
                counters[C_MISSES] += 1
                build_mode(mode, em, slot, F, Acc, Ev, einfo, nev, Gi)
                counters[C_BUILDS] += 1
                if kind == CLOSED:
                    CL.mode_closed(slot, em, ci, Acc, Ev, nev, Ax, Pi, Br, Ex, Es, D2, M2h,
                                   Ah, rho, hcell, taylor_only, span)
                    if l2of[slot] >= 0:
                        owner2[l2of[slot]] = -1
                    l2of[slot] = -1
                    spent[slot] = 0.0
            diag[0] = max(diag[0], project(z, slot, mode, em, Gi, gw))
            for i in range(n2):
                y[i] = z[i]
            _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
            nrow += 1
            # the relative velocity of an element that just broke away or reversed starts at
            # zero: its root here is known (deflated, not found again)
            for e in range(nev[slot]):
                j = einfo[slot, e, 0]
                kz[e] = (einfo[slot, e, 1] == EV_ZERO and mode[j] != mode_prev[j]
                         and (mode_prev[j] == STICK or fired[j] != FIRED_NONE))
        else:
            # nothing switched (a grazing contact): the row before is not an event row
            nrow -= 1
        if t >= t1:
            break
    if not record and nrow < 2 or (not record and ts[nrow - 1] != t):
        _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, False)
        nrow += 1
    return ExactRun(ts[:nrow], ys[:nrow], ms[:nrow, :m], isev[:nrow], ev_t[:n_events],
                    ev_j[:n_events], ev_k[:n_events], counters, diag, status, t)


@njit(cache=True, inline="always")
def _enter_closed(ci, t, y, slot, n2, nx, Pi, Ex, Es, Ah, nev, x, sv, ga, gtol, za, kz):
    """The closed state at (t, y) in the mode of ``slot``: ``x = [y - Pi s, 1, p]``, and the
    event functions there: value, zero tolerance and at-zero flag ``za`` (1: within rounding,
    2: known to start at zero -- ``kz``, the relative velocity of an element that just broke
    away or reversed)."""
    nsw = 2 * ci.om.size
    CL.set_harmonics(ci.om, t, sv)
    for i in range(n2):
        s = y[i]
        for k in range(nsw):
            s -= Pi[slot, i, k] * sv[k]
        x[i] = s
    x[n2] = 1.0
    CL.poly_state(ci, t, x, n2)
    for e in range(nev[slot]):
        v = 0.0
        sc = 0.0
        for i in range(nx):
            term = Ex[slot, e, i] * x[i]
            v += term
            sc += abs(term)
        for k in range(nsw):
            term = Es[slot, e, k] * sv[k]
            v += term
            sc += abs(term)
        ga[e] = v
        gtol[e] = 64.0 * CL.EPS * sc + 1e-300
        za[e] = 2 if kz[e] else (1 if abs(v) <= gtol[e] else 0)


@njit(cache=True)
def _advance_closed(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot,
                    Acc, Ev, einfo, nev, Ax, Pi, Br, Ex, Es, D2, M2h, Ah, rho, hcell,
                    taylor_only, spent, l2of, owner2, used2, Ec, Bc, Yr, rotc, rots, J2, hc2,
                    nsub2, x, xb, sv, sb, srow, X, Xa, Pc, Sc, stack, ga, gb, gtol, za, kz,
                    fire, torn, xbar, ts, ys, ms, isev, nrow, kg, counters):
    """Advance in the mode of ``slot`` from (t, y) to the first event or t1; see the module
    docstring of `_closed`. Returns ``(status, t, nrow, kg, have_event)`` with y (and ``fire``)
    set at the event."""
    n = em.n
    m = em.m
    n2 = 2 * n
    N = ci.om.size
    nsw = 2 * N
    R = ci.R
    nx = n2 + 1 + 4 * R
    ne = nev[slot]
    _enter_closed(ci, t, y, slot, n2, nx, Pi, Ex, Es, Ah, nev, x, sv, ga, gtol, za, kz)
    hc = hcell[slot]
    # a standard cell: J output intervals (dt_out <= hcell), or 1/nsub of one, or hcell
    if record:
        if dt_out <= hc:
            J = min(CL.JMAX, int(hc / dt_out))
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
    cost2 = 60.0 * nx * nx * nx + J * n2 * nx * nx
    tknot = CL.next_knot(ci, t) if R > 0 else np.inf
    isub = 0  # with nsub > 1: sub-cells done in the current output interval
    if record and nsub > 1:
        T0 = _gridtime(kg - 1, nint, t0, t1, dt_out)
        isub = int(math.floor((t - T0) / hstd + 1e-9))
    n_cells = counters[C_CELLS]
    while True:
        if n_cells >= max_cells:
            counters[C_CELLS] = n_cells
            return MAX_STEPS, t, nrow, kg, False
        n_cells += 1
        # ---- where this cell ends -----------------------------------------------------------
        tg = _gridtime(kg, nint, t0, t1, dt_out) if record else t1
        aligned = False
        if record:
            if nsub == 1:
                aligned = t == _gridtime(kg - 1, nint, t0, t1, dt_out) and kg - 1 + J < nint
                tb = _gridtime(kg - 1 + J, nint, t0, t1, dt_out) if aligned else tg
            else:
                T0 = _gridtime(kg - 1, nint, t0, t1, dt_out)
                tsub = T0 + (isub + 1) * hstd if isub + 1 < nsub else tg
                aligned = kg < nint and abs(t - (T0 + isub * hstd)) <= 1e-12 * hstd
                tb = tsub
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
            counters[C_CELLS] = n_cells
            return STEP_TOO_SMALL, t, nrow, kg, False
        use2 = aligned and not taylor_only[slot] and abs(h - hstd) <= 1e-12 * hstd
        l2 = l2of[slot]
        if use2 and l2 < 0 and spent[slot] >= cost2:
            # the mode has paid for its cached propagators (ski rental): build them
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
            J2[l2] = J
            hc2[l2] = hstd
            CL.mode_level2(slot, l2, nx, n2, N, dt_out, J if record and nsub == 1 else 1,
                           hstd, ci.om, Ax, Pi, Ec, Bc, Yr, rotc, rots)
            counters[C_PROP] += 1
        if l2 >= 0:
            used2[l2] = n_cells
        use2 = use2 and l2 >= 0
        # ---- propagate ----------------------------------------------------------------------
        K = 0
        if use2:
            for i in range(nx):
                v = 0.0
                for k in range(nx):
                    v += Ec[l2, i, k] * x[k]
                xb[i] = v
            for k in range(N):
                c = rotc[l2, k]
                s_ = rots[l2, k]
                a = sv[2 * k]
                b = sv[2 * k + 1]
                sb[2 * k] = a * c + b * s_
                sb[2 * k + 1] = b * c - a * s_
            if n_cells & 63 == 0:
                CL.set_harmonics(ci.om, tb, sb)
        else:
            K = _taylor(Ax, Br, slot, x, sv, ci.om, h, X, nx, n2, N, taylor_only[slot])
            counters[C_TAYLOR] += 1
            spent[slot] += K * nx * nx
            for i in range(nx):
                v = 0.0
                for k in range(K - 1, -1, -1):
                    v += X[k, i]
                xb[i] = v
            CL.set_harmonics(ci.om, tb, sb)
        if R > 0:
            # the generator exactly from the coefficients (no drift); at a knot the piece that
            # ends there (its left limit) -- the next piece is taken on at the restart below
            CL.poly_state(ci, tb, xb, n2, tb == tknot)
        # ---- event functions at the cell end, and the exclusion test -------------------------
        # a function is excluded on the cell when both ends are positive and above the largest
        # dip its curvature bound allows, M2 h^2 / 8; the others are searched on their Taylor
        # polynomial. The bound of |x| over the cell: expm(|At| h) |x_a| (standard cells) or
        # the Taylor vectors' magnitudes (Taylor cells).
        if use2:
            for i in range(nx):
                v = 0.0
                for k in range(nx):
                    v += Bc[l2, i, k] * abs(x[k])
                xbar[i] = v
        else:
            for i in range(nx):
                v = 0.0
                for k in range(K):
                    v += abs(X[k, i])
                xbar[i] = 1.000001 * v
        need = False
        forced = taylor_only[slot]
        for e in range(ne):
            fire[e] = False
            v = 0.0
            for i in range(nx):
                v += Ex[slot, e, i] * xb[i]
            for k in range(nsw):
                v += Es[slot, e, k] * sb[k]
            gb[e] = v
            bad = za[e] > 0 or forced or v <= gtol[e]
            if not bad:
                m2 = M2h[slot, e]
                for i in range(nx):
                    m2 += D2[slot, e, i] * xbar[i]
                bad = min(ga[e], v) <= 0.125 * m2 * h * h + gtol[e]
            fire[e] = bad  # (reused below as "searched": no event has fired yet)
            need = need or bad
        sig = -1.0
        estar = -1
        if need:
            if K == 0:
                K = _taylor(Ax, Br, slot, x, sv, ci.om, h, X, nx, n2, N, forced)
            counters[C_ROOTS] += 1
            CL.abs_taylor(Ax, slot, x, h, Xa, K, nx)
            for e in range(ne):
                if not fire[e]:
                    continue
                r_ = CL.cell_root(Ex, Es, slot, e, X, Xa, K, nx, sv, ci.om, h, za[e], Pc, Sc,
                                  stack)
                if r_ >= 0.0 and (sig < 0.0 or r_ < sig):
                    sig = r_
                    estar = e
        te = tb
        if sig >= 0.0:
            te = t + sig * h
            if te > tb:
                te = tb
        # ---- output rows inside the cell (up to the event) --------------------------------
        if record:
            if use2 and J2[l2] > 1 and nsub == 1:
                jmax = J
                for j in range(1, jmax):
                    tj = _gridtime(kg, nint, t0, t1, dt_out)
                    if tj > te or (sig >= 0.0 and tj >= te):
                        break
                    _row_cached(Yr, l2, j - 1, x, sv, nx, nsw, n2, ys, nrow)
                    ts[nrow] = tj
                    for q in range(m):
                        ms[nrow, q] = mode[q]
                    isev[nrow] = False
                    nrow += 1
                    kg += 1
            else:
                while kg <= nint:
                    tj = _gridtime(kg, nint, t0, t1, dt_out)
                    if tj >= tb or tj > te or (sig >= 0.0 and tj >= te):
                        break
                    _row_taylor(X, K, (tj - t) / h, Pi, slot, ci.om, tj, nx, n2, nsw, ys, nrow,
                                srow)
                    ts[nrow] = tj
                    for q in range(m):
                        ms[nrow, q] = mode[q]
                    isev[nrow] = False
                    nrow += 1
                    kg += 1
        if sig >= 0.0:
            # ---- the event: the state there, and which functions fire together -------------
            for i in range(nx):
                xb[i] = pval_col(X, K, i, sig)
            CL.set_harmonics(ci.om, te, sb)
            # which functions fire with it: those whose polynomial is, at the root, within its
            # rounding plus its slope times the root's own uncertainty (two roots closer than
            # their rounding are one instant, decided jointly)
            CL.event_polynomial(Ex, Es, slot, estar, X, Xa, K, nx, sv, ci.om, h, Pc, Sc)
            dstar = abs(pder(Pc, 0, K, sig))
            dsig = 64.0 * CL.EPS * pval(Sc, 0, K, sig) / max(dstar, 1e-300)
            window = max(8.0 * CL.EPS * max(abs(te), h) / h, 4.0 * dsig)
            for e in range(ne):
                if e == estar:
                    fire[e] = True
                    continue
                CL.event_polynomial(Ex, Es, slot, e, X, Xa, K, nx, sv, ci.om, h, Pc, Sc)
                v = pval(Pc, 0, K, sig)
                tol_e = 64.0 * CL.EPS * pval(Sc, 0, K, sig) + 1e-300
                fire[e] = za[e] != 2 and v <= tol_e + abs(pder(Pc, 0, K, sig)) * window
                if not fire[e]:
                    r2 = CL.cell_root(Ex, Es, slot, e, X, Xa, K, nx, sv, ci.om, h, za[e], Pc,
                                      Sc, stack)
                    fire[e] = r2 >= 0.0 and r2 <= sig + window
            for i in range(n2):
                s = xb[i]
                for k in range(nsw):
                    s += Pi[slot, i, k] * sb[k]
                y[i] = s
            counters[C_CELLS] = n_cells
            return SUCCESS, te, nrow, kg, True
        # ---- no event in the cell: move on ----------------------------------------------------
        for i in range(nx):
            x[i] = xb[i]
        for k in range(nsw):
            sv[k] = sb[k]
        for e in range(ne):
            ga[e] = gb[e]
            za[e] = 0
        t = tb
        if record:
            if nsub > 1:
                isub += 1
            if t == _gridtime(kg, nint, t0, t1, dt_out) and kg <= nint:
                for i in range(n2):
                    s = x[i]
                    for k in range(nsw):
                        s += Pi[slot, i, k] * sv[k]
                    ys[nrow, i] = s
                ts[nrow] = t
                for q in range(m):
                    ms[nrow, q] = mode[q]
                isev[nrow] = False
                nrow += 1
                kg += 1
                isub = 0
        if t >= t1:
            for i in range(n2):
                s = x[i]
                for k in range(nsw):
                    s += Pi[slot, i, k] * sv[k]
                y[i] = s
            counters[C_CELLS] = n_cells
            return SUCCESS, t, nrow, kg, False
        if t == tknot:
            # a knot: the next polynomial piece starts; value, slope or curvature may jump,
            # so the event functions are evaluated afresh (a function pushed below zero, or a
            # stuck element torn loose by a velocity jump, is an event now)
            for i in range(n2):
                s = x[i]
                for k in range(nsw):
                    s += Pi[slot, i, k] * sv[k]
                y[i] = s
            for e in range(ne):
                kz[e] = False
            _enter_closed(ci, t, y, slot, n2, nx, Pi, Ex, Es, Ah, nev, x, sv, ga, gtol, za, kz)
            tknot = CL.next_knot(ci, t)
            jump = False
            for e in range(ne):
                fire[e] = ga[e] < -gtol[e]
                jump = jump or fire[e]
            if _stuck_torn(em, ki, t, y, mode, n2, torn) or jump:
                counters[C_CELLS] = n_cells
                return SUCCESS, t, nrow, kg, True
            for e in range(ne):
                za[e] = 1 if abs(ga[e]) <= gtol[e] else 0


@njit(cache=True)
def _stuck_torn(em, ki, t, y, mode, n2, torn):
    """Mark the stuck elements whose relative velocity left zero (an input's velocity jump);
    True if there is one."""
    z = np.zeros(em.nz)
    _fill_z(t, y, n2, ki, z)
    anyt = False
    for j in range(em.m):
        if mode[j] == STICK:
            g = 0.0
            sc = 0.0
            for i in range(em.nz):
                g += em.Gz[j, i] * z[i]
                sc += abs(em.Gz[j, i] * z[i])
            if abs(g) > 1e3 * 64.0 * CL.EPS * sc + 1e-300:
                torn[j] = True
                anyt = True
    return anyt


@njit(cache=True, inline="always")
def pval_col(X, K, i, s):
    v = 0.0
    for k in range(K - 1, -1, -1):
        v = v * s + X[k, i]
    return v


@njit(cache=True)
def _taylor(Ax, Br, slot, x, sv, om, h, X, nx, n2, N, forced):
    """Taylor vectors of the closed state over a cell, as many as the fastest harmonic needs
    too (the event functions' harmonic parts are expanded to the same order; the state's
    series may end sooner, e.g. a nilpotent mode: its further vectors are zero)."""
    K = _taylor_state(Ax, Br, slot, x, sv, om, h, X, nx, n2, N, forced)
    wh = 0.0
    for k in range(N):
        wh = max(wh, om[k] * h)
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
def _taylor_state(Ax, Br, slot, x, sv, om, h, X, nx, n2, N, forced):
    """Taylor vectors of the closed state over a cell; with a resonant harmonic (``forced``)
    its forcing ``Br s(t)`` enters the recursion with the harmonics' exact derivatives."""
    if not forced:
        return taylor_vectors(Ax[slot], x, h, X, nx)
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
                # (k-1)-th Taylor coefficient of s(t) (in the cell fraction): rotated by
                # (k-1) quarter turns, times (w h)^(k-1) / (k-1)!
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


@njit(cache=True)
def _row_cached(Yr, l2, j, x, sv, nx, nsw, n2, ys, row):
    """``ys[row] = Yr[l2, j] . [x, s]``: an output row inside a standard cell."""
    for i in range(n2):
        a = 0.0
        for k in range(nx):
            a += Yr[l2, j, i, k] * x[k]
        for k in range(nsw):
            a += Yr[l2, j, i, nx + k] * sv[k]
        ys[row, i] = a


@njit(cache=True)
def _row_taylor(X, K, s, Pi, slot, om, tj, nx, n2, nsw, ys, row, sw):
    """An output row inside a Taylor cell: the series at the fraction s, plus ``Pi s(tj)``."""
    CL.set_harmonics(om, tj, sw)
    for i in range(n2):
        v = pval_col(X, K, i, s)
        for k in range(nsw):
            v += Pi[slot, i, k] * sw[k]
        ys[row, i] = v

