"""Compiled kernels of the exact (event-driven, set-valued Coulomb) treatment -- DESIGN.md §2.3.

Nothing here calls back into Python; every loop below runs compiled (numba, ``cache=True``).

State space
-----------
Both propagations work on one *extended state* ``x`` (length ``nx``) in which every quantity of
a fixed friction mode is **linear**, with a constant 1 as the last component (it carries the
constant slip forces and the limits ``fs``)::

    expm      x = [q, v, sin(w_1 t), cos(w_1 t), ..., sin(w_H t), cos(w_H t), 1]   (2n + 2H + 1)
    numerical x = [q, v, u(t), u'(t), u''(t), 1]                                   (2n + 3r + 1)

``X`` (rows over ``x``) is ``System.kernel_arrays()``'s ``L`` composed with the map ``x -> z =
[q, v, u, u', u'']``, so it has ``L``'s row layout (friction-free accelerations, relative
velocities ``g``, friction-free relative accelerations ``c0``, track velocities, ...). For
harmonic inputs the extended state obeys ``x' = At x`` with a constant ``At`` in each mode (the
track is the output of a linear oscillator), so ``x(t + tau) = expm(At tau) x(t)`` exactly.

Modes and events
----------------
Element j is stuck (mode 0: ``g_j == 0``, its force from the stick condition ``g_j' = 0``) or
slips (mode +1/-1: force ``+-f_kinetic_j``). In a fixed mode every event function is one row
over ``x`` and must stay > 0:

    slipping j   ``mode_j * g_j``           -> 0 : the element comes to rest       (type 0)
    stuck j      ``fs_j - F_j``             -> 0 : stick force reaches ``+fs_j``     (type +1)
                 ``fs_j + F_j``             -> 0 : stick force reaches ``-fs_j``     (type -1)

At an event all elements at rest are re-decided jointly by the box problem of DESIGN.md §2
(`_kernels.box_solve`), see `select_modes`.

Restart guard: an event function that is (numerically) zero when a mode starts is *unarmed*;
it can fire only after it has once exceeded its tolerance (so the root at the restart point
never fires again, whatever its multiplicity: with ``fs == f_kinetic`` a breakaway starts with
``g = g' = 0``), or if it goes clearly negative (the mode chosen was wrong: re-decide).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..codes import CHATTERING, MAX_EVENTS, MAX_STEPS, STEP_TOO_SMALL, SUCCESS
from ..codes import EVENT_SLIP as KIND_SLIP
from ..codes import EVENT_STICK as KIND_STICK
from ._box import box_solve
from ._inputs import input_eval
from ._rk import initial_step, initial_step_h0, step_factor
from .contracts import ExactRows, ExactRun


FIRED_NONE = 0
FIRED_ZERO = 1  # a slipping element reached zero relative velocity
FIRED_UP = 2  # a stick force reached +fs
FIRED_DOWN = 3  # a stick force reached -fs


JMAX = 32  # most output intervals one cell may span (cached propagators per mode)
KMAX = 48  # maximum number of Taylor terms (40 suffice whenever rho * h <= 0.5, see below)
N_SLOTS = 32  # modes kept in the per-run cache (3^m modes exist; a run visits few)
# Each cell of the propagation grid is short enough that the fastest mode turns by at most
# H_RHO radians in it (rho = an upper bound of the spectral radius of At), see `solve_expm`.
H_RHO = 0.5


# ---------------------------------------------------------------------------------------------
# small dense linear algebra (hand-written: no BLAS call overhead on 5x5 ... 20x20 matrices)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _matmul(A, B, C):
    """``C = A @ B`` for square matrices of the same size (C must not alias A or B)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            C[i, j] = 0.0
        for k in range(n):
            a = A[i, k]
            if a != 0.0:
                for j in range(n):
                    C[i, j] += a * B[k, j]


@njit(cache=True)
def _solve_multi(A, B, ns, nrhs):
    """Solve ``A[:ns, :ns] X = B[:ns, :nrhs]`` in place (X in B; A is destroyed).
    Gaussian elimination with partial pivoting."""
    for k in range(ns):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, ns):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if p != k:
            for j in range(ns):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
            for j in range(nrhs):
                tmp = B[k, j]
                B[k, j] = B[p, j]
                B[p, j] = tmp
        for i in range(k + 1, ns):
            f = A[i, k] / A[k, k]
            if f != 0.0:
                for j in range(k, ns):
                    A[i, j] -= f * A[k, j]
                for j in range(nrhs):
                    B[i, j] -= f * B[k, j]
    for k in range(ns - 1, -1, -1):
        for j in range(nrhs):
            s = B[k, j]
            for i in range(k + 1, ns):
                s -= A[k, i] * B[i, j]
            B[k, j] = s / A[k, k]


@njit(cache=True)
def _norm1(A):
    n = A.shape[0]
    best = 0.0
    for j in range(n):
        s = 0.0
        for i in range(n):
            s += abs(A[i, j])
        best = max(best, s)
    return best


# Higham (2005), "The scaling and squaring method for the matrix exponential revisited",
# SIAM J. Matrix Anal. Appl. 26(4), 1179-1193: Table 2.3 (theta_m) and the Pade coefficients
# b_j of the [m/m] approximants, m = 3, 5, 7, 9, 13 (the same algorithm as scipy.linalg.expm
# before its 2009 refinement).
_THETA = np.array([1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1,
                   2.097847961257068e0, 5.371920351148152e0])
_PADE = np.zeros((5, 14))
_PADE[0, :4] = [120.0, 60.0, 12.0, 1.0]
_PADE[1, :6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0]
_PADE[2, :8] = [17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0]
_PADE[3, :10] = [17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0,
                 2162160.0, 110880.0, 3960.0, 90.0, 1.0]
_PADE[4, :14] = [64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                 1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
                 33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0]


@njit(cache=True)
def expm(A):
    """Matrix exponential by Pade approximation with scaling and squaring (Higham 2005).

    The Pade degree m in {3, 5, 7, 9, 13} is the lowest whose ``theta_m`` bounds ``||A||_1``;
    beyond ``theta_13`` the matrix is scaled by ``2^-s`` and the result squared ``s`` times.
    Backward error ~ unit roundoff. Tested against ``scipy.linalg.expm``.
    """
    n = A.shape[0]
    nrm = _norm1(A)
    s = 0
    deg = 4
    for i in range(4):
        if nrm <= _THETA[i]:
            deg = i
            break
    if deg == 4 and nrm > _THETA[4]:
        s = max(0, int(math.ceil(math.log2(nrm / _THETA[4]))))
    As = A * (2.0 ** -s)
    A2 = np.empty((n, n))
    _matmul(As, As, A2)
    b = _PADE[deg]
    U = np.zeros((n, n))
    V = np.zeros((n, n))
    T = np.empty((n, n))
    if deg < 4:
        m = 2 * deg + 3
        # U = A (b_m A^{m-1} + ... + b_1 I), V = b_{m-1} A^{m-1} + ... + b_0 I (even powers)
        P = np.eye(n)  # A^(2k)
        for k in range((m + 1) // 2):
            for i in range(n):
                for j in range(n):
                    T[i, j] = b[2 * k + 1] * P[i, j]
                    V[i, j] += b[2 * k] * P[i, j]
                    U[i, j] += T[i, j]
            if k + 1 < (m + 1) // 2:
                _matmul(P, A2, T)
                P[:, :] = T
        _matmul(As, U, T)
        U[:, :] = T
    else:
        A4 = np.empty((n, n))
        A6 = np.empty((n, n))
        _matmul(A2, A2, A4)
        _matmul(A4, A2, A6)
        # U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
        # V =    A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
        W1 = b[13] * A6 + b[11] * A4 + b[9] * A2
        _matmul(A6, W1, T)
        W = T + b[7] * A6 + b[5] * A4 + b[3] * A2
        for i in range(n):
            W[i, i] += b[1]
        _matmul(As, W, U)
        Z1 = b[12] * A6 + b[10] * A4 + b[8] * A2
        _matmul(A6, Z1, T)
        V = T + b[6] * A6 + b[4] * A4 + b[2] * A2
        for i in range(n):
            V[i, i] += b[0]
    # (V - U) R = (V + U)
    Q = V - U
    R = V + U
    _solve_multi(Q, R, n, n)
    for _ in range(s):
        _matmul(R, R, T)
        R[:, :] = T
    return R


@njit(cache=True)
def spectral_bound(A):
    """An upper bound of the spectral radius: ``min_k ||A^k||_1^(1/k)``, k = 1, 2, 4, ..., 64.

    Gelfand: every term bounds rho(A) and they converge to it; k = 64 limits the overestimate
    for a non-normal matrix to ``kappa^(1/64)``. The powers are kept normalized (their log
    scale tracked) so stiff systems cannot overflow.
    """
    n = A.shape[0]
    nrm = _norm1(A)
    if nrm == 0.0:
        return 0.0
    P = A / nrm
    logc = math.log(nrm)  # A^k = exp(logc) P, ||P||_1 = 1
    best = nrm
    T = np.empty((n, n))
    k = 1.0
    for _ in range(6):
        _matmul(P, P, T)
        t = _norm1(T)
        k *= 2.0
        if t == 0.0:
            return 0.0  # nilpotent
        logc = 2.0 * logc + math.log(t)
        best = min(best, math.exp(logc / k))
        for i in range(n):
            for j in range(n):
                P[i, j] = T[i, j] / t
    return best


# ---------------------------------------------------------------------------------------------
# modes
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def mode_code(mode, m):
    c = 0
    for j in range(m - 1, -1, -1):
        c = 3 * c + (mode[j] + 1)
    return c


@njit(cache=True)
def build_mode(mode, X, Wm, G, fs, fk, lay, Abase, dt_out, want, slot,
               cA, cEJ, cY, cF, cAcc, cR, cdR, cinfo, cnev, cnsub, cJ, cGi, crho):
    """Fill cache slot ``slot`` with everything mode ``mode`` needs (rows over ``x``).

    ``cF[slot]`` (m, nx): friction force of each element -- ``mode_j fk_j`` for a slipping one,
    for the stuck set S the forces ``F_S = G_SS^-1 (c0_S - G_SN F_N)`` that keep ``g_S' = 0``;
    ``cAcc[slot]`` (n, nx): accelerations ``acc0 - M^-1 Wf F``; ``cR``/``cinfo``/``cnev``: event
    functions (rows, ``[element, type]``, count); ``cGi[slot]``: ``G_SS^-1`` embedded in (m, m)
    (velocity projection onto ``g_S = 0``). With ``want >= 1`` (expm layout of x): ``cA[slot]``
    = At, ``cdR`` = the event rows times At (their time derivatives), ``crho[slot]`` a bound of
    its spectral radius; with ``want == 2`` also the propagators of the grid: the cell unit
    ``u = dt_out / cnsub[slot]``, ``cJ[slot]`` units per cell at most, and
    ``cEJ[slot] = expm(At J u)`` (J = cJ[slot], by binary powering of ``expm(At u)``) and the
    first 2n rows (q, v) of ``expm(At j u)``, j = 1..J, transposed in ``cY[slot, j - 1]`` (the
    output rows inside a cell, see `_emit_rows`). Returns the number of matrix exponentials computed (0 or 1).
    """
    n = lay[0]
    m = lay[1]
    nx = lay[5]
    last = nx - 1
    S = np.empty(m, np.int64)
    ns = 0
    for j in range(m):
        for k in range(nx):
            cF[slot, j, k] = 0.0
        if mode[j] == 0:
            S[ns] = j
            ns += 1
        else:
            cF[slot, j, last] = mode[j] * fk[j]
    for a in range(m):
        for b in range(m):
            cGi[slot, a, b] = 0.0
    if ns > 0:
        Gss = np.empty((ns, ns))
        rhs = np.empty((ns, nx + ns))
        for a in range(ns):
            ja = S[a]
            for b in range(ns):
                Gss[a, b] = G[ja, S[b]]
            for k in range(nx):
                s = X[n + m + ja, k]
                for jb in range(m):
                    if mode[jb] != 0:
                        s -= G[ja, jb] * cF[slot, jb, k]
                rhs[a, k] = s
            for b in range(ns):
                rhs[a, nx + b] = 1.0 if a == b else 0.0
        _solve_multi(Gss, rhs, ns, nx + ns)
        for a in range(ns):
            for k in range(nx):
                cF[slot, S[a], k] = rhs[a, k]
            for b in range(ns):
                cGi[slot, S[a], S[b]] = rhs[a, nx + b]
    for i in range(n):
        for k in range(nx):
            s = X[i, k]
            for j in range(m):
                s -= Wm[i, j] * cF[slot, j, k]
            cAcc[slot, i, k] = s
    ne = 0
    for j in range(m):
        if mode[j] != 0:
            for k in range(nx):
                cR[slot, ne, k] = mode[j] * X[n + j, k]
            cinfo[slot, ne, 0] = j
            cinfo[slot, ne, 1] = 0
            ne += 1
        else:
            for sg in (1, -1):
                for k in range(nx):
                    cR[slot, ne, k] = -sg * cF[slot, j, k]
                cR[slot, ne, last] += fs[j]
                cinfo[slot, ne, 0] = j
                cinfo[slot, ne, 1] = sg
                ne += 1
    cnev[slot] = ne
    cnsub[slot] = 1
    if want == 0:
        return 0
    for i in range(nx):
        for k in range(nx):
            cA[slot, i, k] = Abase[i, k]
    for i in range(n):
        for k in range(nx):
            cA[slot, n + i, k] = cAcc[slot, i, k]
    At = cA[slot]
    for e in range(ne):
        for k in range(nx):
            s = 0.0
            for i in range(nx):
                s += cR[slot, e, i] * At[i, k]
            cdR[slot, e, k] = s
    # Grid: an event function is a combination of exp(lambda tau) over the eigenvalues lambda of
    # At (structural modes of this friction mode, +-i w of the track harmonics, 0), all with
    # |lambda| <= rho. With cells of length h <= H_RHO / rho every component turns by at most
    # 0.5 rad (1/12 of a period) in a cell, so a function has at most one extremum per cell
    # unless components of very different amplitude cancel; two roots in one cell therefore
    # show up as a sign change of the function or of its derivative (-, + : a minimum inside),
    # both of which the event search checks (see `solve_expm`). rho * h <= 0.5 also makes the
    # Taylor series used for root refinement converge fast (terms <= 0.5^k / k!).
    rho = spectral_bound(At)
    crho[slot] = rho
    if want == 1:
        return 0
    nsub = 1
    if rho * dt_out > H_RHO:
        nsub = int(math.ceil(rho * dt_out / H_RHO))
    cnsub[slot] = nsub
    u = dt_out / nsub
    J = 1
    if nsub == 1:
        J = JMAX if rho * u * JMAX <= H_RHO else max(1, int(H_RHO / (rho * u)))
    cJ[slot] = J
    E = expm(At * u)
    # exact structure: the constant stays 1 and the track generator is an exact rotation
    for k in range(nx):
        E[last, k] = 0.0
    E[last, last] = 1.0
    for i in range(2 * n, last, 2):
        w = Abase[i, i + 1]
        for k in range(nx):
            E[i, k] = 0.0
            E[i + 1, k] = 0.0
        c = math.cos(w * u)
        sn = math.sin(w * u)
        E[i, i] = c
        E[i, i + 1] = sn
        E[i + 1, i] = -sn
        E[i + 1, i + 1] = c
    n2 = 2 * n
    # output rows: Y_j = (E^j)[:2n] = Y_{j-1} E  (2n x nx x nx per power)
    Pq = np.empty((n2, nx))
    Pn = np.empty((n2, nx))
    for i in range(n2):
        for k in range(nx):
            Pq[i, k] = E[i, k]
            cY[slot, 0, k, i] = E[i, k]
    for j in range(1, J):
        for i in range(n2):
            for k in range(nx):
                Pn[i, k] = 0.0
            for l_ in range(nx):
                a_ = Pq[i, l_]
                for k in range(nx):
                    Pn[i, k] += a_ * E[l_, k]
        for i in range(n2):
            for k in range(nx):
                Pq[i, k] = Pn[i, k]
                cY[slot, j, k, i] = Pn[i, k]
    # the cell propagator E^J by binary powering
    R = np.eye(nx)
    B = E.copy()
    T = np.empty((nx, nx))
    e = J
    while e > 0:
        if e & 1:
            _matmul(R, B, T)
            R[:, :] = T
        e >>= 1
        if e > 0:
            _matmul(B, B, T)
            B[:, :] = T
    for i in range(nx):
        for k in range(nx):
            cEJ[slot, i, k] = R[i, k]
    return 1


@njit(cache=True)
def find_slot(code, keys, nextslot):
    """Cache slot holding mode ``code``: ``(slot, found)``; a new one round-robin otherwise."""
    for s in range(keys.size):
        if keys[s] == code:
            return s, True
    s = nextslot[0]
    nextslot[0] = (s + 1) % keys.size
    keys[s] = code
    return s, False


@njit(cache=True)
def _dot(R, slot, e, x):
    s = 0.0
    for k in range(x.size):
        s += R[slot, e, k] * x[k]
    return s


@njit(cache=True)
def select_modes(x, mode_old, fired, X, G, fs, fk, lay, mode_new, fb, ib, Gw, F):
    """Mode selection at an event (or at the start): DESIGN.md §2's box problem, jointly over
    every element at rest.

    Elements that keep slipping (``mode_old != 0``, not fired) keep ``+-fk``; an element whose
    stick force just reached a limit (``FIRED_UP``/``FIRED_DOWN``) slips that way (at the
    breakaway instant its stick force equals the limit, so the instantaneous box problem is
    degenerate: the event's direction decides). The others (stuck, or just come to rest) form
    the rest set R: the box problem with the static limits ``fs`` gives stick forces; an element
    whose force is at its limit slips in that direction with the kinetic force ``fk`` (<= fs),
    and R is re-solved with it moved to the slipping side until no element leaves R (each pass
    moves at least one, so at most |R| passes; lowering a slipping element's force from fs to
    fk only increases its relative acceleration in the slip direction, so it keeps slipping).
    Writes ``mode_new`` and returns the number of box solves (-1 if a box solve failed).
    """
    n = lay[0]
    m = lay[1]
    nx = x.size
    for j in range(m):
        if fired[j] == FIRED_UP:
            mode_new[j] = 1
        elif fired[j] == FIRED_DOWN:
            mode_new[j] = -1
        elif mode_old[j] != 0 and fired[j] == FIRED_NONE:
            mode_new[j] = mode_old[j]
        else:
            mode_new[j] = 0
    nsolve = 0
    for _ in range(m + 1):
        ns = 0
        for j in range(m):
            if mode_new[j] != 0:
                F[j] = mode_new[j] * fk[j]
            else:
                F[j] = 0.0
        for j in range(m):
            if mode_new[j] == 0:
                c = 0.0
                for k in range(nx):
                    c += X[n + m + j, k] * x[k]
                for i in range(m):
                    c -= G[j, i] * F[i]
                ib[0, ns] = j
                fb[0, ns] = c
                fb[1, ns] = fs[j]
                ns += 1
        if ns == 0:
            break
        it = box_solve(G, ns, fb, ib, Gw)
        nsolve += 1
        if it < 0:
            return -1
        moved = False
        for a in range(ns):
            j = ib[0, a]
            f = fb[2, a]
            if abs(f) >= fs[j]:
                mode_new[j] = 1 if f > 0.0 else -1
                moved = True
        if not moved:
            break
    return nsolve


@njit(cache=True)
def project_stuck(x, slot, mode, X, Wm, cGi, lay, g):
    """Put the state exactly on the stick manifold: ``v -= M^-1 Wf_S G_SS^-1 g_S`` (the
    smallest change of kinetic metric; g_S is at rounding level after a located event)."""
    n = lay[0]
    m = lay[1]
    nx = x.size
    any_stuck = False
    for j in range(m):
        if mode[j] == 0:
            any_stuck = True
    if not any_stuck:
        return
    for j in range(m):
        g[j] = 0.0
        if mode[j] == 0:
            s = 0.0
            for k in range(nx):
                s += X[n + j, k] * x[k]
            g[j] = s
    for j in range(m):
        if mode[j] == 0:
            lam = 0.0
            for i in range(m):
                lam += cGi[slot, j, i] * g[i]
            for i in range(n):
                x[n + i] -= Wm[i, j] * lam


# ---------------------------------------------------------------------------------------------
# polynomial helpers (Taylor series of one cell, in the cell fraction sigma in [0, 1])
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def taylor_vectors(cA, slot, x0, delta, Wk):
    """``Wk[k] = (delta^k / k!) At^k x0`` until two consecutive terms are below 1e-17 of the
    largest, so ``x(t0 + sigma delta) = sum_k Wk[k] sigma^k``. Returns the number of terms."""
    nx = x0.size
    big = 0.0
    for i in range(nx):
        Wk[0, i] = x0[i]
        big = max(big, abs(x0[i]))
    small = 0
    K = 1
    for k in range(1, KMAX):
        f = delta / k
        nrm = 0.0
        for i in range(nx):
            s = 0.0
            for j in range(nx):
                s += cA[slot, i, j] * Wk[k - 1, j]
            s *= f
            Wk[k, i] = s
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
def poly_val(P, e, K, s):
    """``sum_k P[e, k] s^k`` (rows of P are polynomials: no views in the event code)."""
    v = 0.0
    for k in range(K - 1, -1, -1):
        v = v * s + P[e, k]
    return v


@njit(cache=True)
def poly_der(P, e, K, s):
    v = 0.0
    for k in range(K - 1, 0, -1):
        v = v * s + k * P[e, k]
    return v


@njit(cache=True)
def poly_root(P, e, K, shift, lo, hi):
    """A root of ``p(s) + shift`` in ``[lo, hi]``, given ``p(lo) + shift > 0 >= p(hi) + shift``.

    Newton from the regula-falsi point, kept inside the shrinking bracket (bisection whenever a
    step leaves it); stops when a step is below 1e-16 (in s, the cell fraction: < 1e-17 s for
    the cells used) or the bracket is two ulps wide.
    """
    flo = poly_val(P, e, K, lo) + shift
    fhi = poly_val(P, e, K, hi) + shift
    s = lo + (hi - lo) * flo / (flo - fhi) if flo != fhi else 0.5 * (lo + hi)
    for _ in range(100):
        f = poly_val(P, e, K, s) + shift
        if f == 0.0:
            return s
        if f > 0.0:
            lo = s
        else:
            hi = s
        d = poly_der(P, e, K, s)
        sn = s - f / d if d != 0.0 else 0.5 * (lo + hi)
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-16 or hi - lo <= 4e-16:
            return sn
        s = sn
    return s


@njit(cache=True)
def poly_der2(P, e, K, s):
    v = 0.0
    for k in range(K - 1, 1, -1):
        v = v * s + k * (k - 1) * P[e, k]
    return v


@njit(cache=True)
def first_root(P, e, K, shift, check_min):
    """First root in (0, 1] of ``p(s) + shift`` given ``p(0) + shift > 0``; -1 if none.

    With ``p(1) + shift <= 0``: 8 samples bracket the first sign change. Otherwise, with
    ``check_min`` (the derivative goes from - to + over the cell, so there is a minimum
    inside), the minimum is located (safeguarded Newton on p') and a non-positive minimum
    brackets the first root (a pair of roots inside one cell).
    """
    if poly_val(P, e, K, 1.0) + shift <= 0.0:
        prev = 0.0
        for i in range(1, 9):
            s = i / 8.0
            if poly_val(P, e, K, s) + shift <= 0.0:
                return poly_root(P, e, K, shift, prev, s)
            prev = s
        return -1.0  # not reached: s = 1 is the last sample
    if not check_min:
        return -1.0
    lo = 0.0
    hi = 1.0
    dlo = poly_der(P, e, K, 0.0)
    dhi = poly_der(P, e, K, 1.0)
    if not (dlo < 0.0 < dhi):
        return -1.0
    s = dlo / (dlo - dhi)
    for _ in range(60):
        d = poly_der(P, e, K, s)
        if d < 0.0:
            lo = s
        elif d > 0.0:
            hi = s
        else:
            break
        d2 = poly_der2(P, e, K, s)
        sn = s - d / d2 if d2 > 0.0 else 0.5 * (lo + hi)
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - s) <= 1e-13:
            s = sn
            break
        s = sn
    if poly_val(P, e, K, s) + shift <= 0.0:
        return poly_root(P, e, K, shift, 0.0, s)
    return -1.0


@njit(cache=True)
def hermite_low(f0, d0, f1, d1):
    """Whether a function with values f0, f1 > 0 and derivatives d0 < 0 < d1 (per unit of the
    cell fraction) at the ends of a cell may dip to zero inside it.

    Screens the cells whose derivative changes sign (a minimum inside) before their Taylor
    expansion: the cubic Hermite interpolant H of (f0, d0, f1, d1) differs from the function by
    at most ``max|f''''| / 384`` (in cell units), i.e. ``(rho h)^4 / 384 <= 1.6e-4`` of the
    amplitude of the components for the cells used (rho h <= 0.5). A minimum of H above 1e-3
    of the scale (values, derivatives) leaves a margin of 6x: no root there.
    """
    a = 2.0 * (f0 - f1) + d0 + d1
    b = 3.0 * (f1 - f0) - 2.0 * d0 - d1
    c = d0
    lowest = min(f0, f1)
    # stationary points of H: 3a s^2 + 2b s + c = 0
    if a != 0.0:
        disc = b * b - 3.0 * a * c
        if disc >= 0.0:
            sq = math.sqrt(disc)
            for r in ((-b + sq) / (3.0 * a), (-b - sq) / (3.0 * a)):
                if 0.0 < r < 1.0:
                    lowest = min(lowest, ((a * r + b) * r + c) * r + f0)
    elif b != 0.0:
        r = -c / (2.0 * b)
        if 0.0 < r < 1.0:
            lowest = min(lowest, (b * r + c) * r + f0)
    scale = max(max(abs(f0), abs(f1)), max(abs(d0), abs(d1)))
    return lowest <= 1e-3 * scale


# ---------------------------------------------------------------------------------------------
# the exact (matrix-exponential) event loop
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _gridtime(k, nint, t0, t1, dt_out):
    if k >= nint:
        return t1
    return t0 + k * dt_out


@njit(cache=True)
def solve_expm(X, Wm, G, fs, fk, lay, Abase, t0, t1, y0, dt_out, tol_e,
               max_events, max_steps, max_chatter, chatter_window):
    """Event-driven solve with exact propagation ``x(t + tau) = expm(At tau) x(t)``.

    Grid: output rows at ``t0 + k dt_out`` (and t1). In each mode the run advances in *cells*
    no longer than ``H_RHO / rho`` (see `build_mode`): either ``J`` whole output intervals
    (``cnsub == 1``) or ``1/nsub`` of one (coarse output). A cell costs one product with a
    cached ``expm(At J dt)``; its output rows are read from the first 2n rows of the cached
    ``expm(At j dt)``, j < J; the event functions and their derivatives (rows over x) are read
    at its end. A cell where one changes sign -- or whose derivative goes from - to + and
    whose Hermite interpolant comes near zero (`hermite_low`: a minimum inside, maybe two
    roots), or where an unarmed function goes negative -- is expanded in its Taylor series,
    whose terms ``At^k x`` give every event function as a polynomial; the earliest root is
    refined to rounding (`poly_root`, ~1e-16 of the cell). The partial cell after an event uses
    the same series. So the cost is one small matrix-vector product per cell (cells number
    ``rho (t1 - t0) / 0.5``: set by the structure's highest frequency), 2n x nx per output row
    and a Taylor expansion per event -- no tolerance, and no step-size limit from the slope of
    a friction law.

    ``tol_e``: zero tolerances (``[:m]`` relative velocity, ``[m + j]`` stick force of j), for
    arming and for grouping simultaneous events. Returns rows (t, y, mode, is_event), events
    (t, element, kind), counters ``[cells, events, stick, slip, modes built, expm, mode
    selections, Taylor expansions of partial cells, candidate cells]``, status and the time
    reached.
    """
    n = lay[0]
    m = lay[1]
    nx = lay[5]
    n2 = 2 * n
    last = nx - 1
    nev_max = max(2 * m, 1)
    mm = max(m, 1)
    # per-mode cache (np.empty: only filled slots are read)
    keys = -np.ones(N_SLOTS, np.int64)
    nextslot = np.zeros(1, np.int64)
    cA = np.empty((N_SLOTS, nx, nx))
    cEJ = np.empty((N_SLOTS, nx, nx))
    cY = np.empty((N_SLOTS, JMAX, nx, n2))
    cF = np.empty((N_SLOTS, mm, nx))
    cAcc = np.empty((N_SLOTS, n, nx))
    cR = np.empty((N_SLOTS, nev_max, nx))
    cdR = np.empty((N_SLOTS, nev_max, nx))
    cinfo = np.zeros((N_SLOTS, nev_max, 2), np.int64)
    cnev = np.zeros(N_SLOTS, np.int64)
    cnsub = np.ones(N_SLOTS, np.int64)
    cJ = np.ones(N_SLOTS, np.int64)
    cGi = np.empty((N_SLOTS, mm, mm))
    crho = np.zeros(N_SLOTS)
    # box-problem work
    fbw = np.zeros((5, mm))
    ibw = np.zeros((4, mm), np.int64)
    Gw = np.zeros((mm, mm))
    Fw = np.zeros(mm)
    # state
    x = np.empty(nx)
    xb = np.empty(nx)
    Wk = np.empty((KMAX, nx))
    pc = np.empty((nev_max, KMAX))
    fa = np.zeros(nev_max)
    fbv = np.zeros(nev_max)
    dfa = np.zeros(nev_max)
    dfb = np.zeros(nev_max)
    armed = np.zeros(nev_max, np.bool_)
    mincheck = np.zeros(nev_max, np.bool_)
    etol = np.zeros(nev_max)
    mode = np.zeros(mm, np.int8)
    mode_new = np.zeros(mm, np.int8)
    fired = np.zeros(mm, np.int64)
    omegas = np.empty((last - n2) // 2)
    for h_ in range(omegas.size):
        omegas[h_] = Abase[n2 + 2 * h_, n2 + 2 * h_ + 1]
    # output grid: rows at _gridtime(k), k = 0 .. nint; intervals k < nstd have length dt_out
    span = t1 - t0
    nfull = int(math.floor(span / dt_out * (1.0 + 1e-12)))
    if t0 + nfull * dt_out > t1:
        nfull -= 1
    nint = nfull if t0 + nfull * dt_out >= t1 - 1e-9 * dt_out else nfull + 1
    if nint < 1:
        nint = 1
    nstd = nint if t0 + nint * dt_out == t1 else nint - 1
    cap = nint + nint // 16 + 64  # room for the event rows of a typical run
    ts = np.empty(cap)
    ys = np.empty((cap, n2))
    ms = np.empty((cap, mm), np.int8)
    isev = np.zeros(cap, np.bool_)
    ecap = 64
    ev_t = np.empty(ecap)
    ev_j = np.empty(ecap, np.int64)
    ev_k = np.empty(ecap, np.int64)
    counts = np.zeros(9, np.int64)
    status = SUCCESS

    # ---- start: initial mode selection over the elements at rest
    t = t0
    for i in range(n2):
        x[i] = y0[i]
    for h_ in range(omegas.size):
        x[n2 + 2 * h_] = math.sin(omegas[h_] * t)
        x[n2 + 2 * h_ + 1] = math.cos(omegas[h_] * t)
    x[last] = 1.0
    for j in range(m):
        g = 0.0
        for k in range(nx):
            g += X[n + j, k] * x[k]
        mode[j] = 0 if abs(g) <= tol_e[0] else (1 if g > 0 else -1)
        fired[j] = FIRED_NONE
    select_modes(x, mode, fired, X, G, fs, fk, lay, mode_new, fbw, ibw, Gw, Fw)
    counts[6] += 1
    for j in range(m):
        mode[j] = mode_new[j]
    slot, found = find_slot(mode_code(mode, m), keys, nextslot)
    counts[5] += build_mode(mode, X, Wm, G, fs, fk, lay, Abase, dt_out, 2, slot,
                            cA, cEJ, cY, cF, cAcc, cR, cdR, cinfo, cnev, cnsub, cJ, cGi,
                            crho)
    counts[4] += 1
    project_stuck(x, slot, mode, X, Wm, cGi, lay, Fw)
    nev = cnev[slot]
    for e in range(nev):
        typ = cinfo[slot, e, 1]
        etol[e] = tol_e[0] if typ == 0 else tol_e[m + cinfo[slot, e, 0]]
        fa[e] = _dot(cR, slot, e, x)
        dfa[e] = _dot(cdR, slot, e, x)
        armed[e] = fa[e] > etol[e]
    ts[0] = t
    for i in range(n2):
        ys[0, i] = x[i]
    for j in range(mm):
        ms[0, j] = mode[j]
    nrow = 1
    kg = 0  # index of the last grid row written: _gridtime(kg) <= t
    isub = 0  # coarse output (nsub > 1): cells done in the current output interval
    aligned = True  # t is a cell boundary of the current mode
    n_events = 0
    chatter = 0
    t_last_event = -np.inf
    n_cells = 0
    while True:
        if n_cells >= max_steps:
            status = MAX_STEPS
            break
        n_cells += 1
        T0 = _gridtime(kg, nint, t0, t1, dt_out)
        T1 = _gridtime(kg + 1, nint, t0, t1, dt_out)
        nsub = cnsub[slot]
        Jc = 0  # > 0: an aligned cell of Jc output intervals (nsub == 1) or one unit (nsub > 1)
        full = False  # Jc == cJ: the cached expm(At J u) propagates it, else its Taylor series
        if nsub == 1:
            tb = T1
            if aligned and kg < nstd:
                Jc = min(cJ[slot], nstd - kg)
                full = Jc == cJ[slot]
                tb = _gridtime(kg + Jc, nint, t0, t1, dt_out)
        else:
            hk = (T1 - T0) / nsub
            if aligned:
                isub += 1
            else:
                isub = min(nsub, int(math.floor((t - T0) / hk)) + 1)
            tb = T1 if isub == nsub else T0 + isub * hk
            if tb <= t and isub < nsub:
                isub += 1
                tb = T1 if isub == nsub else T0 + isub * hk
            if aligned and kg < nstd:
                Jc = 1
                full = True
        delta = tb - t
        K = 0
        if full:
            for i in range(nx):
                s = 0.0
                for k in range(nx):
                    s += cEJ[slot, i, k] * x[k]
                xb[i] = s
        else:
            K = taylor_vectors(cA, slot, x, delta, Wk)
            counts[7] += 1
            for i in range(nx):
                s = 0.0
                for k in range(K - 1, -1, -1):
                    s += Wk[k, i]
                xb[i] = s
        # event functions and their derivatives at the cell end
        cand = False
        for e in range(nev):
            mincheck[e] = False
            v = 0.0
            d = 0.0
            for k in range(nx):
                v += cR[slot, e, k] * xb[k]
                d += cdR[slot, e, k] * xb[k]
            fbv[e] = v
            dfb[e] = d
            if armed[e]:
                if v <= 0.0:
                    cand = True
                elif dfa[e] < 0.0 and d > 0.0 and hermite_low(fa[e], dfa[e] * delta, v,
                                                               d * delta):
                    mincheck[e] = True
                    cand = True
            elif v <= -etol[e]:
                cand = True
        sig = -1.0
        if cand:
            counts[8] += 1
            if K == 0:
                K = taylor_vectors(cA, slot, x, delta, Wk)
            for e in range(nev):
                for k in range(K):
                    s = 0.0
                    for i in range(nx):
                        s += cR[slot, e, i] * Wk[k, i]
                    pc[e, k] = s
            for e in range(nev):
                r = -1.0
                if armed[e]:
                    if fbv[e] <= 0.0 or mincheck[e]:
                        r = first_root(pc, e, K, 0.0, mincheck[e])
                elif fbv[e] <= -etol[e]:
                    r = first_root(pc, e, K, etol[e], False)
                if r >= 0.0 and (sig < 0.0 or r < sig):
                    sig = r
        te = tb
        nin = Jc - 1 if Jc > 1 else 0  # grid rows strictly inside this cell
        if sig >= 0.0:
            te = min(t + sig * delta, tb)
            if te < tb:
                nin = 0
                for j in range(1, Jc):
                    if _gridtime(kg + j, nint, t0, t1, dt_out) <= te:
                        nin = j
        # grid rows inside the cell (up to the event), from the cached propagators
        if nrow + nin + 4 >= cap:
            cap = 2 * cap + nin
            ts, ys, ms, isev = _grow_rows(ts, ys, ms, isev, nrow, cap)
        # (their times and modes are filled in by the final pass below)
        if nin > 0:
            _emit_rows(cY, slot, x, nin, ys, nrow)
            nrow += nin
        kg += nin
        if sig < 0.0 or te >= tb:
            if sig >= 0.0:
                # the event sits on the cell end: xb from the series, as for any event
                for i in range(nx):
                    s = 0.0
                    for k in range(K - 1, -1, -1):
                        s = s * sig + Wk[k, i]
                    xb[i] = s
            t = tb
            for i in range(nx):
                x[i] = xb[i]
            if nsub == 1 or isub == nsub:
                # an output row
                for i in range(n2):
                    ys[nrow, i] = x[i]
                nrow += 1
                kg += 1
                isub = 0
            aligned = True
            if sig < 0.0:
                for e in range(nev):
                    fa[e] = fbv[e]
                    dfa[e] = dfb[e]
                    if fbv[e] > etol[e]:
                        armed[e] = True
                if n_cells & 63 == 0:
                    # re-synchronize the generator with exact sin/cos now and then (the cached
                    # rotations accumulate rounding over many cells)
                    for h_ in range(omegas.size):
                        x[n2 + 2 * h_] = math.sin(omegas[h_] * t)
                        x[n2 + 2 * h_ + 1] = math.cos(omegas[h_] * t)
                if kg >= nint:
                    break
                continue
        else:
            t = te
            for i in range(nx):
                s = 0.0
                for k in range(K - 1, -1, -1):
                    s = s * sig + Wk[k, i]
                x[i] = s

        # ---- an event at t (x: the state there, in the old mode)
        # which functions fire together: every armed one that is within its tolerance here
        # or crosses zero within 1e-11 s; an unarmed one only if it is clearly negative
        sig2 = min(1.0, sig + 1e-11 / delta) if delta > 0.0 else 1.0
        for j in range(m):
            fired[j] = FIRED_NONE
        for e in range(nev):
            v = poly_val(pc, e, K, sig)
            fire = False
            if armed[e] or v > etol[e]:
                fire = v <= etol[e] or poly_val(pc, e, K, sig2) <= 0.0
            else:
                fire = v <= -etol[e]
            if fire:
                j = cinfo[slot, e, 0]
                typ = cinfo[slot, e, 1]
                fired[j] = FIRED_ZERO if typ == 0 else (FIRED_UP if typ > 0 else FIRED_DOWN)
        # row before the switch (event rows carry their time and mode; grid rows get theirs in
        # the final pass)
        ts[nrow] = t
        for i in range(n2):
            ys[nrow, i] = x[i]
        for j in range(mm):
            ms[nrow, j] = mode[j]
        isev[nrow] = True
        nrow += 1
        for h_ in range(omegas.size):
            x[n2 + 2 * h_] = math.sin(omegas[h_] * t)
            x[n2 + 2 * h_ + 1] = math.cos(omegas[h_] * t)
        x[last] = 1.0
        select_modes(x, mode, fired, X, G, fs, fk, lay, mode_new, fbw, ibw, Gw, Fw)
        counts[6] += 1
        # Zeno / chattering: mode selections piling up at one instant
        if t - t_last_event <= chatter_window * max(1.0, abs(t)):
            chatter += 1
        else:
            chatter = 0
        t_last_event = t
        if chatter >= max_chatter:
            status = CHATTERING
            break
        nsw, n_events, ecap, ev_t, ev_j, ev_k = _commit_switches(
            t, mode, mode_new, m, max_events, n_events, ecap, ev_t, ev_j, ev_k, counts)
        if nsw < 0:
            status = MAX_EVENTS
            break
        if nsw > 0:
            slot, found = find_slot(mode_code(mode, m), keys, nextslot)
            if not found:
                counts[5] += build_mode(mode, X, Wm, G, fs, fk, lay, Abase, dt_out, 2, slot,
                                        cA, cEJ, cY, cF, cAcc, cR, cdR, cinfo, cnev, cnsub,
                                        cJ, cGi, crho)
                counts[4] += 1
            project_stuck(x, slot, mode, X, Wm, cGi, lay, Fw)
            # row after the switch
            ts[nrow] = t
            for i in range(n2):
                ys[nrow, i] = x[i]
            for j in range(mm):
                ms[nrow, j] = mode[j]
            isev[nrow] = True
            nrow += 1
        else:
            # nothing switched (a grazing contact): the row before is not an event row
            nrow -= 1
            isev[nrow] = False
        nev = cnev[slot]
        for e in range(nev):
            typ = cinfo[slot, e, 1]
            etol[e] = tol_e[0] if typ == 0 else tol_e[m + cinfo[slot, e, 0]]
            fa[e] = _dot(cR, slot, e, x)
            dfa[e] = _dot(cdR, slot, e, x)
            armed[e] = fa[e] > etol[e]
        if kg >= nint:
            break
        aligned = t == _gridtime(kg, nint, t0, t1, dt_out)
        isub = 0
    # final pass: times and modes of the grid rows (a mode holds from one event row to the next),
    # segment by segment between event rows
    kgr = 0
    row = 1
    src = 0  # the row whose mode the current segment has
    while row < nrow:
        if isev[row]:
            src = row
            row += 1
            continue
        end = row
        while end < nrow and not isev[end]:
            end += 1
        for r_ in range(row, end):
            ts[r_] = t0 + (kgr + 1 + r_ - row) * dt_out
        if end - row + kgr >= nint:  # the last grid row is t1 itself
            ts[nint - kgr + row - 1] = t1
        kgr += end - row
        for r_ in range(row, end):
            for j in range(mm):
                ms[r_, j] = ms[src, j]
        row = end
    return ExactRun(ts[:nrow], ys[:nrow], ms[:nrow, :m], isev[:nrow], ev_t[:n_events],
                    ev_j[:n_events], ev_k[:n_events], n_cells, 0, 0, status, t)


@njit(cache=True)
def _emit_rows(cY, slot, x, nin, ys, nrow):
    """``ys[nrow + j, i] = sum_k cY[slot, j, k, i] x[k]`` for j < nin: the output rows inside a cell
    (``cY[slot, j, k, i]`` = ``expm(At (j + 1) u)[i, k]``, i < 2n). Four outputs at a time in scalar
    accumulators: independent chains the CPU overlaps (and the compiler packs into one vector),
    2.5x faster than one dot product per output (measured); a separate function because the
    same loops inlined into the event loop do not get this code (measured 3x slower)."""
    n2 = ys.shape[1]
    nx = x.size
    nb = n2 - n2 % 4
    for j in range(nin):
        r = nrow + j
        for i in range(0, nb, 4):
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            for k in range(nx):
                xk = x[k]
                a0 += cY[slot, j, k, i] * xk
                a1 += cY[slot, j, k, i + 1] * xk
                a2 += cY[slot, j, k, i + 2] * xk
                a3 += cY[slot, j, k, i + 3] * xk
            ys[r, i] = a0
            ys[r, i + 1] = a1
            ys[r, i + 2] = a2
            ys[r, i + 3] = a3
        for i in range(nb, n2):
            a0 = 0.0
            for k in range(nx):
                a0 += cY[slot, j, k, i] * x[k]
            ys[r, i] = a0


@njit(cache=True)
def _grow_rows(ts, ys, ms, isev, nrow, cap):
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
def _commit_switches(t, mode, mode_new, m, max_events, n_events, ecap, ev_t, ev_j, ev_k,
                     counts):
    """Record the switches ``mode -> mode_new`` at ``t`` as events and adopt ``mode_new``
    (shared by both event loops). Returns ``(nsw, n_events, ecap, ev_t, ev_j, ev_k)``;
    ``nsw = -1`` (nothing changed) when the switches would exceed ``max_events``."""
    nsw = 0
    for j in range(m):
        if mode_new[j] != mode[j]:
            nsw += 1
    if n_events + nsw > max_events:
        return -1, n_events, ecap, ev_t, ev_j, ev_k
    for j in range(m):
        if mode_new[j] != mode[j]:
            if n_events == ecap:
                ecap *= 2
                ev_t, ev_j, ev_k = _grow_events(ev_t, ev_j, ev_k, n_events, ecap)
            ev_t[n_events] = t
            ev_j[n_events] = j
            if mode_new[j] == 0:
                ev_k[n_events] = KIND_STICK
                counts[2] += 1
            else:
                ev_k[n_events] = KIND_SLIP
                counts[3] += 1
            n_events += 1
            mode[j] = mode_new[j]
    return nsw, n_events, ecap, ev_t, ev_j, ev_k


# ---------------------------------------------------------------------------------------------
# rows -> forces, accelerations, works (outside the timed solve, like _kernels.evaluate_rows)
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _fill_x(xkind, t, y, n, Abase, ekind, edata, edelays, zin, x):
    """The extended state at (t, y): expm layout (xkind 0) or inputs layout (xkind 1)."""
    for i in range(2 * n):
        x[i] = y[i]
    _fill_inputs(xkind, t, n, Abase, ekind, edata, edelays, zin, x)


@njit(cache=True)
def _fill_inputs(xkind, t, n, Abase, ekind, edata, edelays, zin, x):
    """The input part of the extended state at t (x[:2n] already set)."""
    nx = x.size
    if xkind == 0:
        for i in range(2 * n, nx - 1, 2):
            w = Abase[i, i + 1]
            x[i] = math.sin(w * t)
            x[i + 1] = math.cos(w * t)
    else:
        input_eval(ekind, edata, edelays, t, zin, 0)
        for i in range(zin.size):
            x[2 * n + i] = zin[i]
    x[nx - 1] = 1.0


@njit(cache=True)
def evaluate_rows_exact(xkind, X, Wm, G, fs, fk, cd, lay, Abase, ekind, edata, edelays,
                        ts, ys, modes, want_work):
    """Track input, accelerations, relative velocities (exactly 0 while stuck), friction
    forces (stick forces of the mode, or +-fk) and -- with ``want_work`` (expm layout) -- the
    cumulative works ``[track, friction, viscous]`` at every row.

    The works integrate the powers of DESIGN.md §4 exactly over each row interval (in the
    interval's mode): the powers are products of two linear forms of x, x(t) is the Taylor
    series ``sum_k Wk sigma^k`` of the mode's At (pieces with rho * delta <= 0.5, so the
    truncated series is exact to rounding), and ``int_0^1 a(s) b(s) ds = sum a_k b_l / (k+l+1)``.
    """
    n = lay[0]
    m = lay[1]
    r = lay[2]
    p = lay[3]
    md = lay[4]
    nx = lay[5]
    mm = max(m, 1)
    nev_max = max(2 * m, 1)
    N = ts.size
    keys = -np.ones(N_SLOTS, np.int64)
    nextslot = np.zeros(1, np.int64)
    want = 1 if (want_work and xkind == 0) else 0
    cA = np.zeros((N_SLOTS, nx, nx))
    cEt = np.zeros((1, 1, 1))  # propagators: not needed here (want <= 1)
    cYd = np.zeros((1, 1, 1, 1))
    cJ = np.ones(N_SLOTS, np.int64)
    cF = np.zeros((N_SLOTS, mm, nx))
    cAcc = np.zeros((N_SLOTS, n, nx))
    cR = np.zeros((N_SLOTS, nev_max, nx))
    cdR = np.zeros((N_SLOTS, nev_max, nx))
    cinfo = np.zeros((N_SLOTS, nev_max, 2), np.int64)
    cnev = np.zeros(N_SLOTS, np.int64)
    cnsub = np.ones(N_SLOTS, np.int64)
    cGi = np.zeros((N_SLOTS, mm, mm))
    crho = np.zeros(N_SLOTS)
    modew = np.zeros(mm, np.int8)
    zin = np.empty(3 * r)
    x = np.empty(nx)
    xp = np.empty(nx)
    Wk = np.empty((KMAX, nx))
    nforms = 3 * m + 2 * p + md
    P = np.empty((max(nforms, 1), KMAX))
    u = np.empty((N, r))
    du = np.empty((N, r))
    acc = np.empty((N, n))
    vrel = np.empty((N, m))
    Ff = np.empty((N, m))
    works = np.zeros((N, 3))
    inv = np.empty(2 * KMAX)
    for k in range(2 * KMAX):
        inv[k] = 1.0 / (k + 1)
    base = n + 3 * m
    prev = -1
    slot = 0
    for row in range(N):
        t = ts[row]
        for i in range(2 * n):
            x[i] = ys[row, i]
        _fill_inputs(xkind, t, n, Abase, ekind, edata, edelays, zin, x)
        if xkind == 0:
            input_eval(ekind, edata, edelays, t, zin, 0)
        for i in range(r):
            u[row, i] = zin[i]
            du[row, i] = zin[r + i]
        code = 0
        for j in range(m - 1, -1, -1):
            code = 3 * code + (modes[row, j] + 1)
        if code != prev:  # modes hold over many rows: look the mode up only when it changes
            prev = code
            slot, found = find_slot(code, keys, nextslot)
            if not found:
                for j in range(m):
                    modew[j] = modes[row, j]
                build_mode(modew, X, Wm, G, fs, fk, lay, Abase, 1.0, want, slot,
                           cA, cEt, cYd, cF, cAcc, cR, cdR, cinfo, cnev, cnsub, cJ, cGi, crho)
        for j in range(m):
            s = 0.0
            for k in range(nx):
                s += cF[slot, j, k] * x[k]
            if modes[row, j] == 0:
                # a stick force is within its limit by construction and equals it at breakaway;
                # clip the rounding (~1e-13 relative) so that |Ff| <= fs_max holds exactly
                s = min(max(s, -fs[j]), fs[j])
            Ff[row, j] = s
            if modes[row, j] == 0:
                vrel[row, j] = 0.0
            else:
                g = 0.0
                for k in range(nx):
                    g += X[n + j, k] * x[k]
                vrel[row, j] = g
        for i in range(n):
            s = 0.0
            for k in range(nx):
                s += cAcc[slot, i, k] * x[k]
            acc[row, i] = s
        if row + 1 == N or want == 0:
            continue
        for c_ in range(3):
            works[row + 1, c_] = works[row, c_]
        span = ts[row + 1] - t
        if not span > 0.0:
            continue
        npiece = max(1, int(math.ceil(crho[slot] * span / H_RHO)))
        delta = span / npiece
        for i in range(nx):
            xp[i] = x[i]
        for piece in range(npiece):
            K = taylor_vectors(cA, slot, xp, delta, Wk)
            # the linear forms as polynomials in sigma
            f_ = 0
            for j in range(m):
                for k in range(K):
                    s1 = 0.0
                    s2 = 0.0
                    s3 = 0.0
                    for i in range(nx):
                        s1 += cF[slot, j, i] * Wk[k, i]
                        s2 += X[n + 2 * m + j, i] * Wk[k, i]
                        s3 += X[n + j, i] * Wk[k, i]
                    P[f_, k] = s1
                    P[f_ + 1, k] = s2
                    P[f_ + 2, k] = s3
                f_ += 3
            for e in range(p):
                for k in range(K):
                    s1 = 0.0
                    s2 = 0.0
                    for i in range(nx):
                        s1 += X[base + e, i] * Wk[k, i]
                        s2 += X[base + p + e, i] * Wk[k, i]
                    P[f_, k] = s1
                    P[f_ + 1, k] = s2
                f_ += 2
            for d in range(md):
                for k in range(K):
                    s1 = 0.0
                    for i in range(nx):
                        s1 += X[base + 2 * p + d, i] * Wk[k, i]
                    P[f_, k] = s1
                f_ += 1
            w_in = 0.0
            w_fr = 0.0
            w_vi = 0.0
            for j in range(m):
                a = 3 * j
                slip = modes[row, j] != 0
                for k in range(K):
                    for l_ in range(K):
                        c = inv[k + l_]
                        w_in += P[a, k] * P[a + 1, l_] * c
                        if slip:
                            w_fr += P[a, k] * P[a + 2, l_] * c
            for e in range(p):
                a = 3 * m + 2 * e
                for k in range(K):
                    for l_ in range(K):
                        w_in += P[a, k] * P[a + 1, l_] * inv[k + l_]
            for d in range(md):
                a = 3 * m + 2 * p + d
                for k in range(K):
                    for l_ in range(K):
                        w_vi += cd[d] * P[a, k] * P[a, l_] * inv[k + l_]
            works[row + 1, 0] += delta * w_in
            works[row + 1, 1] += delta * w_fr
            works[row + 1, 2] += delta * w_vi
            for i in range(nx):
                s = 0.0
                for k in range(K):
                    s += Wk[k, i]
                xp[i] = s
    return ExactRows(u, du, acc, vrel, Ff, works)


# ---------------------------------------------------------------------------------------------
# numerical propagation: DOP853 with dense output (inputs that are not sums of harmonics)
# ---------------------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _rhs_num(t, w, slot, X, cAcc, cF, cd, lay, mode, ekind, edata, edelays, x, zin, out, row):
    """``out[row] = d/dt [q, v, W_track, W_friction, W_viscous]`` in the mode of ``slot``
    (inputs layout of x). Leaves x (the extended state) filled."""
    n = lay[0]
    m = lay[1]
    p = lay[3]
    md = lay[4]
    nx = x.size
    for i in range(2 * n):
        x[i] = w[i]
    input_eval(ekind, edata, edelays, t, zin, 0)
    for i in range(zin.size):
        x[2 * n + i] = zin[i]
    x[nx - 1] = 1.0
    for i in range(n):
        out[row, i] = w[n + i]
        s = 0.0
        for k in range(nx):
            s += cAcc[slot, i, k] * x[k]
        out[row, n + i] = s
    base = n + 3 * m
    p_in = 0.0
    p_fr = 0.0
    for j in range(m):
        f = 0.0
        vt = 0.0
        g = 0.0
        for k in range(nx):
            f += cF[slot, j, k] * x[k]
            vt += X[n + 2 * m + j, k] * x[k]
            g += X[n + j, k] * x[k]
        p_in += f * vt
        if mode[j] != 0:
            p_fr += f * g
    for e in range(p):
        a = 0.0
        b = 0.0
        for k in range(nx):
            a += X[base + e, k] * x[k]
            b += X[base + p + e, k] * x[k]
        p_in += a * b
    p_vi = 0.0
    for d in range(md):
        a = 0.0
        for k in range(nx):
            a += X[base + 2 * p + d, k] * x[k]
        p_vi += cd[d] * a * a
    out[row, 2 * n] = p_in
    out[row, 2 * n + 1] = p_fr
    out[row, 2 * n + 2] = p_vi


@njit(cache=True)
def _dense_eval(Fd, y_old, sig, out):
    """DOP853's 7th-order interpolant (scipy ``Dop853DenseOutput``) at cell fraction sig."""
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


@njit(cache=True)
def _event_value_num(t, w, slot, e, cR, n, ekind, edata, edelays, x, zin):
    nx = x.size
    for i in range(2 * n):
        x[i] = w[i]
    input_eval(ekind, edata, edelays, t, zin, 0)
    for i in range(zin.size):
        x[2 * n + i] = zin[i]
    x[nx - 1] = 1.0
    s = 0.0
    for k in range(nx):
        s += cR[slot, e, k] * x[k]
    return s


@njit(cache=True)
def _root_num(Fd, y_old, t, h, slot, e, cR, n, ekind, edata, edelays, x, zin, wtmp,
              shift, lo, hi, flo, fhi):
    """Root of ``event_e(dense output(s)) + shift`` in [lo, hi] (``flo > 0 >= fhi``):
    regula falsi with the Illinois modification, bisection safeguard; to 1e-14 s."""
    side = 0
    for _ in range(200):
        if (hi - lo) * h <= 1e-14:
            break
        s = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not (lo < s < hi):
            s = 0.5 * (lo + hi)
        _dense_eval(Fd, y_old, s, wtmp)
        f = _event_value_num(t + s * h, wtmp, slot, e, cR, n, ekind, edata, edelays, x,
                             zin) + shift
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
def solve_numerical(X, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, RA, RB, RC, RE3, RE5,
                    RD, t0, t1, y0, dt_out, rtol, atol, max_step, tol_e, max_events,
                    max_steps, max_chatter, chatter_window):
    """Event-driven solve with a compiled DOP853 (scipy's tableau ``RA, RB, RC, RE3, RE5,
    RD`` and step control, step for step) between events.

    The integrated state is ``[q, v, W_track, W_friction, W_viscous]`` (the works ride along
    but do not enter the error norm). Each accepted step's dense output (7th order) is sampled
    at 8 points per event function; the first sign change (of an armed function, or an unarmed
    one going below minus its tolerance) is refined by regula falsi on the dense output to
    1e-14 s. A sampled minimum near zero is checked by golden-section search (two roots between
    samples). Mode logic, restart guard and Zeno guard as in `solve_expm`. While an element
    sticks, every accepted step is projected back onto ``g_S = 0`` (the Runge-Kutta update keeps
    ``g_S`` constant up to the quadrature error of the input acceleration).

    Returns rows (t, [q, v, works], mode, is_event), events, counters ``[steps, events, stick,
    slip, modes built, 0, mode selections, rejected, nfev]``, status, last t.
    """
    n = lay[0]
    m = lay[1]
    r = lay[2]
    nx = lay[5]
    n2 = 2 * n
    ny = n2 + 3
    nev_max = max(2 * m, 1)
    mm = max(m, 1)
    nst = RB.size  # 12 stages
    keys = -np.ones(N_SLOTS, np.int64)
    nextslot = np.zeros(1, np.int64)
    cA = np.zeros((1, 1, 1))
    A0 = np.zeros((1, 1))  # no generator in the inputs layout
    cEJ = np.zeros((1, 1, 1))
    cY = np.zeros((1, 1, 1, 1))
    cF = np.empty((N_SLOTS, mm, nx))
    cAcc = np.empty((N_SLOTS, n, nx))
    cR = np.empty((N_SLOTS, nev_max, nx))
    cdR = np.empty((N_SLOTS, nev_max, nx))
    cinfo = np.zeros((N_SLOTS, nev_max, 2), np.int64)
    cnev = np.zeros(N_SLOTS, np.int64)
    cnsub = np.ones(N_SLOTS, np.int64)
    cJ = np.ones(N_SLOTS, np.int64)
    cGi = np.empty((N_SLOTS, mm, mm))
    crho = np.zeros(N_SLOTS)
    fbw = np.zeros((5, mm))
    ibw = np.zeros((4, mm), np.int64)
    Gw = np.zeros((mm, mm))
    Fw = np.zeros(mm)
    x = np.empty(nx)
    zin = np.empty(3 * r)
    Kst = np.empty((RA.shape[0], ny))
    Fd = np.empty((7, ny))
    y = np.empty(ny)
    ynew = np.empty(ny)
    ytmp = np.empty(ny)
    wtmp = np.empty(ny)
    ystart = np.empty(ny)
    tstep = t0
    hstep = 1.0
    fa = np.zeros(nev_max)
    smp = np.zeros((nev_max, 9))
    armed = np.zeros(nev_max, np.bool_)
    etol = np.zeros(nev_max)
    mode = np.zeros(mm, np.int8)
    mode_new = np.zeros(mm, np.int8)
    fired = np.zeros(mm, np.int64)
    span = t1 - t0
    nfull = int(math.floor(span / dt_out * (1.0 + 1e-12)))
    if t0 + nfull * dt_out > t1:
        nfull -= 1
    nint = nfull if t0 + nfull * dt_out >= t1 - 1e-9 * dt_out else nfull + 1
    if nint < 1:
        nint = 1
    cap = nint + 64
    ts = np.empty(cap)
    ys = np.empty((cap, ny))
    ms = np.empty((cap, mm), np.int8)
    isev = np.zeros(cap, np.bool_)
    ecap = 64
    ev_t = np.empty(ecap)
    ev_j = np.empty(ecap, np.int64)
    ev_k = np.empty(ecap, np.int64)
    counts = np.zeros(9, np.int64)
    status = SUCCESS
    exponent = -1.0 / 8.0  # error estimator of order 7

    t = t0
    for i in range(n2):
        y[i] = y0[i]
    for i in range(n2, ny):
        y[i] = 0.0
    _fill_x(1, t, y, n, A0, ekind, edata, edelays, zin, x)
    for j in range(m):
        g = 0.0
        for k in range(nx):
            g += X[n + j, k] * x[k]
        mode[j] = 0 if abs(g) <= tol_e[0] else (1 if g > 0 else -1)
        fired[j] = FIRED_NONE
    select_modes(x, mode, fired, X, G, fs, fk, lay, mode_new, fbw, ibw, Gw, Fw)
    counts[6] += 1
    for j in range(m):
        mode[j] = mode_new[j]
    slot, found = find_slot(mode_code(mode, m), keys, nextslot)
    build_mode(mode, X, Wm, G, fs, fk, lay, A0, dt_out, 0, slot,
               cA, cEJ, cY, cF, cAcc, cR, cdR, cinfo, cnev, cnsub, cJ, cGi, crho)
    counts[4] += 1
    project_stuck(x, slot, mode, X, Wm, cGi, lay, Fw)
    for i in range(n2):
        y[i] = x[i]
    nev = cnev[slot]
    for e in range(nev):
        typ = cinfo[slot, e, 1]
        etol[e] = tol_e[0] if typ == 0 else tol_e[m + cinfo[slot, e, 0]]
        fa[e] = _dot(cR, slot, e, x)
        armed[e] = fa[e] > etol[e]
    ts[0] = t
    for i in range(ny):
        ys[0, i] = y[i]
    for j in range(mm):
        ms[0, j] = mode[j]
    nrow = 1
    kg = 0
    n_events = 0
    n_steps = 0
    n_rej = 0
    nfev = 0
    chatter = 0
    t_last_event = -np.inf
    h_abs = -1.0  # select the initial step at every (re)start
    while True:
        # ---- (re)start in the current mode: f(t, y), initial step (scipy select_initial_step)
        _rhs_num(t, y, slot, X, cAcc, cF, cd, lay, mode, ekind, edata, edelays, x, zin,
                 Kst, 0)
        nfev += 1
        if h_abs <= 0.0:
            d0 = 0.0
            d1 = 0.0
            for i in range(n2):
                sc = atol + abs(y[i]) * rtol
                d0 += (y[i] / sc) ** 2
                d1 += (Kst[0, i] / sc) ** 2
            d0 = math.sqrt(d0 / n2)
            d1 = math.sqrt(d1 / n2)
            h0 = initial_step_h0(d0, d1, t1 - t)
            for i in range(ny):
                ytmp[i] = y[i] + h0 * Kst[0, i]
            _rhs_num(t + h0, ytmp, slot, X, cAcc, cF, cd, lay, mode, ekind, edata, edelays,
                     x, zin, Kst, 1)
            nfev += 1
            d2 = 0.0
            for i in range(n2):
                sc = atol + abs(y[i]) * rtol
                d2 += ((Kst[1, i] - Kst[0, i]) / sc) ** 2
            d2 = math.sqrt(d2 / n2) / h0
            h_abs = initial_step(h0, d1, d2, 7, t1 - t, max_step)  # DOP853: error order 7
        event = False
        while t < t1:
            if n_steps >= max_steps:
                status = MAX_STEPS
                break
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if h_abs > max_step:
                h_abs = max_step
            elif h_abs < min_step:
                h_abs = min_step
            rejected = False
            while True:
                if h_abs < min_step:
                    status = STEP_TOO_SMALL
                    break
                t_new = min(t + h_abs, t1)
                h = t_new - t
                h_abs = h
                for s in range(1, nst):
                    for i in range(ny):
                        acc = 0.0
                        for j in range(s):
                            acc += RA[s, j] * Kst[j, i]
                        ytmp[i] = y[i] + h * acc
                    _rhs_num(t + RC[s] * h, ytmp, slot, X, cAcc, cF, cd, lay, mode, ekind,
                             edata, edelays, x, zin, Kst, s)
                for i in range(ny):
                    acc = 0.0
                    for j in range(nst):
                        acc += RB[j] * Kst[j, i]
                    ynew[i] = y[i] + h * acc
                _rhs_num(t + h, ynew, slot, X, cAcc, cF, cd, lay, mode, ekind, edata,
                         edelays, x, zin, Kst, nst)
                nfev += nst
                # scipy DOP853._estimate_error_norm (mechanical state only)
                e5 = 0.0
                e3 = 0.0
                for i in range(n2):
                    sc = atol + max(abs(y[i]), abs(ynew[i])) * rtol
                    a5 = 0.0
                    a3 = 0.0
                    for j in range(nst + 1):
                        a5 += RE5[j] * Kst[j, i]
                        a3 += RE3[j] * Kst[j, i]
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
                n_rej += 1
            if status != SUCCESS:
                break
            n_steps += 1
            # dense output (scipy DOP853._dense_output_impl)
            for s in range(nst + 1, RA.shape[0]):
                for i in range(ny):
                    acc = 0.0
                    for j in range(s):
                        acc += RA[s, j] * Kst[j, i]
                    ytmp[i] = y[i] + h * acc
                _rhs_num(t + RC[s] * h, ytmp, slot, X, cAcc, cF, cd, lay, mode, ekind,
                         edata, edelays, x, zin, Kst, s)
            nfev += RA.shape[0] - nst - 1
            for i in range(ny):
                dy = ynew[i] - y[i]
                Fd[0, i] = dy
                Fd[1, i] = h * Kst[0, i] - dy
                Fd[2, i] = 2.0 * dy - h * (Kst[nst, i] + Kst[0, i])
                for rr in range(4):
                    acc = 0.0
                    for j in range(RA.shape[0]):
                        acc += RD[rr, j] * Kst[j, i]
                    Fd[3 + rr, i] = h * acc
            # events: sample every function at 8 points of the step
            sig = -1.0
            for e in range(nev):
                smp[e, 0] = fa[e]
            for q_ in range(1, 9):
                sq = q_ / 8.0
                if q_ == 8:
                    for i in range(ny):
                        wtmp[i] = ynew[i]
                else:
                    _dense_eval(Fd, y, sq, wtmp)
                for e in range(nev):
                    smp[e, q_] = _event_value_num(t + sq * h, wtmp, slot, e, cR, n, ekind,
                                                  edata, edelays, x, zin)
            for e in range(nev):
                arm_e = armed[e]
                found_e = False
                for q_ in range(1, 9):
                    if arm_e:
                        hit = smp[e, q_] <= 0.0
                        shift = 0.0
                    else:
                        hit = smp[e, q_] <= -etol[e]
                        shift = etol[e]
                        if smp[e, q_] > etol[e]:
                            arm_e = True  # armed from this sample on
                    if hit:
                        lo = (q_ - 1) / 8.0
                        rt = _root_num(Fd, y, t, h, slot, e, cR, n, ekind, edata, edelays, x,
                                       zin, wtmp, shift, lo, q_ / 8.0, smp[e, q_ - 1] + shift,
                                       smp[e, q_] + shift)
                        if sig < 0.0 or rt < sig:
                            sig = rt
                        found_e = True
                        break
                if not found_e and arm_e:
                    # a sampled minimum close to zero: golden-section search for a dip below
                    qm = 1
                    for q_ in range(1, 8):
                        if smp[e, q_] < smp[e, qm]:
                            qm = q_
                    scale = 0.0
                    for q_ in range(9):
                        scale = max(scale, abs(smp[e, q_]))
                    if smp[e, qm] < smp[e, qm - 1] and smp[e, qm] < smp[e, qm + 1] \
                            and smp[e, qm] < 1e-2 * scale:
                        a_ = (qm - 1) / 8.0
                        b_ = (qm + 1) / 8.0
                        gr = 0.6180339887498949
                        c_ = b_ - gr * (b_ - a_)
                        d_ = a_ + gr * (b_ - a_)
                        fmin = smp[e, qm]
                        smin = qm / 8.0
                        for _ in range(60):
                            _dense_eval(Fd, y, c_, wtmp)
                            fc = _event_value_num(t + c_ * h, wtmp, slot, e, cR, n, ekind,
                                                  edata, edelays, x, zin)
                            _dense_eval(Fd, y, d_, wtmp)
                            fd_ = _event_value_num(t + d_ * h, wtmp, slot, e, cR, n, ekind,
                                                   edata, edelays, x, zin)
                            if fc < fd_:
                                b_ = d_
                                if fc < fmin:
                                    fmin = fc
                                    smin = c_
                            else:
                                a_ = c_
                                if fd_ < fmin:
                                    fmin = fd_
                                    smin = d_
                            if fmin <= 0.0 or (b_ - a_) * h < 1e-12:
                                break
                            c_ = b_ - gr * (b_ - a_)
                            d_ = a_ + gr * (b_ - a_)
                        if fmin <= 0.0:
                            lo = (qm - 1) / 8.0
                            rt = _root_num(Fd, y, t, h, slot, e, cR, n, ekind, edata, edelays,
                                           x, zin, wtmp, 0.0, lo, smin, smp[e, qm - 1], fmin)
                            if sig < 0.0 or rt < sig:
                                sig = rt
            te = t_new
            if sig >= 0.0:
                te = min(t + sig * h, t_new)
            # output rows up to te
            while kg < nint:
                tg = _gridtime(kg + 1, nint, t0, t1, dt_out)
                if tg > te:
                    break
                if nrow + 4 >= cap:
                    cap *= 2
                    ts, ys, ms, isev = _grow_rows(ts, ys, ms, isev, nrow, cap)
                if tg >= t_new:
                    for i in range(ny):
                        ys[nrow, i] = ynew[i]
                else:
                    _dense_eval(Fd, y, (tg - t) / h, wtmp)
                    for i in range(ny):
                        ys[nrow, i] = wtmp[i]
                ts[nrow] = tg
                for j in range(mm):
                    ms[nrow, j] = mode[j]
                isev[nrow] = False
                nrow += 1
                kg += 1
            if sig < 0.0:
                t = t_new
                for i in range(ny):
                    y[i] = ynew[i]
                    Kst[0, i] = Kst[nst, i]
                for e in range(nev):
                    fa[e] = smp[e, 8]
                    for q_ in range(1, 9):
                        if smp[e, q_] > etol[e]:
                            armed[e] = True
                if any_stuck(mode, m):
                    # back onto g_S = 0, and f(t, y) again for the next step
                    _fill_x(1, t, y, n, A0, ekind, edata, edelays, zin, x)
                    project_stuck(x, slot, mode, X, Wm, cGi, lay, Fw)
                    for i in range(n2):
                        y[i] = x[i]
                    _rhs_num(t, y, slot, X, cAcc, cF, cd, lay, mode, ekind, edata, edelays,
                             x, zin, Kst, 0)
                    nfev += 1
                continue
            # ---- an event at te
            event = True
            if te >= t_new:
                for i in range(ny):
                    wtmp[i] = ynew[i]
            else:
                _dense_eval(Fd, y, sig, wtmp)
            tstep = t
            hstep = h
            for i in range(ny):
                ystart[i] = y[i]
            t = te
            for i in range(ny):
                y[i] = wtmp[i]
            break
        if status != SUCCESS or not event:
            break
        # mode selection at t (y: the state there)
        # which functions fire together: as in `solve_expm` (an armed one within its tolerance,
        # or crossing zero within 1e-11 s on this step's dense output)
        s2 = min(1.0, (t + 1e-11 - tstep) / hstep)
        _dense_eval(Fd, ystart, s2, wtmp)
        for j in range(m):
            fired[j] = FIRED_NONE
        for e in range(nev):
            v2 = _event_value_num(tstep + s2 * hstep, wtmp, slot, e, cR, n, ekind, edata,
                                  edelays, x, zin)
            _fill_x(1, t, y, n, A0, ekind, edata, edelays, zin, x)
            v = _dot(cR, slot, e, x)
            fire = False
            if armed[e] or v > etol[e]:
                fire = v <= etol[e] or v2 <= 0.0
            else:
                fire = v <= -etol[e]
            if fire:
                j = cinfo[slot, e, 0]
                typ = cinfo[slot, e, 1]
                fired[j] = FIRED_ZERO if typ == 0 else (FIRED_UP if typ > 0 else FIRED_DOWN)
        _fill_x(1, t, y, n, A0, ekind, edata, edelays, zin, x)
        if nrow + 4 >= cap:
            cap *= 2
            ts, ys, ms, isev = _grow_rows(ts, ys, ms, isev, nrow, cap)
        ts[nrow] = t
        for i in range(ny):
            ys[nrow, i] = y[i]
        for j in range(mm):
            ms[nrow, j] = mode[j]
        isev[nrow] = True
        nrow += 1
        select_modes(x, mode, fired, X, G, fs, fk, lay, mode_new, fbw, ibw, Gw, Fw)
        counts[6] += 1
        if t - t_last_event <= chatter_window * max(1.0, abs(t)):
            chatter += 1
        else:
            chatter = 0
        t_last_event = t
        if chatter >= max_chatter:
            status = CHATTERING
            break
        nsw, n_events, ecap, ev_t, ev_j, ev_k = _commit_switches(
            t, mode, mode_new, m, max_events, n_events, ecap, ev_t, ev_j, ev_k, counts)
        if nsw < 0:
            status = MAX_EVENTS
            break
        if nsw > 0:
            slot, found = find_slot(mode_code(mode, m), keys, nextslot)
            if not found:
                build_mode(mode, X, Wm, G, fs, fk, lay, A0, dt_out, 0, slot,
                           cA, cEJ, cY, cF, cAcc, cR, cdR, cinfo, cnev, cnsub, cJ, cGi, crho)
                counts[4] += 1
            project_stuck(x, slot, mode, X, Wm, cGi, lay, Fw)
            for i in range(n2):
                y[i] = x[i]
            ts[nrow] = t
            for i in range(ny):
                ys[nrow, i] = y[i]
            for j in range(mm):
                ms[nrow, j] = mode[j]
            isev[nrow] = True
            nrow += 1
        else:
            nrow -= 1
            isev[nrow] = False
        nev = cnev[slot]
        for e in range(nev):
            typ = cinfo[slot, e, 1]
            etol[e] = tol_e[0] if typ == 0 else tol_e[m + cinfo[slot, e, 0]]
            fa[e] = _dot(cR, slot, e, x)
            armed[e] = fa[e] > etol[e]
        if t >= t1:
            break
    return ExactRun(ts[:nrow], ys[:nrow], ms[:nrow, :m], isev[:nrow], ev_t[:n_events],
                    ev_j[:n_events], ev_k[:n_events], n_steps, n_rej, nfev, status, t)


@njit(cache=True)
def any_stuck(mode, m):
    for j in range(m):
        if mode[j] == 0:
            return True
    return False
