"""The one event loop of the exact treatment (compiled): advance, locate, select, commit.

``_events`` owns the events, the mode changes, the Zeno guard and the output; the
propagator -- closed form (`_closed`, harmonic and piecewise-polynomial inputs) or DOP853
(`_numerical`, the cross-check) -- is its one pluggable part: from ``(t, y, mode)`` it advances
until the first event function can reach zero (or the end), writing the output rows on the way,
and reports the state there and which functions fire. The loop then decides the new modes
jointly (`_modes.select_modes`), records the switches, projects the state onto the new stick
constraints and restarts the propagator. It allocates nothing (no reference counting); what
allocates -- the start, growing the output, building a mode -- is ``_solve``'s, which calls it
until it is done.

The propagator is chosen when the loop compiles, by the type of ``tab``: None in
`solve_closed`, DOP853's tableau in `solve_numerical` (`_advance` and the other overloads
below). Each entry point compiles only its own propagator and its per-mode data: the closed
form never compiles DOP853, nor DOP853 the closed form's mode data and cached propagators
(both allocate the closed form's small per-run work arrays), and the two compile in parallel
(`stickslip.precompile`).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..codes import (
    BOX_FAILED, CHATTERING, EVENT_LIFT, EVENT_SLIP, EVENT_STICK, MAX_EVENTS, SUCCESS,
)
from . import _closed as CL
from . import _closed_data as CD
from . import _numerical as NU
from ._linalg import fmax
from ._modes import (
    C_BUILDS, C_HITS, C_MISSES, C_PROP, C_SEL, EV_ZERO, FIRED_CONTACT, FIRED_LIFT, FIRED_NONE,
    FIRED_START, FIRED_TORN, LIFTED,
    N_COUNTERS, STICK, at_rest, build_mode, fill_z, fill_z_piece, find_slot, fired_flag,
    new_mode_cache, project, reset_mode_cache, select_modes,
)
from .contracts import ExactRun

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
    return _solve(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
                  chatter_window, ws, 0.0, np.zeros(2 * em.n), 0.0, None)


@njit(cache=True)
def solve_numerical(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells,
                    max_chatter, chatter_window, ws, rtol, atol, hmax, tab):
    return _solve(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
                  chatter_window, ws, rtol, atol, hmax, tab)


# ---- the propagator's parts, chosen by the type of ``tab`` when the loop compiles ---------

def _advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne, mc,
             cc, cw, nw, rtol, atol, hmax, tab, z, za, kz, fire, torn, ts, ys, ms, isev, nrow,
             kg, counters, resume):
    """Advance from ``(t, y, mode)`` to the first event (or the end), writing the rows on the
    way: in closed form (``tab`` None, `_closed.advance`) or by DOP853 (`_numerical.advance`).
    Returns ``(status, t, nrow, kg, have_event)``."""


# (not inlined: its call has more than 30 arguments, which Python passes as *args, and numba
# refuses to inline an overload called so; without reference counting, like its caller)
@overload(_advance, jit_options={"_nrt": False})
def _advance_for(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne,
                 mc, cc, cw, nw, rtol, atol, hmax, tab, z, za, kz, fire, torn, ts, ys, ms,
                 isev, nrow, kg, counters, resume):
    if isinstance(tab, types.NoneType):
        def closed(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne,
                   mc, cc, cw, nw, rtol, atol, hmax, tab, z, za, kz, fire, torn, ts, ys, ms,
                   isev, nrow, kg, counters, resume):
            return CL.advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode,
                              slot, ne, mc.einfo, cc, cw, za, kz, fire, torn, ts, ys, ms, isev,
                              nrow, kg, counters, resume)
        return closed

    def numerical(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne,
                  mc, cc, cw, nw, rtol, atol, hmax, tab, z, za, kz, fire, torn, ts, ys, ms,
                  isev, nrow, kg, counters, resume):
        return NU.advance(em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode,
                          slot, ne, mc, rtol, atol, hmax, tab, nw, z, za, kz, fire, torn, ts,
                          ys, ms, isev, nrow, kg, counters)
    return numerical


def _mode_data(tab, slot, em, ci, mc, cc, span):
    """A new mode's closed-form data (`_closed_data.mode_closed`; none for DOP853)."""


@overload(_mode_data, inline="always")
def _mode_data_for(tab, slot, em, ci, mc, cc, span):
    if isinstance(tab, types.NoneType):
        return lambda tab, slot, em, ci, mc, cc, span: CD.mode_closed(slot, em, ci, mc, cc, span)
    return lambda tab, slot, em, ci, mc, cc, span: None


def _mode_propagators(tab, slot, nx, n2, N, dt_out, om, cc):
    """A mode's cached row propagators (`_closed_data.mode_level2`; none for DOP853)."""


@overload(_mode_propagators, inline="always")
def _mode_propagators_for(tab, slot, nx, n2, N, dt_out, om, cc):
    if isinstance(tab, types.NoneType):
        def closed(tab, slot, nx, n2, N, dt_out, om, cc):
            l2 = cc.l2of[slot]
            CD.mode_level2(slot, l2, nx, n2, N, dt_out, cc.J2[l2], cc.hc2[l2], om, cc)
        return closed
    return lambda tab, slot, nx, n2, N, dt_out, om, cc: None


def _numerical_work(n2, ne, tab, r):
    """DOP853's workspace (`_numerical.new_workspace`; None for the closed form)."""


@overload(_numerical_work, inline="always")
def _numerical_work_for(n2, ne, tab, r):
    if isinstance(tab, types.NoneType):
        return lambda n2, ne, tab, r: None
    return lambda n2, ne, tab, r: NU.new_workspace(n2, NU.stages(tab), ne, tab, r)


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


# what `_events` returns for: the end (or a failure), or work that allocates, done by its caller
DONE, GROW_ROWS, GROW_EVENTS, BUILD, LEVEL2 = 0, 1, 2, 3, 4
# the loop's scalars in ``si``; ``sf`` holds t and the last selection's instant
I_STATUS, I_SLOT, I_NROW, I_KG, I_NEV, I_CHATTER, I_RESUME, I_PENDING = 0, 1, 2, 3, 4, 5, 6, 7


@njit(cache=True, inline="always")
def _committed(em, mc, slot, mode, mode_prev, fired, z, y, Gi, gw, diag, ts, ys, ms, isev, nrow,
               n2, m, t, record, kz, tz):
    """After a switch, in the new mode's slot: the state projected onto its stick constraints,
    the event's second row, the restart's known roots. Returns the row count."""
    diag[0] = fmax(diag[0], project(z, slot, mode, em, Gi, gw))
    for i in range(n2):
        y[i] = z[i]
    if record:
        _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
        nrow += 1
    _known_roots(em, mc, slot, mode, mode_prev, fired, z, kz, t, tz)
    return nrow


@njit(cache=True, inline="always")
def _known_roots(em, mc, slot, mode, mode_prev, fired, z, kz, t, tz):
    """The relative velocity of an element that just broke away or reversed starts at zero:
    its root here is known (deflated, not found again) -- unless an input's velocity jump drove
    it through rest (it then starts away from zero), or it touched down from lift-off while
    moving (its velocity is then whatever it is: deflating it made a false "comes to rest" root
    where the velocity came back to its touchdown value). It stays known through further
    selections at the same instant while the element slips on (``tz[j]``: the instant its
    root is known at, NaN if none): mirror twins at their limits a rounding apart break away
    one selection after the other, and the first one's velocity, no longer deflated at the
    second, read a rounding-level deceleration as "comes to rest" -- the twins then
    alternated between stick and slip until the Zeno guard stopped the run."""
    einfo = mc.einfo
    for j in range(mode.size):
        if not (tz[j] == t and mode[j] == mode_prev[j] and mode[j] != STICK
                and mode[j] != LIFTED):
            tz[j] = np.nan
    for e in range(mc.nev[slot]):
        j = einfo[slot, e, 0]
        if einfo[slot, e, 1] != EV_ZERO:
            kz[e] = False
            continue
        kz[e] = (tz[j] == t) or (mode[j] != mode_prev[j]
                                 and (mode_prev[j] == STICK or fired[j] != FIRED_NONE)
                                 and fired[j] != FIRED_TORN
                                 and (mode_prev[j] != LIFTED or at_rest(em, j, z)))
        if kz[e]:
            tz[j] = t


@njit(cache=True, _nrt=False)
def _events(em, ki, ci, t0, t1, dt_out, record, max_events, max_cells, max_chatter,
            chatter_window, mc, cc, cw, nw, rtol, atol, hmax, tab, nint, ts, ys, ms,
            isev, ev_t, ev_j, ev_k, counters, diag, z, y, za, kz, tz, fire, torn, fb, ib, Gw,
            Fw, aw, gw, mode, mode_new, mode_prev, fired, si, sf):
    """The event loop: advance to the next event, decide the modes there jointly, commit,
    restart -- until the end or a failure (`DONE`), or until it needs work that allocates: its
    arrays grown (`GROW_ROWS`, `GROW_EVENTS`), a new mode's slot built (`BUILD`, the switch
    then committed when it is called again), a mode's cached propagators built (`LEVEL2`). The
    caller does that and calls again. It is compiled without reference counting (so are its
    callees: numba compiles them with its flags): with it, each pass's reads of the models'
    arrays out of their tuples cost two atomic operations each (11 % of the seed's solve)."""
    m = em.m
    n2 = 2 * em.n
    closed = tab is None
    nev, einfo, Acc, Gi = mc.nev, mc.einfo, mc.Acc, mc.Gi
    status = si[I_STATUS]
    slot = si[I_SLOT]
    nrow = si[I_NROW]
    kg = si[I_KG]
    n_events = si[I_NEV]
    chatter = si[I_CHATTER]
    resume = si[I_RESUME] != 0
    t = sf[0]
    t_last = sf[1]
    grow = DONE
    over = False
    if si[I_PENDING] != 0:  # a switch into a slot the caller has just built
        si[I_PENDING] = 0
        nrow = _committed(em, mc, slot, mode, mode_prev, fired, z, y, Gi, gw, diag, ts, ys, ms,
                          isev, nrow, n2, m, t, record, kz, tz)
        over = t >= t1
    while status == SUCCESS and not over:
        # room for every row this pass may write (the grid rows still to come and the event's
        # two) and for its switches: else back to the caller, which grows the arrays
        if nrow + 4 + (nint + 1 - kg if record else 2) >= ts.size:
            grow = GROW_ROWS
            break
        if n_events + m > ev_t.size:
            grow = GROW_EVENTS
            break
        # ---- advance to the next event (or the end) ----------------------------------------
        ne = nev[slot]
        st, t, nrow, kg, have_event = _advance(
            em, ki, ci, t0, t1, dt_out, record, nint, max_cells, t, y, mode, slot, ne, mc, cc,
            cw, nw, rtol, atol, hmax, tab, z, za, kz, fire, torn, ts, ys, ms, isev, nrow, kg,
            counters, resume)
        resume = closed and st == CL.LEVEL2
        if resume:  # the mode's cached propagators: built by the caller, then resumed
            grow = LEVEL2
            break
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
        if record:
            _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, True)
            nrow += 1
        # the closed propagator's event computed the harmonics at t
        fill_z_piece(t, t, y, n2, ki, z, em, mode, closed and cw.tsb[0] == t, cw.sb)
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
        if t - t_last <= chatter_window * fmax(1.0, abs(t)):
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
                ev_t[n_events] = t
                ev_j[n_events] = j
                ev_k[n_events] = (EVENT_STICK if mode_new[j] == STICK else
                                  EVENT_LIFT if mode_new[j] == LIFTED else EVENT_SLIP)
                n_events += 1
                mode[j] = mode_new[j]
        if nswitch > 0:
            slot, found = find_slot(mode, m, mc)
            if not found:
                counters[C_MISSES] += 1
                si[I_PENDING] = 1
                grow = BUILD
                break
            counters[C_HITS] += 1
            nrow = _committed(em, mc, slot, mode, mode_prev, fired, z, y, Gi, gw, diag, ts, ys,
                              ms, isev, nrow, n2, m, t, record, kz, tz)
        else:
            if record:
                nrow -= 1  # nothing switched (a grazing contact): the row before is no event row
            _known_roots(em, mc, slot, mode, mode_prev, fired, z, kz, t, tz)
        if t >= t1:
            break
    si[I_STATUS] = status
    si[I_SLOT] = slot
    si[I_NROW] = nrow
    si[I_KG] = kg
    si[I_NEV] = n_events
    si[I_CHATTER] = chatter
    si[I_RESUME] = 1 if resume else 0
    sf[0] = t
    sf[1] = t_last
    return grow


@njit(cache=True, inline="always")
def _solve(em, ki, ci, t0, t1, y0, dt_out, record, max_events, max_cells, max_chatter,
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
    nev, einfo, Gi = mc.nev, mc.einfo, mc.Gi
    cw = CL.new_closed_work(nx, N, ne_max, ci.R)
    if record:
        CL.row_turns(cw, ci.om, dt_out)
    nw = _numerical_work(n2, ne_max, tab, em.r)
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
    tz = np.full(mm, np.nan)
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
    _mode_data(tab, slot, em, ci, mc, cc, span)
    diag[0] = fmax(diag[0], project(z, slot, mode, em, Gi, gw))
    for i in range(n2):
        y[i] = z[i]
    # an element that starts slipping from rest starts its relative velocity at zero
    for e in range(nev[slot]):
        j = einfo[slot, e, 0]
        kz[e] = einfo[slot, e, 1] == EV_ZERO and at_rest(em, j, z)
        if kz[e]:
            tz[j] = t
    _put_row(ts, ys, ms, isev, 0, t, y, mode, n2, m, False)
    # the loop's scalars, carried across its calls (it returns to have its arrays grown)
    si = np.array([status, slot, 1, 1, 0, 0, 0, 0], np.int64)  # nrow 1, next grid row 1
    sf = np.array([t, -np.inf])
    while True:
        grow = _events(em, ki, ci, t0, t1, dt_out, record, max_events, max_cells, max_chatter,
                       chatter_window, mc, cc, cw, nw, rtol, atol, hmax, tab, nint,
                       ts, ys, ms, isev, ev_t, ev_j, ev_k, counters, diag, z, y, za, kz, tz,
                       fire, torn, fb, ib, Gw, Fw, aw, gw, mode, mode_new, mode_prev, fired,
                       si, sf)
        if grow == GROW_ROWS:
            nrow = si[I_NROW]
            need = nrow + 4 + (nint + 1 - si[I_KG] if record else 2)
            ts, ys, ms, isev = _grow(ts, ys, ms, isev, nrow, need + ts.size // 2 + 8)
        elif grow == GROW_EVENTS:
            ev_t, ev_j, ev_k = _grow_events(ev_t, ev_j, ev_k, si[I_NEV],
                                            max(2 * ev_t.size, si[I_NEV] + 2 * mm))
        elif grow == BUILD:
            slot = si[I_SLOT]
            build_mode(mode, em, slot, mc)
            counters[C_BUILDS] += 1
            _mode_data(tab, slot, em, ci, mc, cc, span)
        elif grow == LEVEL2:
            _mode_propagators(tab, si[I_SLOT], nx, n2, N, dt_out, ci.om, cc)
            counters[C_PROP] += 1
        else:
            break
    status = si[I_STATUS]
    nrow = si[I_NROW]
    n_events = si[I_NEV]
    t = sf[0]
    if not record and (nrow < 2 or ts[nrow - 1] != t):
        _put_row(ts, ys, ms, isev, nrow, t, y, mode, n2, m, False)
        nrow += 1
    return ExactRun(ts[:nrow], ys[:nrow], ms[:nrow, :m], isev[:nrow], ev_t[:n_events],
                    ev_j[:n_events], ev_k[:n_events], counters, diag, status, t)
