"""The box problem of the stick forces (``docs/design.md``, "Stick forces"), compiled.

For the set S of stuck friction elements, find forces F with relative accelerations
``a = c - G_SS F`` such that each stuck element either keeps ``a_j = 0`` with ``|F_j| < lim_j``
or sits at a limit ``F_j = +-lim_j`` with ``+-a_j >= 0``. With the Delassus matrix ``G_SS``
positive definite this is a strictly convex QP over a box, with a unique solution.

Dependent friction elements (two in parallel between the same points, or a loop that locks a
motion twice) make ``G_SS`` singular: the relative accelerations are still determined, the
forces are not. Then the problem is solved with ``G_SS + eps W``, ``W = diag(1/lim_j)`` and
``eps`` 1e-12 of the diagonal's scale: among the solutions it picks (to 1e-12) the one with the
smallest ``sum F_j^2 / lim_j`` -- dependent elements share their common force in proportion to
their limits and reach them together (`stickslip.integrate._linalg.weighted_pinv` is the exact
counterpart used for the stick-force rows of a mode).

Compiled without numba's reference counting (``_nrt=False``): the solver allocates nothing and
runs at every Karnopp stage with an element in its band -- each array argument cost an atomic
increment and decrement (Karnopp RK23 on the seed 15 % faster without, the least of 7 runs).
"""

from __future__ import annotations

from numba import njit

from ._linalg import fmax, fmin

#: free blocks whose pivots fall below this ratio are treated as singular (regularized)
RCOND_MIN = 1e-10
REG = 1e-12


@njit(cache=True, _nrt=False)
def _solve_dense(A, b, rb, ns):
    """Solve ``A[:ns,:ns] x = b[rb, :ns]`` in place (Gaussian elimination, partial pivoting).
    Returns the smallest |pivot| over the largest (0 for a singular matrix)."""
    big = 0.0
    small = 1e308
    for k in range(ns):
        p = k
        piv = abs(A[k, k])
        for i in range(k + 1, ns):
            if abs(A[i, k]) > piv:
                piv = abs(A[i, k])
                p = i
        big = fmax(big, piv)
        small = fmin(small, piv)
        if piv == 0.0:
            return 0.0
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
    return small / big if big > 0.0 else 0.0


@njit(cache=True, _nrt=False)
def box_solve(G, ns, fb, ib, Gw):
    """Solve the box problem for the stuck set ``ib[0, :ns]``.

    The stuck elements are ``S = ib[0, :ns]``, the right-hand sides ``c = fb[0]``, the limits
    ``lim = fb[1]`` (>= 0); the solution is written to ``F = fb[2]`` (2-D work arrays indexed by
    row, so the hot path creates no array views). Method: block principal pivoting (Judice &
    Pires 1994) with Murty's least-index rule as the finite fallback; exact up to rounding for
    any ns. A (near-)singular ``G_SS`` is regularized (module docstring). Work: ``Gw`` (m,m),
    ``fb[3]``, ``fb[4]`` (regularization), ``ib[1]`` (state: -1 lower, 0 free, +1 upper),
    ``ib[2]``. Returns the number of pivoting iterations (``-1`` if it failed to converge; the
    forces are then clipped to their limits).
    """
    if ns == 0:
        return 0
    if ns == 1:
        j = ib[0, 0]
        f = fb[0, 0] / G[j, j]
        fb[2, 0] = fmin(fmax(f, -fb[1, 0]), fb[1, 0])
        return 1
    if ns == 2:  # fast path: the unconstrained solution, if it is inside the box, is the answer
        j0 = ib[0, 0]
        j1 = ib[0, 1]
        g00 = G[j0, j0]
        g01 = G[j0, j1]
        g11 = G[j1, j1]
        det = g00 * g11 - g01 * g01
        if det > RCOND_MIN * g00 * g11:
            f0 = (g11 * fb[0, 0] - g01 * fb[0, 1]) / det
            f1 = (g00 * fb[0, 1] - g01 * fb[0, 0]) / det
            if abs(f0) <= fb[1, 0] and abs(f1) <= fb[1, 1]:
                fb[2, 0] = f0
                fb[2, 1] = f1
                return 1
    for i in range(ns):
        fb[4, i] = 0.0
    it = _bpp(G, ns, fb, ib, Gw, RCOND_MIN)
    if it == -2:  # a singular free block: solve the regularized problem instead
        gmax = 0.0
        lmax = 0.0
        for i in range(ns):
            gmax = fmax(gmax, G[ib[0, i], ib[0, i]])
            lmax = fmax(lmax, fb[1, i])
        for i in range(ns):
            fb[4, i] = REG * gmax * lmax / fmax(fb[1, i], 1e-300 * lmax + 1e-300)
        it = _bpp(G, ns, fb, ib, Gw, 0.0)
    if it < 0:
        for i in range(ns):
            fb[2, i] = fmin(fmax(fb[2, i], -fb[1, i]), fb[1, i])
        return -1
    return it


@njit(cache=True, _nrt=False)
def _bpp(G, ns, fb, ib, Gw, rcond_min):
    """Block principal pivoting on ``G_SS + diag(fb[4])``; -2: a free block's pivots fell
    below ``rcond_min`` of its largest (singular)."""
    for i in range(ns):
        ib[1, i] = 0
    best = ns + 1
    backups = 3
    scale = 0.0
    for i in range(ns):
        scale = fmax(scale, abs(fb[0, i]))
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
            Gw[a_, a_] += fb[4, i]
        if nf > 0 and _solve_dense(Gw, fb, 3, nf) <= rcond_min:
            return -2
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
                a = fb[0, i] - fb[4, i] * fb[2, i]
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
                a = fb[0, i] - fb[4, i] * fb[2, i]
                for k in range(ns):
                    a -= G[ib[0, i], ib[0, k]] * fb[2, k]
                if ib[1, i] * a < -tol:
                    ib[1, i] = 0
    return -1
