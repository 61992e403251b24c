"""Friction modes of the exact treatment: their rows, their selection, their cache (compiled).

Every element is in one mode: stuck (0: ``vrel == 0``, its force from the stick condition),
slipping (+1/-1: force ``+-Lk . z``) or lifted (2: normal force gone, no friction; only for
load-dependent elements). In a mode every quantity is a row over ``z = [q, v, u, u', u'', 1]``
(`ExactModel`), and so is every event function, which must stay > 0:

    slipping j   ``s_j g_j``     -> 0: it comes to rest                      (`EV_ZERO`)
                 ``N_j``         -> 0: it loses contact (load-dependent)     (`EV_LIFT`)
    stuck j      ``Ls_j - F_j``  -> 0: its stick force reaches +limit        (`EV_UP`)
                 ``Ls_j + F_j``  -> 0: ... reaches -limit                    (`EV_DOWN`)
                 ``N_j``         -> 0: it loses contact (load-dependent)     (`EV_LIFT`)
    lifted j     ``-N_j``        -> 0: it regains contact                    (`EV_CONTACT`)

`select_modes` decides the modes at an event, jointly (``docs/exact.md``, "Mode selection");
`build_mode` fills a cache slot with a mode's rows; `find_slot` looks a mode up (hashed, with
the full mode vector compared, least recently used slot evicted).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from ._box import box_solve
from ._inputs import input_eval_piece, input_poly
from ._laws import learned_magnitude, relative_displacement, stribeck_drop
from ._linalg import dot, fmax, fmin, solve_multi, weighted_pinv
from ._trig import harmonics_into

STICK = 0
LIFTED = 2

EV_ZERO = 0
EV_UP = 1
EV_DOWN = -1
EV_LIFT = 2
EV_CONTACT = 3

FIRED_NONE = 0
FIRED_ZERO = 1
FIRED_UP = 2
FIRED_DOWN = 3
FIRED_LIFT = 4
FIRED_CONTACT = 5
FIRED_TORN = 6  # a stuck element whose relative velocity an input's velocity jump tore loose
FIRED_START = 7  # the initial selection: every element decided from the state alone

#: indices of the kernels' counters (``contracts.EXACT_COUNTERS`` names them)
C_CELLS, C_REJ, C_NFEV, C_BUILDS, C_HITS, C_MISSES, C_PROP, C_TAYLOR, C_ROOTS, C_SEL = range(10)
N_COUNTERS = 10

EPS = 2.220446049250313e-16
TOL_ULPS = 64.0  # a quantity within this many roundings of its components' scale is zero


@njit(cache=True, inline="always")
def rowdot(R, k, z):
    s = 0.0
    for i in range(z.size):
        s += R[k, i] * z[i]
    return s


@njit(cache=True, inline="always")
def rowscale(R, k, z):
    """``sum_i |R[k, i] z_i|``: the size of the terms of ``R[k] . z`` (its rounding scale)."""
    s = 0.0
    for i in range(z.size):
        s += abs(R[k, i] * z[i])
    return s


#: the per-run cache of modes: hashed keys, full mode vectors, LRU stamps (-1: empty), the
#: counters ``clock = [lookups, slots filled, tombstones]``, the open-addressing hash table
#: ``index`` (slot, -1 empty, -2 deleted), then each slot's rows over z (see `build_mode`)
ModeCache = namedtuple("ModeCache", ["keys", "modes", "used", "clock", "index", "F", "Acc",
                                     "Ev", "einfo", "nev", "Gi"])


@njit(cache=True)
def new_mode_cache(n, m, nz, slots):
    mm = max(m, 1)
    ne = max(3 * m, 1)
    T = 1
    while T < 2 * slots:
        T *= 2
    # the rows uninitialized: `build_mode` writes every entry it reads
    return ModeCache(np.zeros(slots, np.int64), np.zeros((slots, mm), np.int8),
                     np.full(slots, -1, np.int64), np.zeros(3, np.int64),
                     np.full(T, -1, np.int64),
                     np.empty((slots, mm, nz)), np.empty((slots, n, nz)),
                     np.empty((slots, ne, nz)), np.empty((slots, ne, 2), np.int64),
                     np.zeros(slots, np.int64), np.empty((slots, mm, mm)))


@njit(cache=True)
def reset_mode_cache(mc):
    """Empty a mode cache for a new run, in place: `new_mode_cache`'s table, counters and LRU
    stamps (the rows are written before they are read)."""
    mc.used[:] = -1
    mc.clock[:] = 0
    mc.index[:] = -1


@njit(cache=True, inline="always")
def fill_z_row(ts, ys, row, n2, om, Om, knots, coef, delays, z, s):
    """`fill_z` at row ``row`` of a run's rows, without the slip columns, the input's arrays
    passed in: a loop over rows reads them out of their tuple once (each read is an atomic
    reference count: inside the loop they were three quarters of the time). ``s``: room for
    the harmonics (`fill_input`)."""
    for i in range(n2):
        z[i] = ys[row, i]
    fill_input(ts[row], om, Om, knots, coef, delays, z, n2, False, s)


@njit(cache=True, inline="always")
def fill_input(t, om, Om, knots, coef, delays, z, n2, given, s):
    """The input part of `fill_z` (z's state part already set), the input's arrays passed in
    (`fill_z_row`), for the rows and works outside the solve: the harmonics at t in ``s``
    where `given`, else computed there by `_trig.harmonics_into` (one vectorized loop: the
    scalar sine and cosine of each harmonic in turn were four fifths of a 100-harmonic run's
    rows), each channel's u, u', u'' as a row of ``Om`` times s (`_linalg.dot`'s partial
    sums: 200 harmonics on four channels were 9 600 additions through memory per row)."""
    if not given:
        harmonics_into(om, t, s)
    nsw = 2 * om.size
    for i in range(Om.shape[0]):
        z[n2 + i] = dot(Om[i], s, nsw, 0, False, False)
    input_poly(knots, coef, delays, t, t, z, n2)
    z[z.size - 1] = 1.0


@njit(cache=True, inline="always")
def fill_z_piece(t, tp, y, n2, ki, z, em, mode, given, s):
    """``z = [y, u, u', u'', (E), 1]`` at time t in ``mode`` (E: `slip_columns`), the input's
    pieces those in force at ``tp`` and its harmonics read from s where `given`
    (`_inputs.input_eval_piece`)."""
    for i in range(n2):
        z[i] = y[i]
    input_eval_piece(ki.om, ki.Om, ki.knots, ki.coef, ki.delays, t, tp, given, s, z, n2)
    z[z.size - 1] = 1.0
    if em.vd != 0:
        slip_columns(em, z, mode)


@njit(cache=True, _nrt=False)
def fill_z(t, y, n2, ki, z, em, mode):
    """`fill_z_piece` at t, the harmonics computed."""
    fill_z_piece(t, t, y, n2, ki, z, em, mode, False, ki.om)


@njit(cache=True, _nrt=False)
def slip_excess(sl, j, v, N, s, xr):
    """Element j's slip-force excess over its Coulomb level ``mu_k N`` at relative velocity v
    and normal force N (1 for a constant element), slipping in direction s (+-1): Stribeck's
    ``(mu_s - mu_k) exp(-|v / vs|^delta) N + viscous |v|``, or a learned law's magnitude (which
    may differ between directions), capped at the static limit ``mu_s``, less ``mu_k``, times
    N. The cap: a slip force above the breakaway force would push an element that just broke
    away at its limit straight back (no mode is consistent there); a law fitted to noisy loops
    may exceed the limit by its noise as v -> 0. ``xr``: the relative displacement, for a
    learned law that reads it (`_slip_xr`). ``sl``: the kernels' slip-law table
    (`System._slip_table`, ``em.sl``) with rows mu_s and mu_k (N for a constant element)
    below."""
    nr = sl.shape[0]
    fs = sl[nr - 2, j]
    fk = sl[nr - 1, j]
    av = abs(v)
    if sl[3, j] > 0.0:
        return (fmin(learned_magnitude(sl, j, av, s, xr), fs) - fk) * fmax(N, 0.0)
    return sl[2, j] * av + stribeck_drop(sl, j, av, fs, fk) * fmax(N, 0.0)


@njit(cache=True, inline="always")
def slip_columns(em, z, mode):
    """With nonlinear slip laws (Stribeck, viscous, learned: ``em.vd``): each element's
    slip-force excess over its Coulomb level, `slip_excess`, into its column of z (``Lk``
    adds it to the kinetic force, so a slipping element's force is ``s_j (mu_k N_j + E_j)``;
    a Stribeck element's is ``mu_s N_j`` at rest). The direction s_j is the mode's for a
    slipping element (at rest when it breaks away), else its velocity's sign. Called only with
    ``em.vd``."""
    m = em.m
    nz = z.size
    e0 = nz - 1 - m
    Gz, Nz, sl, n, r = em.Gz, em.Nz, em.sl, em.n, em.r  # read once (`_closed.advance`)
    for j in range(m):
        v, N = _velocity_normal(Gz, Nz, j, z, e0)
        s = mode[j] if (mode[j] == 1 or mode[j] == -1) else (1.0 if v >= 0.0 else -1.0)
        z[e0 + j] = slip_excess(sl, j, v, N, s, _slip_xr(sl, Gz, n, r, j, z))


@njit(cache=True, inline="always")
def _velocity_normal(Gz, Nz, j, z, e0):
    v = 0.0
    N = Nz[j, z.size - 1]
    for k in range(e0):
        v += Gz[j, k] * z[k]
        N += Nz[j, k] * z[k]
    return v, N


@njit(cache=True, inline="always")
def _slip_xr(sl, Gz, n, r, j, z):
    """Element j's relative displacement if its learned law reads it, else 0."""
    if sl[7, j] > 0.0:
        return relative_displacement(Gz, j, n, r, z)
    return 0.0


@njit(cache=True, _nrt=False)
def kinetic_force(em, j, z, s):
    """With nonlinear slip laws (``em.vd``): element j's slip-force magnitude at z when it slips
    in direction s -- the ``Lk`` row with its E column taken for that direction (a learned
    law's may differ between directions)."""
    e0 = z.size - 1 - em.m
    Gz, sl = em.Gz, em.sl
    v, N = _velocity_normal(Gz, em.Nz, j, z, e0)
    xr = _slip_xr(sl, Gz, em.n, em.r, j, z)
    return fmax(rowdot(em.Lk, j, z) + (slip_excess(sl, j, v, N, s, xr) - z[e0 + j]), 0.0)


@njit(cache=True, inline="always")
def gridtime(k, nint, t0, t1, dt):
    """Output row k: ``t0 + k dt``, the last one ``t1`` itself."""
    return t1 if k >= nint else t0 + k * dt


@njit(cache=True)
def mode_hash(mode, m):
    h = np.int64(1469598103934665603)  # FNV-1a over the mode values
    for j in range(m):
        h = (h ^ np.int64(mode[j] + 3)) * np.int64(1099511628211)
    return h


@njit(cache=True)
def _insert(index, h, s):
    T = index.size
    i = h & (T - 1)
    while index[i] >= 0:
        i = (i + 1) & (T - 1)
    index[i] = s


@njit(cache=True, _nrt=False)
def find_slot(mode, m, mc):
    """``(slot, found)``: the slot holding ``mode``, or the one to (re)build it in -- a free
    slot, else the least recently used. A hash table with linear probing finds a mode in O(1)
    whatever the number of slots; ``used`` holds LRU stamps (``clock[0]`` counts lookups)."""
    keys, modes, used, clock, index = mc.keys, mc.modes, mc.used, mc.clock, mc.index
    T = index.size
    h = mode_hash(mode, m)
    clock[0] += 1
    i = h & (T - 1)
    while index[i] != -1:
        s = index[i]
        if s >= 0 and keys[s] == h:
            same = True
            for j in range(m):
                if modes[s, j] != mode[j]:
                    same = False
                    break
            if same:
                used[s] = clock[0]
                return s, True
        i = (i + 1) & (T - 1)
    # a miss: a free slot, or evict the least recently used one
    if clock[1] < keys.size:
        s = clock[1]
        clock[1] += 1
    else:
        s = 0
        for q in range(keys.size):
            if used[q] < used[s]:
                s = q
        i = keys[s] & (T - 1)
        while index[i] != s:
            i = (i + 1) & (T - 1)
        index[i] = -2
        clock[2] += 1
        if clock[2] > keys.size // 2:  # too many tombstones: rebuild the table
            for q in range(T):
                index[q] = -1
            for q in range(keys.size):
                if q != s:
                    _insert(index, keys[q], q)
            clock[2] = 0
    keys[s] = h
    for j in range(m):
        modes[s, j] = mode[j]
    used[s] = clock[0]
    _insert(index, h, s)
    return s, False


@njit(cache=True)
def build_mode(mode, em, slot, mc):
    """Fill slot ``slot`` with mode ``mode``'s rows over z.

    ``F[slot]`` (m, nz): each element's friction force -- ``s_j Lk_j`` slipping, 0 lifted, and
    for the stuck set S the forces ``F_S = G_SS^-1 (C0_S - G_SN F_N)`` that keep ``g_S' = 0``
    (the weighted pseudo-inverse where stuck elements lock the same motion twice, see
    `weighted_pinv`); ``Acc[slot]`` (n, nz): accelerations ``A0 - Wm F``; ``Ev[slot]``,
    ``einfo[slot]`` (element, type), ``nev[slot]``: the event functions; ``Gi[slot]``: the
    (pseudo-)inverse of ``G_SS`` embedded in (m, m), for the projection onto ``g_S = 0``.
    """
    F, Acc, Ev, einfo, nev, Gi = mc.F, mc.Acc, mc.Ev, mc.einfo, mc.nev, mc.Gi
    # the model's arrays read out of their tuple once: inside the loops each read is an atomic
    # reference-count increment and decrement
    Lk, C0, G, A0, Wm, Nz, Gz, Ls, load = (em.Lk, em.C0, em.G, em.A0, em.Wm, em.Nz, em.Gz,
                                          em.Ls, em.load)
    n = em.n
    m = em.m
    nz = em.nz
    S = np.empty(max(m, 1), np.int64)
    ns = 0
    for j in range(m):
        for k in range(nz):
            F[slot, j, k] = 0.0
        if mode[j] == STICK:
            S[ns] = j
            ns += 1
        elif mode[j] != LIFTED:
            for k in range(nz):
                F[slot, j, k] = mode[j] * Lk[j, k]
    for a in range(m):
        for b in range(m):
            Gi[slot, a, b] = 0.0
    if ns > 0:
        rhs = np.empty((ns, nz + ns))
        for a in range(ns):
            ja = S[a]
            for k in range(nz):
                s = C0[ja, k]
                for jb in range(m):
                    if mode[jb] != STICK:
                        s -= G[ja, jb] * F[slot, jb, k]
                rhs[a, k] = s
            for b in range(ns):
                rhs[a, nz + b] = 1.0 if a == b else 0.0
        Gss = np.empty((ns, ns))
        for a in range(ns):
            for b in range(ns):
                Gss[a, b] = G[S[a], S[b]]
        work = rhs.copy()
        if solve_multi(Gss, work, ns, nz + ns) > 1e-10:
            for a in range(ns):
                for k in range(nz):
                    F[slot, S[a], k] = work[a, k]
                for b in range(ns):
                    Gi[slot, S[a], S[b]] = work[a, nz + b]
        else:  # dependent stuck elements: the weighted minimum-norm forces
            P, rank = weighted_pinv(em.G, S, ns, em.wgt)
            for a in range(ns):
                for k in range(nz):
                    s = 0.0
                    for b in range(ns):
                        s += P[a, b] * rhs[b, k]
                    F[slot, S[a], k] = s
                for b in range(ns):
                    Gi[slot, S[a], S[b]] = P[a, b]
    for i in range(n):
        for k in range(nz):
            s = A0[i, k]
            for j in range(m):
                s -= Wm[i, j] * F[slot, j, k]
            Acc[slot, i, k] = s
    ne = 0
    for j in range(m):
        if mode[j] != STICK and mode[j] != LIFTED and ns > 0:
            # an element the stuck ones lock (its relative motion is theirs: the Schur
            # complement G_jj - G_jS G_SS^-1 G_Sj vanishes) slips at zero velocity -- a
            # redundant lock's element holding its limit force; no event of its own
            sc = G[j, j]
            for a in range(ns):
                for b in range(ns):
                    sc -= G[j, S[a]] * Gi[slot, S[a], S[b]] * G[S[b], j]
            if sc <= 1e-9 * G[j, j]:
                continue
        if mode[j] == LIFTED:
            for k in range(nz):
                Ev[slot, ne, k] = -Nz[j, k]
            einfo[slot, ne, 0] = j
            einfo[slot, ne, 1] = EV_CONTACT
            ne += 1
            continue
        if mode[j] != STICK:
            for k in range(nz):
                Ev[slot, ne, k] = mode[j] * Gz[j, k]
            einfo[slot, ne, 0] = j
            einfo[slot, ne, 1] = EV_ZERO
            ne += 1
        else:
            for sg in (1, -1):
                for k in range(nz):
                    Ev[slot, ne, k] = Ls[j, k] - sg * F[slot, j, k]
                einfo[slot, ne, 0] = j
                einfo[slot, ne, 1] = sg  # EV_UP = 1, EV_DOWN = -1
                ne += 1
        if load[j] != 0:
            for k in range(nz):
                Ev[slot, ne, k] = Nz[j, k]
            einfo[slot, ne, 0] = j
            einfo[slot, ne, 1] = EV_LIFT
            ne += 1
    nev[slot] = ne


@njit(cache=True, _nrt=False)
def at_rest(em, j, z):
    """Whether element j's relative velocity is zero within rounding at z."""
    return abs(rowdot(em.Gz, j, z)) <= TOL_ULPS * EPS * rowscale(em.Gz, j, z)


@njit(cache=True, _nrt=False)
def select_modes(z, mode_old, fired, em, mode_new, fb, ib, Gw, Fw, aw):
    """The modes after an event (or at the start), decided jointly.

    * A lifted element stays lifted unless it regains contact; one that loses contact lifts.
      One whose contact event fired regains it even if its normal force there is a few
      hundred roundings below zero (the event instant's own rounding times a steep rise):
      judged lifted again, its contact would fire again at once, without end.
    * An element whose stick force reached a limit (fired up/down) slips that way (at that
      instant stick and slip are both consistent; the force is growing past the limit).
    * A slipping element that did not come to rest keeps slipping; a stuck one that did not
      fire stays at rest (its relative velocity is zero up to the propagator's drift). At the
      start (``FIRED_START``), or where an input's velocity jump tore a stuck element loose
      (``FIRED_TORN``), an element with a relative velocity beyond rounding slips in its
      direction.
    * The others are at rest: the box problem over them -- the slipping ones exerting their
      *kinetic* forces, the resting ones bounded by their *static* limits -- gives their stick
      forces. If some sit at their limit with the relative acceleration pointing out, the one
      accelerating fastest breaks away (it would leave a Karnopp band first), slips with its
      kinetic force, and the rest is decided again -- until none breaks away. So a neighbour
      held at its limit only by an element's static force stays stuck when that element slips
      at its lower kinetic force: Karnopp (eta -> 0) converges to this rule.

    Writes ``mode_new``; returns the number of box solves, or -1 if one failed.
    """
    m = em.m
    Gz, Nz, load, C0, G, Ls, Lk = em.Gz, em.Nz, em.load, em.C0, em.G, em.Ls, em.Lk
    vd = em.vd
    for j in range(m):
        g = rowdot(Gz, j, z)
        nrm = rowdot(Nz, j, z)
        if load[j] != 0 and (fired[j] == FIRED_LIFT or (fired[j] != FIRED_CONTACT and (
                mode_old[j] == LIFTED or nrm < -TOL_ULPS * EPS * rowscale(Nz, j, z)))):
            mode_new[j] = LIFTED
        elif fired[j] == FIRED_UP:
            mode_new[j] = 1
        elif fired[j] == FIRED_DOWN:
            mode_new[j] = -1
        elif fired[j] == FIRED_START or fired[j] == FIRED_TORN or mode_old[j] == LIFTED:
            at_rest_j = abs(g) <= TOL_ULPS * EPS * rowscale(Gz, j, z)  # (`at_rest`)
            mode_new[j] = STICK if at_rest_j else (1 if g > 0.0 else -1)
        elif fired[j] == FIRED_NONE and mode_old[j] != STICK:
            mode_new[j] = mode_old[j]
        else:
            mode_new[j] = STICK
    nsolve = 0
    for _ in range(m + 1):
        ns = 0
        for j in range(m):
            if mode_new[j] == STICK or mode_new[j] == LIFTED:
                Fw[j] = 0.0
            else:
                Fw[j] = mode_new[j] * (kinetic_force(em, j, z, mode_new[j]) if vd != 0
                                       else fmax(rowdot(Lk, j, z), 0.0))
        cmax = 0.0
        for j in range(m):
            if mode_new[j] == STICK:
                c = rowdot(C0, j, z)
                cmax = fmax(cmax, rowscale(C0, j, z))
                for i in range(m):
                    c -= G[j, i] * Fw[i]
                    cmax = fmax(cmax, abs(G[j, i] * Fw[i]))
                ib[0, ns] = j
                fb[0, ns] = c
                fb[1, ns] = fmax(rowdot(Ls, j, z), 0.0)
                ns += 1
        if ns == 0:
            break
        it = box_solve(G, ns, fb, ib, Gw)
        nsolve += 1
        if it < 0:
            return -1
        # the relative accelerations of the resting elements with these forces
        best = -1
        amax = 0.0
        atol = TOL_ULPS * EPS * (cmax + 1e-300)
        for a in range(ns):
            j = ib[0, a]
            acc = fb[0, a]
            for b in range(ns):
                acc -= G[j, ib[0, b]] * fb[2, b]
            aw[a] = acc
            f = fb[2, a]
            lim = fb[1, a]
            if lim <= 0.0 or abs(f) >= lim * (1.0 - 1e-14):
                out = acc if f >= 0.0 else -acc
                if lim <= 0.0:
                    out = abs(acc)
                if out > atol and out > amax:
                    amax = out
                    best = a
        if best < 0:
            break
        j = ib[0, best]
        if fb[1, best] <= 0.0:
            mode_new[j] = 1 if aw[best] > 0.0 else -1
        else:
            mode_new[j] = 1 if fb[2, best] > 0.0 else -1
    return nsolve


@njit(cache=True, _nrt=False)
def project(z, slot, mode, em, Gi, gw):
    """Put the state exactly on the stick manifold: ``v -= M^-1 Wf_S G_SS^-1 g_S`` (the
    smallest change in the kinetic metric; g_S is at rounding level after a located event).
    Writes ``z[n:2n]``; returns the largest velocity change."""
    n = em.n
    m = em.m
    any_stuck = False
    for j in range(m):
        gw[j] = 0.0
        if mode[j] == STICK:
            any_stuck = True
            gw[j] = rowdot(em.Gz, j, z)
    if not any_stuck:
        return 0.0
    big = 0.0
    for i in range(n):
        dv = 0.0
        for j in range(m):
            if mode[j] == STICK:
                lam = 0.0
                for k in range(m):
                    lam += Gi[slot, j, k] * gw[k]
                dv += em.Wm[i, j] * lam
        z[n + i] -= dv
        big = fmax(big, abs(dv))
    return big


@njit(cache=True, _nrt=False)
def fired_flag(etype):
    """The per-element flag for an event function of type ``etype`` that fired."""
    if etype == EV_ZERO:
        return FIRED_ZERO
    if etype == EV_UP:
        return FIRED_UP
    if etype == EV_DOWN:
        return FIRED_DOWN
    if etype == EV_LIFT:
        return FIRED_LIFT
    return FIRED_CONTACT
