"""Compiled Runge-Kutta kernels (numba, ``cache=True``): right-hand side, step control, driver.

Nothing here calls back into Python. A kernel sees the model only through a `KernelModel`
(``contracts.py``: every linear quantity the right-hand side needs is a row of ``km.L`` applied
to ``z = [q, v, u, u', u'']``; one dense map instead of many small matrix loops: a 2-DOF
right-hand side costs ~40 ns instead of ~180 ns, measured) and the input through a
`KernelInput`; ``tpar`` holds the treatment's parameters (``[C, stick_level]`` or ``[eta]``).

State ``y = [q, v]`` (2n). `powers` gives, at a state the RHS just evaluated, ``P_in`` (work
rate of the track on the structure, ``sum_e F_e beta_e . u'``), ``P_fric`` (``sum_j Ff_j
vrel_j``) and ``P_visc`` (``sum_d c_d vrel_d^2``); `work_integrals` integrates them
over each accepted step with the step's own stages and weights -- on demand, outside the timed
solve -- so that ``E(t) - E(0) = W_in - W_fric - W_visc`` can be checked.

The treatment is a compile-time constant of the solvers (`rk_solve_regularized`,
`rk_solve_karnopp`): measured, a runtime branch on it costs 30%. The sizes are run-time values,
so one compiled signature serves every structure (sizes as compile-time constants ran the seed's
tanh case 11% faster but compiled 15-30 s for every new shape). Each solver inlines `rhs` at
one call only, the stage loop's; everything outside the step loop (first derivative, initial
step, `evaluate_rows`, `work_integrals`) calls one shared out-of-line copy, `rhs_any`, with the
treatment a run-time value. numba's inliner deep-copies the callee's IR at every inlined call,
so the five solvers with six inlined copies each and their ten rows and works kernels compiled
for 413 s; now 171 s, at the same speed (the seed's Karnopp 9 % faster, the 6-DOF vehicle's
within 2 %) and bit-identical results.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..codes import MAX_STEPS, STEP_TOO_SMALL, SUCCESS
from ._box import box_solve
from ._inputs import input_eval
from ._laws import learned_magnitude, relative_displacement, stribeck_drop
from .contracts import RKRun, Rows

REGULARIZED = 0  # compile-time treatment codes of the RK specializations below
KARNOPP = 1
#: the same with load-dependent friction limits (a separate specialization: the scaling code,
#: even never taken, slowed the constant-limit kernels' hot loop by half)
REGULARIZED_LOADED = 2
KARNOPP_LOADED = 3
#: the dynamic models (LuGre, Dahl: ``tpar[3]`` 0 or 1, a run-time choice -- one compile for
#: both): one internal state per friction element after the 2n mechanical ones
DYNAMIC = 4

SAFETY = 0.9  # scipy.integrate._ivp.rk: the same three constants, so the steps are the same
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


@njit(cache=True)
def make_work(km):
    L = km.L
    m = max(km.m, 1)
    return (np.zeros(L.shape[1]), np.zeros(L.shape[0]), np.zeros(m),
            np.zeros((5, m)), np.zeros((4, m), np.int64), np.zeros((m, m)))


@njit(cache=True, inline="always")
def _row(L, k, z):
    s = 0.0
    for j in range(z.size):
        s += L[k, j] * z[j]
    return s


@njit(cache=True, inline="always")
def _normal(Nr, n0, j, z):
    """Load-dependent element j's normal force ``max(0, n0 + Nr . z)``."""
    return max(n0[j] + _row(Nr, j, z), 0.0)


@njit(cache=True)
def _slip(fk, fs, sl, j, v, L, n, r, z):
    """Element j's slip force (per unit normal force for a load-dependent one; without its
    viscous term) at relative velocity v, signed: Coulomb's ``fk sign(v)``, Stribeck's
    ``sign(v) (fk + (fs - fk) exp(-|v/vs|^delta))``, or a learned law's network (``sl``: the
    slip-law table, `System._slip_table`)."""
    if sl[3, j] > 0:  # a learned law, s = sign(v) (`_laws.learned_magnitude`)
        s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        xr = relative_displacement(L, n + j, n, r, z) if sl[7, j] > 0.0 else 0.0
        return s * learned_magnitude(sl, j, abs(v), s, xr)
    mag = fk[j] + stribeck_drop(sl, j, abs(v), fs[j], fk[j])
    return mag if v > 0.0 else -mag


@njit(cache=True)
def _dynamic_forces(tpar, y, n, m, rv, fs, fk, sl, F, fb):
    """The dynamic models' friction forces ``F`` and the rates of their internal states
    (into ``fb[4]``; the states are ``y[2n:]``): LuGre (``tpar[3] == 0``: bristle deflections)
    or Dahl (forces). Out of line, so that `rhs`, inlined at every stage, stays small (inlined
    it doubled the RK kernels' compile time)."""
    s0 = tpar[0]
    if tpar[3] == 0.0:
        s1 = tpar[1]
        for j in range(m):
            g = rv[n + j]
            vs = sl[0, j] if sl[0, j] > 0.0 else tpar[2]
            cur = fk[j] + (fs[j] - fk[j]) * math.exp(-(abs(g) / vs) ** sl[1, j])
            zj = y[2 * n + j]
            dz = g - s0 * abs(g) * zj / cur
            fb[4, j] = dz
            F[j] = s0 * zj + s1 * dz + sl[2, j] * g
        return
    al = tpar[1]
    for j in range(m):
        g = rv[n + j]
        fj = y[2 * n + j]
        sg = 1.0 if g > 0.0 else (-1.0 if g < 0.0 else 0.0)
        w = max(1.0 - fj * sg / fk[j], 0.0)
        fb[4, j] = s0 * g * (w if al == 1.0 else w ** al)
        F[j] = fj + sl[2, j] * g


@njit(cache=True, inline="always")
def rhs(t, y, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef, edelays, tcode, tpar,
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
    input_eval(eom, eOm, eknots, ecoef, edelays, t, z, 2 * n)
    nz = 2 * n + 2 * r  # acceleration and velocity rows do not depend on u''
    for r_ in range(n + m):
        s = 0.0
        for j in range(nz):
            s += L[r_, j] * z[j]
        rv[r_] = s
    # constant limits are fk, fs; a load-dependent element's scale with its normal force,
    # and a Stribeck element's slip force falls from fs to fk with its speed (only in the
    # _LOADED specializations, the general ones)
    loaded = tcode == REGULARIZED_LOADED or tcode == KARNOPP_LOADED
    if tcode == REGULARIZED or tcode == REGULARIZED_LOADED:
        C = tpar[0]
        for j in range(m):
            g = rv[n + j]
            if loaded:
                F[j] = _slip(fk, fs, sl, j, g, L, n, r, z) * math.tanh(C * abs(g))
                if ld[j] != 0:
                    F[j] *= _normal(Nr, n0, j, z)
                F[j] += sl[2, j] * g
            else:
                F[j] = fk[j] * math.tanh(C * g)
    elif tcode == DYNAMIC:
        _dynamic_forces(tpar, y, n, m, rv, fs, fk, sl, F, fb)
    else:  # KARNOPP: slip outside the band, consistent stick forces inside (box problem)
        eta = tpar[0]
        ns = 0
        for j in range(m):
            g = rv[n + j]
            if abs(g) < eta:
                ib[0, ns] = j
                ns += 1
                F[j] = 0.0
            elif loaded:
                F[j] = _slip(fk, fs, sl, j, g, L, n, r, z)
                if ld[j] != 0:
                    F[j] *= _normal(Nr, n0, j, z)
                F[j] += sl[2, j] * g
            else:
                F[j] = fk[j] if g > 0.0 else -fk[j]
        if ns > 0:
            for a_ in range(ns):
                j = ib[0, a_]
                c = _row(L, n + m + j, z)  # relative acceleration without friction
                for i in range(m):
                    c -= G[j, i] * F[i]  # ... minus that of the slip forces (F = 0 on S)
                # in the outer half of the band the stick force draws the relative velocity
                # back to the inner half at the rate tpar[1] (`rk.KARNOPP_RELAX`): a velocity
                # held at the band's edge, where it entered, crosses it by rounding every step
                g = rv[n + j]
                x_ = abs(g) - 0.5 * eta
                if x_ > 0.0:
                    c += tpar[1] * (x_ if g > 0.0 else -x_)
                fb[0, a_] = c
                fb[1, a_] = fs[j] * _normal(Nr, n0, j, z) if loaded and ld[j] != 0 else fs[j]
            box_solve(G, ns, fb, ib, Gw)
            for a_ in range(ns):
                F[ib[0, a_]] = fb[2, a_]
    for i in range(n):
        s = rv[i]
        for j in range(m):
            s -= Wm[i, j] * F[j]
        out[k, i] = y[n + i]
        out[k, n + i] = s
    if tcode == DYNAMIC:
        for j in range(m):
            out[k, 2 * n + j] = fb[4, j]


@njit(cache=True, _nrt=False)
def rhs_any(t, y, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef, edelays, tcode,
            tpar, z, rv, F, fb, ib, Gw, out, k):
    """`rhs` out of line, for every treatment (``tcode`` a run-time value): the calls outside
    the step loop (first derivative, initial-step probe, rows, work integrals) share this one
    compiled copy. Each inlined copy of `rhs` costs ~10 s of numba's compile (its inliner
    deep-copies the callee's IR); a solver inlines it only at its one call in the step loop."""
    rhs(t, y, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef, edelays, tcode,
        tpar, z, rv, F, fb, ib, Gw, out, k)


@njit(cache=True)
def powers(km, z, rv, F):
    """Powers (W) at the state `rhs` just evaluated: track input ``sum_e F_e beta_e . u'``,
    friction ``sum_j Ff_j vrel_j`` and viscous ``sum_d c_d vrel_d^2``."""
    L = km.L
    cd = km.cd
    n = km.n
    m = km.m
    p = km.p
    md = km.md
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
def _rk_solve(km, exc, tcode, tpar, A, B, C, E, error_order, t0, t1, y0,
              rtol, atol, first_step, max_step, max_steps, record):
    """Adaptive explicit RK with scipy's ``RungeKutta`` step control, step for step.

    Same error norm (RMS of ``h E.K / (atol_i + rtol max(|y|, |y_new|))``), same initial step
    (``select_initial_step``, Hairer-Norsett-Wanner II.4), same factor rules (SAFETY 0.9,
    MIN_FACTOR 0.2, MAX_FACTOR 10, no growth right after a rejection), same minimum step
    (``10 * spacing(t)``). ``first_step <= 0`` selects the initial step automatically.
    ``atol`` holds one absolute tolerance per state component (``y0.size``). ``A`` and ``C``
    have one more row and node than ``B`` has weights: the new state as the last stage
    (``A[ns] = B``, ``C[ns] = 1``).

    Returns an `RKRun`: accepted times (N,), states (N, 2n), counters and a status code
    (``stickslip.codes``). The step sizes are not stored:
    ``h = t_new - t`` exactly, so ``np.diff(ts)`` gives them bit for bit. With ``record``
    False only the first and last rows are kept.
    """
    L, Wm, G, fs, fk = km.L, km.Wm, km.G, km.fs, km.fk
    Nr, n0, ld = km.Nr, km.n0, km.ld
    sl = km.sl
    eom, eOm, eknots, ecoef, edelays = exc.om, exc.Om, exc.knots, exc.coef, exc.delays
    z, rv, F, fb, ib, Gw = make_work(km)
    n = km.n
    m = km.m
    r = km.r
    ns = B.size
    ny = y0.size  # 2n, plus one internal state per element for LuGre and Dahl
    Kst = np.empty((ns + 1, ny))  # stages; row 0 holds f(t, y), row ns f(t + h, y_new) (FSAL)
    ytmp = np.empty(ny)
    ynew = np.empty(ny)
    err = np.empty(ny)
    y = y0.copy()
    rhs_any(t0, y, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef, edelays, tcode,
            tpar, z, rv, F, fb, ib, Gw, Kst, 0)
    nfev = 1
    if first_step > 0.0:
        h_abs = first_step
    else:
        # select_initial_step (scipy.integrate._ivp.common)
        interval = abs(t1 - t0)
        for i in range(ny):
            err[i] = y[i] / (atol[i] + abs(y[i]) * rtol)
        d0 = _rms(err)
        for i in range(ny):
            err[i] = Kst[0, i] / (atol[i] + abs(y[i]) * rtol)
        d1 = _rms(err)
        h0 = initial_step_h0(d0, d1, interval)
        for i in range(ny):
            ytmp[i] = y[i] + h0 * Kst[0, i]
        rhs_any(t0 + h0, ytmp, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef,
                edelays, tcode, tpar, z, rv, F, fb, ib, Gw, Kst, ns)
        nfev += 1
        for i in range(ny):
            err[i] = (Kst[ns, i] - Kst[0, i]) / (atol[i] + abs(y[i]) * rtol)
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
    status = SUCCESS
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
            t_new = t + h_abs
            if t_new > t1:
                t_new = t1
            h = t_new - t
            h_abs = abs(h)
            # one RK step (scipy.integrate._ivp.rk.rk_step). The tableau is extended by the new
            # state as stage ns (row ``A[ns] = B``, ``C[ns] = 1``: FSAL), so one call of rhs --
            # one inlined copy -- serves every stage; ynew holds the stage, at the end the step
            for s in range(1, ns + 1):
                for i in range(ny):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * Kst[j, i]
                    ynew[i] = y[i] + h * acc
                rhs(t + C[s] * h, ynew, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots,
                    ecoef, edelays, tcode, tpar, z, rv, F, fb, ib, Gw, Kst, s)
            nfev += ns
            for i in range(ny):
                acc = 0.0
                for j in range(ns + 1):
                    acc += E[j] * Kst[j, i]
                err[i] = acc * h / (atol[i] + max(abs(y[i]), abs(ynew[i])) * rtol)
            error_norm = _rms(err)
            h_abs *= step_factor(error_norm, exponent, rejected)
            if error_norm < 1.0:
                break
            rejected = True
            n_rej += 1
        if status != SUCCESS:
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
    return RKRun(ts[:nrow], ys[:nrow], n_steps, n_rej, nfev, status)


@njit(cache=True)
def rk_solve_regularized(km, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                         rtol, atol, first_step, max_step, max_steps, record):
    """`_rk_solve` specialized for the tanh law (a constant ``tcode`` prunes the other branch;
    a runtime branch on the treatment in the hot loop costs ~30%, measured)."""
    return _rk_solve(km, exc, REGULARIZED, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)


@njit(cache=True)
def rk_solve_karnopp(km, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record):
    """`_rk_solve` specialized for the Karnopp switch model."""
    return _rk_solve(km, exc, KARNOPP, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)


@njit(cache=True)
def evaluate_rows(km, exc, tcode, tpar, ts, ys):
    """Track input, accelerations, relative velocities and friction forces at the recorded
    states of a run of treatment ``tcode``: ``(u, du, acc, vrel, Ff)``, time-major. The
    friction law depends on ``(t, y)`` only, so these are exactly the values the integrator
    used (`rhs_any` and the solver's inlined `rhs` do the same arithmetic)."""
    L, Wm, G, fs, fk = km.L, km.Wm, km.G, km.fs, km.fk
    Nr, n0, ld = km.Nr, km.n0, km.ld
    sl = km.sl
    eom, eOm, eknots, ecoef, edelays = exc.om, exc.Om, exc.knots, exc.coef, exc.delays
    z, rv, F, fb, ib, Gw = make_work(km)
    N = ts.size
    n, m, r = km.n, km.m, km.r
    ny = ys.shape[1]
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
        rhs_any(ts[k], y, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots, ecoef, edelays,
                tcode, tpar, z, rv, F, fb, ib, Gw, dy, 0)
        for i in range(r):
            u[k, i] = z[2 * n + i]
            du[k, i] = z[2 * n + r + i]
        for i in range(n):
            acc[k, i] = dy[0, n + i]
        for j in range(m):
            vrel[k, j] = rv[n + j]
            Ff[k, j] = F[j]
    return Rows(u, du, acc, vrel, Ff)


@njit(cache=True)
def work_integrals(km, exc, tcode, tpar, A, B, C, ts, ys, hs):
    """Cumulative works (N, 3: track input, friction, viscous) of a run of treatment ``tcode``.

    Re-evaluates each accepted step's stages (``A``, ``C`` of the tableau that made it: same
    arithmetic, so the same values) and weights the powers by ``B``, the quadrature consistent
    with the integration -- computed on demand, outside the timed solve.
    """
    L, Wm, G, fs, fk = km.L, km.Wm, km.G, km.fs, km.fk
    Nr, n0, ld = km.Nr, km.n0, km.ld
    sl = km.sl
    eom, eOm, eknots, ecoef, edelays = exc.om, exc.Om, exc.knots, exc.coef, exc.delays
    z, rv, F, fb, ib, Gw = make_work(km)
    N = ts.size
    n, m, r = km.n, km.m, km.r
    ny = ys.shape[1]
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
            rhs_any(ts[k] + C[s] * h, ytmp, n, m, r, L, Wm, G, fs, fk, Nr, n0, ld, sl, eom, eOm, eknots,
                    ecoef, edelays, tcode, tpar, z, rv, F, fb, ib, Gw, Kst, s)
            p = powers(km, z, rv, F)
            for c_ in range(3):
                Pst[s, c_] = p[c_]
        for c_ in range(3):
            a_ = 0.0
            for j in range(ns):
                a_ += B[j] * Pst[j, c_]
            works[k + 1, c_] += h * a_
    return works






@njit(cache=True)
def rk_solve_regularized_loaded(km, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                                rtol, atol, first_step, max_step, max_steps, record):
    """`rk_solve_regularized` with load-dependent friction limits."""
    return _rk_solve(km, exc, REGULARIZED_LOADED, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)


@njit(cache=True)
def rk_solve_karnopp_loaded(km, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                            rtol, atol, first_step, max_step, max_steps, record):
    """`rk_solve_karnopp` with load-dependent friction limits."""
    return _rk_solve(km, exc, KARNOPP_LOADED, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)






@njit(cache=True)
def rk_solve_dynamic(km, exc, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record):
    """`_rk_solve` for the dynamic models (``tpar``: LuGre ``sigma0, sigma1, default Stribeck
    velocity, 0``; Dahl ``sigma0, alpha, 0, 1``; ``y0``: 2n mechanical states, then the m
    internal ones)."""
    return _rk_solve(km, exc, DYNAMIC, tpar, A, B, C, E, error_order, t0, t1, y0,
                     rtol, atol, first_step, max_step, max_steps, record)

