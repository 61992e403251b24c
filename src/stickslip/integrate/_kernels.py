"""Compiled kernels (numba, ``cache=True``): inputs, friction forces, right-hand side, RK driver.

Nothing here calls back into Python. A kernel sees the model only through arrays:

``ka`` (from ``System.kernel_arrays()``) = ``(L, Wm, G, fs, fk, cd, lay)``: every linear
quantity the right-hand side needs is a row of ``L`` applied to ``z = [q, v, u, u', u'']`` (see
that method for the row layout); ``Wm = M^-1 Wf``; ``G`` the Delassus matrix; ``lay = [n, m, r,
p, md]``. (One dense map instead of many small matrix loops: a 2-DOF right-hand side costs
~40 ns instead of ~180 ns, measured.)

``exc`` = ``(kind, data, delays)`` (see ``excitation.py``); ``tcode``/``tpar``: treatment code
(``friction.REGULARIZED``/``KARNOPP``) and its parameters (``[C, stick_level]`` or ``[eta]``).

State ``y = [q, v]`` (2n). `powers` gives, at a state the RHS just evaluated, ``P_in`` (work
rate of the track on the structure, ``sum_e F_e beta_e . u'``), ``P_fric`` (``sum_j Ff_j
vrel_j``) and ``P_visc`` (``sum_d c_d vrel_d^2``); the `work_integrals_*` kernels integrate them
over each accepted step with the step's own stages and weights -- on demand, outside the timed
solve -- so that ``E(t) - E(0) = W_in - W_fric - W_visc`` can be checked (DESIGN.md §4).

The treatment and the sizes are compile-time constants of the solvers (`rk_solve_regularized`,
`rk_solve_karnopp`; ``dims``): measured, runtime branches and sizes cost 30% and 15%.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

REGULARIZED = 0
KARNOPP = 1

STATUS_SUCCESS = 0
STATUS_MAX_STEPS = 1
STATUS_STEP_TOO_SMALL = 2

SAFETY = 0.9  # scipy.integrate._ivp.rk: the same three constants, so the steps are the same
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


@njit(cache=True, inline="always")
def input_eval(kind, data, delays, t, out, off):
    """Track input of every channel at time t, ``u_i = x(t - delays_i)``, and its derivatives,
    written to ``out[off + i]``, ``out[off + r + i]``, ``out[off + 2r + i]``."""
    r = delays.size
    for i in range(r):
        tt = t - delays[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        if kind == 0:  # sum of harmonics: rows [amplitude, omega, phase]
            for h in range(data.shape[0]):
                a = data[h, 0]
                w = data[h, 1]
                arg = w * tt + data[h, 2]
                sn = math.sin(arg)
                s0 += a * sn
                s1 += a * w * math.cos(arg)
                s2 -= a * w * w * sn
        else:  # cubic spline: rows [t_k, a0, a1, a2, a3]
            nk = data.shape[0]
            if tt < data[0, 0]:  # before the first sample: hold it (at t[0] the spline runs)
                s0 = data[0, 1]
            elif tt >= data[nk - 1, 0]:
                s0 = data[nk - 1, 1]
            else:
                k = np.searchsorted(data[:, 0], tt, side="right") - 1
                d = tt - data[k, 0]
                a0, a1, a2, a3 = data[k, 1], data[k, 2], data[k, 3], data[k, 4]
                s0 = a0 + d * (a1 + d * (a2 + d * a3))
                s1 = a1 + d * (2.0 * a2 + 3.0 * d * a3)
                s2 = 2.0 * a2 + 6.0 * d * a3
        out[off + i] = s0
        out[off + r + i] = s1
        out[off + 2 * r + i] = s2


@njit(cache=True)
def _solve_dense(A, b, rb, ns):
    """Solve ``A[:ns,:ns] x = b[rb, :ns]`` in place (Gaussian elimination, partial pivoting)."""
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
            tmp = b[rb, k]
            b[rb, k] = b[rb, p]
            b[rb, p] = tmp
        for i in range(k + 1, ns):
            f = A[i, k] / A[k, k]
            for j in range(k, ns):
                A[i, j] -= f * A[k, j]
            b[rb, i] -= f * b[rb, k]
    for k in range(ns - 1, -1, -1):
        s = b[rb, k]
        for j in range(k + 1, ns):
            s -= A[k, j] * b[rb, j]
        b[rb, k] = s / A[k, k]


@njit(cache=True)
def box_solve(G, ns, fb, ib, Gw):
    """Solve the box problem of DESIGN.md §2 for the stuck set ``ib[0, :ns]``.

    The stuck elements are ``S = ib[0, :ns]``, the right-hand sides ``c = fb[0]``, the limits
    ``lim = fb[1]``; the solution is written to ``F = fb[2]`` (2-D work arrays indexed by row,
    so the hot path creates no array views). Find ``F`` (ns) with ``a = c - G_SS F`` such
    that for each j: ``|F_j| < lim_j`` and ``a_j = 0``, or ``F_j = +lim_j`` and ``a_j >= 0``, or ``F_j = -lim_j`` and ``a_j <= 0``.
    ``G_SS`` is symmetric positive definite, so the solution is unique (a strictly convex QP
    over a box). Method: block principal pivoting (Judice & Pires 1994) with Murty's
    least-index rule as the finite fallback; exact up to rounding for any ns.
    Work: ``Gw`` (m,m), ``fb[3]``, ``ib[1]`` (state: -1 lower, 0 free, +1 upper), ``ib[2]``.
    Returns the number of pivoting iterations (``-1`` if it failed to converge).
    """
    if ns == 0:
        return 0
    if ns == 1:
        j = ib[0, 0]
        f = fb[0, 0] / G[j, j]
        fb[2, 0] = min(max(f, -fb[1, 0]), fb[1, 0])
        return 1
    if ns == 2:  # fast path: the unconstrained solution, if it is inside the box, is the answer
        j0 = ib[0, 0]
        j1 = ib[0, 1]
        g00 = G[j0, j0]
        g01 = G[j0, j1]
        g11 = G[j1, j1]
        det = g00 * g11 - g01 * g01
        f0 = (g11 * fb[0, 0] - g01 * fb[0, 1]) / det
        f1 = (g00 * fb[0, 1] - g01 * fb[0, 0]) / det
        if abs(f0) <= fb[1, 0] and abs(f1) <= fb[1, 1]:
            fb[2, 0] = f0
            fb[2, 1] = f1
            return 1
    for i in range(ns):
        ib[1, i] = 0
    best = ns + 1
    backups = 3
    scale = 0.0
    for i in range(ns):
        scale = max(scale, abs(fb[0, i]))
    tol = 1e-13 * (scale + 1e-300)
    for it in range(1, 50 * ns + 100):
        # solve the free block with the bound ones at their limits
        nf = 0
        for i in range(ns):
            if ib[1, i] == 0:
                ib[2, nf] = i
                nf += 1
            else:
                fb[2, i] = ib[1, i] * fb[1, i]
        for a_ in range(nf):
            i = ib[2, a_]
            s = fb[0, i]
            for k in range(ns):
                if ib[1, k] != 0:
                    s -= G[ib[0, i], ib[0, k]] * fb[2, k]
            fb[3, a_] = s
            for b_ in range(nf):
                Gw[a_, b_] = G[ib[0, i], ib[0, ib[2, b_]]]
        _solve_dense(Gw, fb, 3, nf)
        for a_ in range(nf):
            fb[2, ib[2, a_]] = fb[3, a_]
        # infeasibilities
        nbad = 0
        first = -1
        for i in range(ns):
            bad = False
            if ib[1, i] == 0:
                bad = abs(fb[2, i]) > fb[1, i] * (1.0 + 1e-14)
            else:
                a = fb[0, i]
                for k in range(ns):
                    a -= G[ib[0, i], ib[0, k]] * fb[2, k]
                bad = ib[1, i] * a < -tol
            if bad:
                nbad += 1
                if first < 0:
                    first = i
        if nbad == 0:
            return it
        if nbad < best:
            best = nbad
            backups = 3
            flip_all = True
        elif backups > 0:
            backups -= 1
            flip_all = True
        else:
            flip_all = False
        for i in range(ns):
            if not flip_all and i != first:
                continue
            if ib[1, i] == 0:
                if abs(fb[2, i]) > fb[1, i] * (1.0 + 1e-14):
                    ib[1, i] = 1 if fb[2, i] > 0 else -1
            else:
                a = fb[0, i]
                for k in range(ns):
                    a -= G[ib[0, i], ib[0, k]] * fb[2, k]
                if ib[1, i] * a < -tol:
                    ib[1, i] = 0
    return -1


@njit(cache=True)
def make_work(ka, exc):
    L, lay = ka[0], ka[6]
    m = max(lay[1], 1)
    return (np.zeros(L.shape[1]), np.zeros(L.shape[0]), np.zeros(m),
            np.zeros((5, m)), np.zeros((4, m), np.int64), np.zeros((m, m)))


@njit(cache=True, inline="always")
def _row(L, k, z):
    s = 0.0
    for j in range(z.size):
        s += L[k, j] * z[j]
    return s


@njit(cache=True, inline="always")
def rhs(t, y, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, tcode, tpar,
        z, rv, F, fb, ib, Gw, out, k):
    """``out[k, :] = f(t, y)`` for treatment ``tcode``. Leaves ``z = [q, v, u, u', u'']`` in ``z``, the friction-free accelerations
    and the relative velocities in ``rv``, the friction forces in ``F``.

    Arrays are passed one by one and outputs written by row index: creating tuples or views in
    the hot path costs atomic reference-count updates (measured: 4x slower steps). The sizes
    ``n`` (DOFs), ``m`` (friction elements), ``r`` (inputs) are arguments so that the solver
    can make them compile-time constants (see `rk_solve_regularized`).
    """
    for i in range(2 * n):
        z[i] = y[i]
    input_eval(ekind, edata, edelays, t, z, 2 * n)
    nz = 2 * n + 2 * r  # acceleration and velocity rows do not depend on u''
    for r_ in range(n + m):
        s = 0.0
        for j in range(nz):
            s += L[r_, j] * z[j]
        rv[r_] = s
    if tcode == REGULARIZED:
        C = tpar[0]
        for j in range(m):
            F[j] = fk[j] * math.tanh(C * rv[n + j])
    else:  # KARNOPP: slip outside the band, consistent stick forces inside (box problem)
        eta = tpar[0]
        ns = 0
        for j in range(m):
            g = rv[n + j]
            if abs(g) < eta:
                ib[0, ns] = j
                ns += 1
                F[j] = 0.0
            else:
                F[j] = fk[j] if g > 0.0 else -fk[j]
        if ns > 0:
            for a_ in range(ns):
                j = ib[0, a_]
                c = _row(L, n + m + j, z)  # relative acceleration without friction
                for i in range(m):
                    c -= G[j, i] * F[i]  # ... minus that of the slip forces (F = 0 on S)
                fb[0, a_] = c
                fb[1, a_] = fs[j]
            box_solve(G, ns, fb, ib, Gw)
            for a_ in range(ns):
                F[ib[0, a_]] = fb[2, a_]
    for i in range(n):
        s = rv[i]
        for j in range(m):
            s -= Wm[i, j] * F[j]
        out[k, i] = y[n + i]
        out[k, n + i] = s


@njit(cache=True)
def powers(L, cd, lay, z, rv, F):
    """Powers (W) at the state `rhs` just evaluated: track input ``sum_e F_e beta_e . u'``,
    friction ``sum_j Ff_j vrel_j`` and viscous ``sum_d c_d vrel_d^2``."""
    n = lay[0]
    m = lay[1]
    p = lay[3]
    md = lay[4]
    p_in = 0.0
    p_fr = 0.0
    for j in range(m):
        p_fr += F[j] * rv[n + j]
        p_in += F[j] * _row(L, n + 2 * m + j, z)
    base = n + 3 * m
    for e in range(p):
        p_in += _row(L, base + e, z) * _row(L, base + p + e, z)
    p_vi = 0.0
    for d in range(md):
        gd = _row(L, base + 2 * p + d, z)
        p_vi += cd[d] * gd * gd
    return p_in, p_fr, p_vi


@njit(cache=True, inline="always")
def initial_step_h0(d0, d1, interval):
    """First guess of scipy's ``select_initial_step`` (Hairer-Norsett-Wanner II.4) from the RMS
    norms of ``y0`` and ``f(t0, y0)`` in units of the tolerance."""
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    return min(h0, interval)


@njit(cache=True, inline="always")
def initial_step(h0, d1, d2, error_order, interval, max_step):
    """scipy's initial step from the guess ``h0`` and the norm ``d2`` of the derivative's change
    over it (``select_initial_step``)."""
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (error_order + 1))
    return min(100 * h0, h1, interval, max_step)


@njit(cache=True, inline="always")
def step_factor(error_norm, exponent, rejected):
    """The factor for the step size after a try with this error norm (scipy's ``RungeKutta``
    rules; the try is accepted iff ``error_norm < 1``): at most MAX_FACTOR, no growth right
    after a rejection, at least MIN_FACTOR on rejection (also for a NaN norm)."""
    if error_norm < 1.0:
        if error_norm == 0.0:
            factor = MAX_FACTOR
        else:
            factor = min(MAX_FACTOR, SAFETY * error_norm ** exponent)
        if rejected:
            factor = min(1.0, factor)
        return factor
    if error_norm != error_norm:  # NaN: shrink as hard as allowed
        return MIN_FACTOR
    return max(MIN_FACTOR, SAFETY * error_norm ** exponent)


@njit(cache=True)
def _rms(x):
    s = 0.0
    for i in range(x.size):
        s += x[i] * x[i]
    return math.sqrt(s / x.size)


@njit(cache=True, inline="always")
def _rk_solve(dims, ka, exc, tcode, tpar, A, B, C, E, error_order, t0, t1, y0,
             rtol, atol, first_step, max_step, max_steps, record):
    """Adaptive explicit RK with scipy's ``RungeKutta`` step control, step for step.

    Same error norm (RMS of ``h E.K / (atol + rtol max(|y|, |y_new|))``), same initial step
    (``select_initial_step``, Hairer-Norsett-Wanner II.4), same factor rules (SAFETY 0.9,
    MIN_FACTOR 0.2, MAX_FACTOR 10, no growth right after a rejection), same minimum step
    (``10 * spacing(t)``). ``first_step <= 0`` selects the initial step automatically.

    Returns ``(ts, ys, counts, status)``: accepted times (N,), states (N, 2n),
    ``counts = [n_steps, n_rejected, nfev]`` and a status code. The step sizes are not stored:
    ``h = t_new - t`` exactly, so ``np.diff(ts)`` gives them bit for bit. With ``record``
    False only the first and last rows are kept.
    """
    L, Wm, G, fs, fk, cd, lay = ka
    ekind, edata, edelays = exc
    z, rv, F, fb, ib, Gw = make_work(ka, exc)
    # sizes as compile-time constants: ``dims`` holds tuples of lengths n, m, r and the number
    # of stages, so each structure gets its own specialization (measured: 15% faster steps)
    n = len(dims[0])
    m = len(dims[1])
    r = len(dims[2])
    ns = len(dims[3])
    ny = 2 * n
    Kst = np.empty((ns + 1, ny))  # stages; row 0 holds f(t, y), row ns f(t + h, y_new) (FSAL)
    ytmp = np.empty(ny)
    ynew = np.empty(ny)
    err = np.empty(ny)
    y = y0.copy()
    rhs(t0, y, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, tcode, tpar,
        z, rv, F, fb, ib, Gw, Kst, 0)
    nfev = 1
    if first_step > 0.0:
        h_abs = first_step
    else:
        # select_initial_step (scipy.integrate._ivp.common)
        interval = abs(t1 - t0)
        for i in range(ny):
            err[i] = y[i] / (atol + abs(y[i]) * rtol)
        d0 = _rms(err)
        for i in range(ny):
            err[i] = Kst[0, i] / (atol + abs(y[i]) * rtol)
        d1 = _rms(err)
        h0 = initial_step_h0(d0, d1, interval)
        for i in range(ny):
            ytmp[i] = y[i] + h0 * Kst[0, i]
        rhs(t0 + h0, ytmp, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, tcode,
            tpar, z, rv, F, fb, ib, Gw, Kst, ns)
        nfev += 1
        for i in range(ny):
            err[i] = (Kst[ns, i] - Kst[0, i]) / (atol + abs(y[i]) * rtol)
        d2 = _rms(err) / h0
        h_abs = initial_step(h0, d1, d2, error_order, interval, max_step)
    exponent = -1.0 / (error_order + 1)

    cap = 1024 if record else 2
    ts = np.empty(cap)
    ys = np.empty((cap, ny))
    ts[0] = t0
    for i in range(ny):
        ys[0, i] = y[i]
    nrow = 1
    t = t0
    n_steps = 0
    n_rej = 0
    status = STATUS_SUCCESS
    while t < t1:
        if n_steps >= max_steps:
            status = STATUS_MAX_STEPS
            break
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                status = STATUS_STEP_TOO_SMALL
                break
            t_new = t + h_abs
            if t_new > t1:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            # one RK step (scipy.integrate._ivp.rk.rk_step)
            for s in range(1, ns):
                for i in range(ny):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * Kst[j, i]
                    ytmp[i] = y[i] + h * acc
                rhs(t + C[s] * h, ytmp, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays,
                    tcode, tpar, z, rv, F, fb, ib, Gw, Kst, s)
            for i in range(ny):
                acc = 0.0
                for j in range(ns):
                    acc += B[j] * Kst[j, i]
                ynew[i] = y[i] + h * acc
            rhs(t + h, ynew, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, tcode,
                tpar, z, rv, F, fb, ib, Gw, Kst, ns)
            nfev += ns
            for i in range(ny):
                acc = 0.0
                for j in range(ns + 1):
                    acc += E[j] * Kst[j, i]
                err[i] = acc * h / (atol + max(abs(y[i]), abs(ynew[i])) * rtol)
            error_norm = _rms(err)
            h_abs *= step_factor(error_norm, exponent, rejected)
            if error_norm < 1.0:
                break
            rejected = True
            n_rej += 1
        if status != STATUS_SUCCESS:
            break
        t = t_new
        for i in range(ny):
            y[i] = ynew[i]
            Kst[0, i] = Kst[ns, i]
        n_steps += 1
        if record:
            if nrow == cap:
                cap *= 2
                ts2 = np.empty(cap)
                ys2 = np.empty((cap, ny))
                ts2[:nrow] = ts[:nrow]
                ys2[:nrow] = ys[:nrow]
                ts, ys = ts2, ys2
            row = nrow
            nrow += 1
        else:
            row = 1
            nrow = 2
        ts[row] = t
        for i in range(ny):
            ys[row, i] = y[i]
    counts = np.array([n_steps, n_rej, nfev], dtype=np.int64)
    return ts[:nrow], ys[:nrow], counts, status


@njit(cache=True)
def rk_solve_regularized(dims, ka, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                         rtol, atol, first_step, max_step, max_steps, record):
    """`_rk_solve` specialized for the tanh law (a constant ``tcode`` prunes the other branch;
    a runtime branch on the treatment in the hot loop costs ~30%, measured)."""
    return _rk_solve(dims, ka, exc, REGULARIZED, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)


@njit(cache=True)
def rk_solve_karnopp(dims, ka, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record):
    """`_rk_solve` specialized for the Karnopp switch model."""
    return _rk_solve(dims, ka, exc, KARNOPP, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)


@njit(cache=True, inline="always")
def _evaluate_rows(ka, exc, tcode, tpar, ts, ys):
    L, Wm, G, fs, fk, cd, lay = ka
    ekind, edata, edelays = exc
    z, rv, F, fb, ib, Gw = make_work(ka, exc)
    N = ts.size
    n, m, r = lay[0], lay[1], lay[2]
    ny = 2 * n
    dy = np.empty((1, ny))
    y = np.empty(ny)
    u = np.empty((N, r))
    du = np.empty((N, r))
    acc = np.empty((N, n))
    vrel = np.empty((N, m))
    Ff = np.empty((N, m))
    for k in range(N):
        for i in range(ny):
            y[i] = ys[k, i]
        rhs(ts[k], y, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays, tcode, tpar,
            z, rv, F, fb, ib, Gw, dy, 0)
        for i in range(r):
            u[k, i] = z[2 * n + i]
            du[k, i] = z[2 * n + r + i]
        for i in range(n):
            acc[k, i] = dy[0, n + i]
        for j in range(m):
            vrel[k, j] = rv[n + j]
            Ff[k, j] = F[j]
    return u, du, acc, vrel, Ff


@njit(cache=True, inline="always")
def _work_integrals(ka, exc, tcode, tpar, A, B, C, ts, ys, hs):
    L, Wm, G, fs, fk, cd, lay = ka
    ekind, edata, edelays = exc
    z, rv, F, fb, ib, Gw = make_work(ka, exc)
    N = ts.size
    n, m, r = lay[0], lay[1], lay[2]
    ny = 2 * n
    ns = B.size
    Kst = np.empty((ns + 1, ny))
    Pst = np.empty((ns + 1, 3))
    y = np.empty(ny)
    ytmp = np.empty(ny)
    works = np.zeros((N, 3))
    for k in range(N - 1):
        h = hs[k + 1]
        for c_ in range(3):
            works[k + 1, c_] = works[k, c_]
        if h != h:  # not a step: no quadrature here
            continue
        for i in range(ny):
            y[i] = ys[k, i]
        for s in range(ns):
            if s == 0:
                for i in range(ny):
                    ytmp[i] = y[i]
            else:
                for i in range(ny):
                    a_ = 0.0
                    for j in range(s):
                        a_ += A[s, j] * Kst[j, i]
                    ytmp[i] = y[i] + h * a_
            rhs(ts[k] + C[s] * h, ytmp, n, m, r, L, Wm, G, fs, fk, cd, lay, ekind, edata, edelays,
                tcode, tpar, z, rv, F, fb, ib, Gw, Kst, s)
            p = powers(L, cd, lay, z, rv, F)
            for c_ in range(3):
                Pst[s, c_] = p[c_]
        for c_ in range(3):
            a_ = 0.0
            for j in range(ns):
                a_ += B[j] * Pst[j, c_]
            works[k + 1, c_] += h * a_
    return works


@njit(cache=True)
def evaluate_rows_regularized(ka, exc, tpar, ts, ys):
    """Track input, accelerations, relative velocities and friction forces at the recorded
    states of a tanh run: ``(u, du, acc, vrel, Ff)``, time-major. The friction law depends on
    ``(t, y)`` only, so these are exactly the values the integrator used."""
    return _evaluate_rows(ka, exc, REGULARIZED, tpar, ts, ys)


@njit(cache=True)
def evaluate_rows_karnopp(ka, exc, tpar, ts, ys):
    """`evaluate_rows_regularized` for a Karnopp run."""
    return _evaluate_rows(ka, exc, KARNOPP, tpar, ts, ys)


@njit(cache=True)
def work_integrals_regularized(ka, exc, tpar, A, B, C, ts, ys, hs):
    """Cumulative works (N, 3: track input, friction, viscous) of a tanh run.

    Re-evaluates each accepted step's stages (``A``, ``C`` of the tableau that made it: same
    arithmetic, so the same values) and weights the powers by ``B``, the quadrature consistent
    with the integration -- computed on demand, outside the timed solve.
    """
    return _work_integrals(ka, exc, REGULARIZED, tpar, A, B, C, ts, ys, hs)


@njit(cache=True)
def work_integrals_karnopp(ka, exc, tpar, A, B, C, ts, ys, hs):
    """`work_integrals_regularized` for a Karnopp run."""
    return _work_integrals(ka, exc, KARNOPP, tpar, A, B, C, ts, ys, hs)
