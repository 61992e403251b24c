"""Small dense linear algebra for the compiled kernels (numba, ``cache=True``).

Hand-written: the matrices are 2x2 ... 60x60 and called from inside event loops, where a BLAS or
LAPACK call's overhead (and numba's array-expression temporaries) would dominate.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


# ---------------------------------------------------------------------------------------------
# dot products: beyond SHORT terms, four partial sums (every fourth term each), added pairwise
# at the end. One sum is a chain of dependent additions, each waiting for the last (4 cycles
# apiece); four chains run side by side, and the compiler packs them into one vector register.
# Plain IEEE arithmetic in a fixed order (no fast-math flags): the same numbers on every
# machine. A short sum (the seed's 5 states) stays one chain, as before the split
# ---------------------------------------------------------------------------------------------
SHORT = 8


@njit(cache=True, inline="always")
def fmax(a, b):
    """``max(a, b)`` of two numbers, inlined: numba compiles the builtin as a call to a
    function of its own (2 % of the 6-DOF vehicle's solve, perf), which also keeps a loop
    from vectorizing. The builtin's rule: b where ``b > a``, else a -- the same result, NaN
    included. The kernels' loops use it (and `fmin`) for every maximum and minimum of two
    numbers; sizes computed once (``max(m, 1)``) keep the builtin."""
    return b if b > a else a


@njit(cache=True, inline="always")
def fmin(a, b):
    """``min(a, b)``, inlined (`fmax`): b where ``b < a``, else a."""
    return b if b < a else a


@njit(cache=True, inline="always")
def term(a, b, abs_a, abs_b):
    """``a b``, with ``|a|`` for a where `abs_a`, ``|b|`` for b where `abs_b`."""
    if abs_a:
        a = abs(a)
    if abs_b:
        b = abs(b)
    return a * b


@njit(cache=True, inline="always")
def dot(u, v, n, off, abs_u, abs_v):
    """``sum_i u[off + i] v[i]`` (i < n), with ``|u|`` where `abs_u` and ``|v|`` where `abs_v`
    (literal flags: the compiler folds them once this is inlined). u and v are rows such as
    ``A[a, b]`` or ``X[k]``: views cost nothing in callers compiled without reference counting
    (`_closed.advance`, `_exact_rows`' loops). ``|A x|`` is ``dot(A, x, n, 0, True, True)``
    exactly."""
    if n <= SHORT:
        s = 0.0
        for i in range(n):
            s += term(u[off + i], v[i], abs_u, abs_v)
        return s
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    i = 0
    while i + 4 <= n:
        s0 += term(u[off + i], v[i], abs_u, abs_v)
        s1 += term(u[off + i + 1], v[i + 1], abs_u, abs_v)
        s2 += term(u[off + i + 2], v[i + 2], abs_u, abs_v)
        s3 += term(u[off + i + 3], v[i + 3], abs_u, abs_v)
        i += 4
    while i < n:
        s0 += term(u[off + i], v[i], abs_u, abs_v)
        i += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True)
def matmul(A, B, C):
    """``C = A @ B`` (C must not alias A or B)."""
    n, k = A.shape
    p = B.shape[1]
    for i in range(n):
        for j in range(p):
            C[i, j] = 0.0
        for l_ in range(k):
            a = A[i, l_]
            if a != 0.0:
                for j in range(p):
                    C[i, j] += a * B[l_, j]


@njit(cache=True)
def solve_multi(A, B, ns, nrhs):
    """Solve ``A[:ns, :ns] X = B[:ns, :nrhs]`` in place (X in B; A is destroyed), Gaussian
    elimination with partial pivoting. Returns the smallest |pivot| over the largest."""
    big = 0.0
    small = np.inf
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
    return small / big if big > 0.0 else 0.0


@njit(cache=True, _nrt=False)
def csolve_into(M, x):
    """Solve the complex system ``M y = x`` in place (y in x; M is destroyed: its diagonal
    ends as the pivots' reciprocals), partial pivoting by ``|re| + |im|`` (LAPACK's ``cabs1``:
    no square roots). Returns ``rcond``, the smallest pivot over the largest in that measure
    (0: singular). One complex division per pivot, the eliminations and the back substitution
    multiply by its reciprocal: n divisions instead of ~n^2 / 2 (the particular solutions of a
    mode, `_closed_data._particular`, 18 % faster on the 10-DOF wagon's 40 harmonics, 25 % on
    the 6-DOF vehicle's)."""
    n = M.shape[0]
    big = 0.0
    small = np.inf
    for k in range(n):
        p = k
        piv = abs(M[k, k].real) + abs(M[k, k].imag)
        for i in range(k + 1, n):
            a = abs(M[i, k].real) + abs(M[i, k].imag)
            if a > piv:
                piv = a
                p = i
        big = fmax(big, piv)
        small = fmin(small, piv)
        if piv == 0.0:
            return 0.0
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
            tmp = x[k]
            x[k] = x[p]
            x[p] = tmp
        inv = 1.0 / M[k, k]
        M[k, k] = inv
        for i in range(k + 1, n):
            f = M[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for i in range(k + 1, n):
            s -= M[k, i] * x[i]
        x[k] = s * M[k, k]
    return small / big if big > 0.0 else 0.0


@njit(cache=True)
def norm1(A):
    n, p = A.shape
    best = 0.0
    for j in range(p):
        s = 0.0
        for i in range(n):
            s += abs(A[i, j])
        best = fmax(best, s)
    return best


@njit(cache=True)
def spectral_bound(A):
    """An upper bound of the spectral radius of A (n x n): ``min(||B||, ||B^2||^(1/2),
    ||B^4||^(1/4))`` (1-norms) of ``B = D A D^-1``, D the diagonal scaling of three Osborne
    balancing sweeps. Every term bounds rho(A) (a similarity keeps the spectrum; Gelfand:
    ``rho <= ||B^k||^(1/k)``); the balancing makes the first ones tight for mechanical systems,
    whose positions and velocities have different scales (``[[0, I], [-K/M, ...]]``)."""
    n = A.shape[0]
    B = A.copy()
    for _ in range(3):
        for i in range(n):
            c = 0.0
            r = 0.0
            for k in range(n):
                if k != i:
                    c += abs(B[k, i])
                    r += abs(B[i, k])
            if c > 0.0 and r > 0.0:
                f = math.sqrt(r / c)
                for k in range(n):
                    B[k, i] *= f
                    B[i, k] /= f
    B2 = np.empty((n, n))
    B4 = np.empty((n, n))
    matmul(B, B, B2)
    matmul(B2, B2, B4)
    return min(norm1(B), math.sqrt(norm1(B2)), math.sqrt(math.sqrt(norm1(B4))))


# Higham (2005), "The scaling and squaring method for the matrix exponential revisited",
# SIAM J. Matrix Anal. Appl. 26(4), 1179-1193: Table 2.3 (theta_m) and the Pade coefficients
# b_j of the [m/m] approximants, m = 3, 5, 7, 9, 13 (the algorithm of scipy.linalg.expm before
# its 2009 refinement).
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
    nrm = norm1(A)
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
    matmul(As, As, A2)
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
                matmul(P, A2, T)
                P[:, :] = T
        matmul(As, U, T)
        U[:, :] = T
    else:
        A4 = np.empty((n, n))
        A6 = np.empty((n, n))
        matmul(A2, A2, A4)
        matmul(A4, A2, A6)
        # U = A [A6 (b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I]
        # V =    A6 (b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I
        W1 = b[13] * A6 + b[11] * A4 + b[9] * A2
        matmul(A6, W1, T)
        W = T + b[7] * A6 + b[5] * A4 + b[3] * A2
        for i in range(n):
            W[i, i] += b[1]
        matmul(As, W, U)
        Z1 = b[12] * A6 + b[10] * A4 + b[8] * A2
        matmul(A6, Z1, T)
        V = T + b[6] * A6 + b[4] * A4 + b[2] * A2
        for i in range(n):
            V[i, i] += b[0]
    # (V - U) R = (V + U)
    Q = V - U
    R = V + U
    solve_multi(Q, R, n, n)
    for _ in range(s):
        matmul(R, R, T)
        R[:, :] = T
    return R


@njit(cache=True)
def weighted_pinv(G, S, ns, w):
    """The weighted pseudo-inverse of the symmetric positive semi-definite ``G[S][:, S]``
    (``ns`` indices ``S``): ``D (D G_SS D)^+ D`` with ``D = diag(sqrt(w_S))``, as an (ns, ns)
    array, and its numerical rank.

    For a consistent right-hand side ``c`` (in the range of G_SS), ``F = G_SS^+w c`` solves
    ``G_SS F = c`` with the smallest ``sum F_j^2 / w_j``: with ``w`` the friction limits,
    elements that lock the same motion (in parallel, or a redundant loop) share the force in
    proportion to their limits. Eigenvalues below ``1e-11`` of the largest count as zero.
    """
    H = np.empty((ns, ns))
    d = np.empty(ns)
    for a in range(ns):
        d[a] = math.sqrt(w[S[a]])
    for a in range(ns):
        for b in range(ns):
            H[a, b] = d[a] * G[S[a], S[b]] * d[b]
    lam, V = np.linalg.eigh(H)
    top = 0.0
    for a in range(ns):
        top = fmax(top, abs(lam[a]))
    cut = 1e-11 * top
    P = np.zeros((ns, ns))
    rank = 0
    for k in range(ns):
        if lam[k] > cut:
            rank += 1
            inv = 1.0 / lam[k]
            for a in range(ns):
                va = V[a, k] * inv
                for b in range(ns):
                    P[a, b] += va * V[b, k]
    for a in range(ns):
        for b in range(ns):
            P[a, b] *= d[a] * d[b]
    return P, rank
