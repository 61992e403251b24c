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
from collections import namedtuple

import numpy as np
from numba import njit

from ..codes import (
    BOX_FAILED, CHATTERING, EVENT_LIFT, EVENT_SLIP, EVENT_STICK, MAX_EVENTS, SUCCESS,
)
from . import _closed as CL
from . import _closed_data as CD
from . import _numerical as NU
from ._modes import (
    C_BUILDS, C_HITS, C_MISSES, C_PROP, C_SEL, EV_ZERO, FIRED_CONTACT, FIRED_LIFT, FIRED_NONE,
    FIRED_START, FIRED_TORN, LIFTED,
    N_COUNTERS, STICK, at_rest, build_mode, fill_z, find_slot, fired_flag, new_mode_cache,
    project, reset_mode_cache, select_modes,
)
from .contracts import ExactRun

CLOSED = 0
NUMERICAL = 1

#: the per-mode caches of a run (`_modes.ModeCache`, `_closed_data.ClosedCache`), kept by the
#: driver between runs of one shape and emptied at each run's start (`exact.workspace`)
ExactWorkspace = namedtuple("ExactWorkspace", ["mc", "cc"])


@njit(cache=True)
def new_workspace(n, m, nz, slots, cslots, slots2, nx, n2, N, ne, jrows):
    """An `ExactWorkspace` of ``slots`` modes (``cslots`` of them with closed-form data) and
    ``slots2`` cached propagators (``jrows`` row propagators each) -- address space only:
    memory is touched when a run fills a slot."""
    return ExactWorkspace(new_mode_cache(n, m, nz, slots),
                          CD.new_closed_cache(cslots, slots2, nx, n2, N, ne, jrows))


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


@njit(cache=True, _nrt=False)
def _put_row(ts, ys, ms, isev, row, t, y, mode, n2, m, ev):
    ts[row] = t
    for i in range(n2):
        ys[row, i] = y[i]
    for j in range(m):
        ms[row, j] = mode[j]
    isev[row] = ev


@njit(cache=True)
def solve_closed(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
                 chatter_window, ws):
    return _solve(CLOSED, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                  max_chatter, chatter_window, ws, 0.0, 0.0, 0.0, NU.empty_tableau())


@njit(cache=True)
def solve_numerical(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                    max_chatter, chatter_window, ws, rtol, atol, hmax, tab):
    return _solve(NUMERICAL, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                  max_chatter, chatter_window, ws, rtol, atol, hmax, tab)


EPS = 2.220446049250313e-16
TOUCH_ULPS = 1e3  # a slope within this many roundings of its terms is zero (a touch)


@njit(cache=True, _nrt=False)
def normal_slope(em, Acc, slot, j, z):
    """``dN_j/dt`` at z in the mode of ``slot`` (N over q, v, u, u': its rates are v, the
    mode's accelerations, u', u''), and the size of its terms."""
    n = em.n
    r = em.r
    n2 = 2 * n
    d = 0.0
    sc = 0.0
    for i in range(n):
        a = em.Nz[j, i] * z[n + i]
        d += a
        sc += abs(a)
        c = em.Nz[j, n + i]
        if c != 0.0:
            acc = 0.0
            for k in range(em.nz):
                acc += Acc[slot, i, k] * z[k]
            d += c * acc
            sc += abs(c * acc)
    for c_ in range(r):
        a = em.Nz[j, n2 + c_] * z[n2 + r + c_]
        b = em.Nz[j, n2 + r + c_] * z[n2 + 2 * r + c_]
        d += a + b
        sc += abs(a) + abs(b)
    return d, sc


@njit(cache=True, inline="always")
def _solve(kind, em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
           chatter_window, ws, rtol, atol, hmax, tab):
    n = em.n
    m = em.m
    nz = em.nz
    n2 = 2 * n
    mm = max(m, 1)
    ne_max = max(3 * m, 1)
    N = ci.om.size
    nx = n2 + 1 + 4 * ci.R
    span = t1 - t0
    mc = ws.mc
    cc = ws.cc
    reset_mode_cache(mc)
    CD.reset_closed_cache(cc)
    nev, einfo, Acc, Gi = mc.nev, mc.einfo, mc.Acc, mc.Gi  # read once (`_closed.advance`)
    closed = kind == CLOSED
    cw = CL.new_closed_work(nx, N, ne_max, ci.R)
    nw = NU.new_workspace(n2, NU.stages(tab), ne_max, tab, em.r)
    # ---- output ---------------------------------------------------------------------------
    nint = max(1, int(math.ceil(span / dt_out - 1e-9))) if record else 1
    # room for 256 events' two rows each before the first growth (a growth copies every row:
    # with 64, the seed's 69 events grew its 10 000 rows once, 2 % of its solve)
    cap = (nint + 1 if record else 2) + 512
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
    za = np.zeros(ne_max, np.int8)
    kz = np.zeros(ne_max, np.bool_)
    fire = np.zeros(ne_max, np.bool_)
    torn = np.zeros(mm, np.bool_)
    fb = np.zeros((5, mm))
    ib = np.zeros((4, mm), np.int64)
    Gw = np.zeros((mm, mm))
    Fw = np.zeros(mm)
    aw = np.zeros(mm)
    gw = np.zeros(mm)
    mode = np.zeros(mm, np.int8)
    mode_new = np.zeros(mm, np.int8)
    mode_prev = np.zeros(mm, np.int8)
    fired = np.zeros(mm, np.int64)

    # ---- start: every element decided from the state, those at rest jointly ---------------
    t = t0
    for j in range(m):
        fired[j] = FIRED_START
        mode[j] = STICK
    fill_z(t, y, n2, ki, z, em, mode)
    if select_modes(z, mode, fired, em, mode_new, fb, ib, Gw, Fw, aw) < 0:
        status = BOX_FAILED
    counters[C_SEL] += 1
    for j in range(m):
        mode[j] = mode_new[j]
    slot, found = find_slot(mode, m, mc)
    build_mode(mode, em, slot, mc)
    counters[C_BUILDS] += 1
    counters[C_MISSES] += 1
    if closed:
        CD.mode_closed(slot, em, ci, mc, cc, span)
    diag[0] = max(diag[0], project(z, slot, mode, em, Gi, gw))
    for i in range(n2):
        y[i] = z[i]
    # an element that starts slipping from rest starts its relative velocity at zero
    for e in range(nev[slot]):
        j = einfo[slot, e, 0]
        kz[e] = einfo[slot, e, 1] == EV_ZERO and at_rest(em, j, z)
    _put_row(ts, ys, ms, isev, 0, t, y, mode, n2, m, False)
    nrow = 1
    kg = 1  # the next output row
    n_events = 0
    chatter = 0
    t_last = -np.inf
    resume = False
    while status == SUCCESS:
        # ---- advance to the next event (or the end) ----------------------------------------
        ne = nev[slot]
        if closed:
            res = CL.advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode,
                             slot, ne, einfo, cc, cw, za, kz, fire, torn, ts, ys, ms, isev,
                             nrow, kg, counters, resume)
        else:
            res = NU.advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode,
                             slot, ne, mc, rtol, atol, hmax, tab, nw, z, za, kz, fire, torn, ts,
                             ys, ms, isev, nrow, kg, counters)
        st, t, nrow, kg, have_event = res
        resume = closed and st == CL.LEVEL2
        if resume:  # the mode's cached propagators, built here (advance allocates nothing)
            l2 = cc.l2of[slot]
            CD.mode_level2(slot, l2, nx, n2, N, dt_out, cc.J2[l2], cc.hc2[l2], ci.om, cc)
            counters[C_PROP] += 1
            continue
        if st != SUCCESS:
            status = st
            break
        if not have_event:
            break
        # ---- an event at t: which elements, then the joint decision --------------------------
        for j in range(m):
            fired[j] = FIRED_NONE
        for e in range(ne):
            if fire[e]:
                fired[einfo[slot, e, 0]] = fired_flag(einfo[slot, e, 1])
        for j in range(m):
            # torn loose (or reversed) by an input's velocity jump: decided from its velocity
            if torn[j]:
                fired[j] = FIRED_TORN
            torn[j] = False
        # room for the two event rows and every output row still to come
        need_rows = nrow + 4 + (nint + 1 - kg if record else 2)
        if need_rows >= ts.size:
            ts, ys, ms, isev = _grow(ts, ys, ms, isev, nrow, need_rows + ts.size // 2 + 8)
        if record:
            _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
            nrow += 1
        fill_z(t, y, n2, ki, z, em, mode)
        # a normal force that only touches zero is no lift-off, and one that only touches
        # zero from below no re-contact: judged by its slope in the mode before the event
        for j in range(m):
            if fired[j] == FIRED_LIFT or fired[j] == FIRED_CONTACT:
                dn, sc = normal_slope(em, Acc, slot, j, z)
                if (fired[j] == FIRED_LIFT and dn >= -TOUCH_ULPS * EPS * sc) or (
                        fired[j] == FIRED_CONTACT and dn <= TOUCH_ULPS * EPS * sc):
                    fired[j] = FIRED_NONE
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
            mode_prev[j] = mode[j]
            if mode_new[j] != mode[j]:
                nswitch += 1
        if n_events + nswitch > max_events:
            status = MAX_EVENTS
            break
        for j in range(m):
            if mode_new[j] != mode[j]:
                if n_events == ecap:
                    ecap *= 2
                    ev_t, ev_j, ev_k = _grow_events(ev_t, ev_j, ev_k, n_events, ecap)
                ev_t[n_events] = t
                ev_j[n_events] = j
                ev_k[n_events] = (EVENT_STICK if mode_new[j] == STICK else
                                  EVENT_LIFT if mode_new[j] == LIFTED else EVENT_SLIP)
                n_events += 1
                mode[j] = mode_new[j]
        if nswitch > 0:
            slot, found = find_slot(mode, m, mc)
            if found:
                counters[C_HITS] += 1
            else:
                counters[C_MISSES] += 1
                build_mode(mode, em, slot, mc)
                counters[C_BUILDS] += 1
                if closed:
                    CD.mode_closed(slot, em, ci, mc, cc, span)
            diag[0] = max(diag[0], project(z, slot, mode, em, Gi, gw))
            for i in range(n2):
                y[i] = z[i]
            if record:
                _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
                nrow += 1
        elif record:
            nrow -= 1  # nothing switched (a grazing contact): the row before is not an event row
        # the relative velocity of an element that just broke away or reversed starts at zero:
        # its root here is known (deflated, not found again) -- unless an input's velocity jump
        # drove it through rest (it then starts away from zero), or it touched down from
        # lift-off while moving (its velocity is then whatever it is: deflating it made a
        # false "comes to rest" root where the velocity came back to its touchdown value)
        for e in range(nev[slot]):
            j = einfo[slot, e, 0]
            kz[e] = (einfo[slot, e, 1] == EV_ZERO and mode[j] != mode_prev[j]
                     and (mode_prev[j] == STICK or fired[j] != FIRED_NONE)
                     and fired[j] != FIRED_TORN
                     and (mode_prev[j] != LIFTED or at_rest(em, j, z)))
        if t >= t1:
            break
    if not record and (nrow < 2 or ts[nrow - 1] != t):
        _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, False)
        nrow += 1
    return ExactRun(ts[:nrow], ys[:nrow], ms[:nrow, :m], isev[:nrow], ev_t[:n_events],
                    ev_j[:n_events], ev_k[:n_events], counters, diag, status, t)
