"""Named data contracts between Python and the compiled kernels.

Numba compiles ``collections.namedtuple`` types as heterogeneous tuples with named fields, so a
kernel reads ``km.L`` or ``run.nfev`` instead of a position. Every array is float64 (or int64 /
int8 / bool where said) and C-contiguous, so one compiled signature serves every structure.

`KernelModel` -- the structure as the kernels see it (built once by `System.kernel_model`).
Every quantity the right-hand side needs is linear in ``z = [q, v, u, u', u'']`` (length
``2n + 3r``), so it is one row of ``L``::

    rows 0 .. n-1        acc0 = M^-1 (-K q - D v - Bk u - Bc u')   (friction-free)
    n .. n+m-1           vrel of each friction element: Wf^T v + Bf u'
    n+m .. n+2m-1        c0 = Wf^T acc0 + Bf u'' (relative acceleration, friction-free)
    n+2m .. n+3m-1       track velocity Bf u' under each friction element
    n+3m .. +p-1         force of each spring/damper attached to the track
    n+3m+p .. +p-1       the track velocity under it
    n+3m+2p .. +md-1     relative velocity of each damper

``Wm = M^-1 Wf`` (n, m), ``G = Wf^T M^-1 Wf`` the Delassus matrix (m, m), ``cd`` damper
coefficients (md,). Friction limits: element j's static limit is ``fs_j max(0, N_j)`` and its
kinetic force ``fk_j max(0, N_j)`` with the normal force ``N_j = n0_j + Nr_j . z`` where
``ld_j`` (int8) is 1; a constant element (``ld_j = 0``) has ``N_j = 1``, so ``fs``/``fk`` are
its forces in N (for a load-dependent one: the friction coefficients). Slip laws ``sl`` (3, m):
rows Stribeck velocity (m/s, 0 for Coulomb), exponent, viscous coefficient (N s/m).

`KernelInput` -- the track input: a sum of harmonics (frequencies ``om`` (N,); ``Om`` (3r, 2N)
maps ``s = [sin w_k t, cos w_k t]_k`` to their part of ``[u, u', u'']``, every channel's delay
and every phase folded in) plus a piecewise cubic (``knots`` (K+1,), ``coef`` (K+2, 4) rows ``[a0, a1, a2, a3]``:
row 0 before the first knot, row i+1 on ``[t_i, t_{i+1})`` in ``d = t - t_i``, the last after
the last knot); either part may be empty. ``delays`` (r,): channel i sees ``x(t - delays[i])``.
"""

from __future__ import annotations

from collections import namedtuple

KernelModel = namedtuple("KernelModel", ["L", "Wm", "G", "fs", "fk", "Nr", "n0", "ld", "cd", "sl",
                                         "n", "m", "r", "p", "md"])

KernelInput = namedtuple("KernelInput", ["om", "Om", "knots", "coef", "delays"])

#: what a Runge-Kutta kernel returns: accepted times (N,), states (N, 2n), counters, status
RKRun = namedtuple("RKRun", ["ts", "ys", "n_steps", "n_rejected", "nfev", "status"])

#: rows of a run: forces and inputs the Result shows, evaluated at the recorded states
Rows = namedtuple("Rows", ["u", "du", "acc", "vrel", "Ff"])

#: the structure as the exact solver sees it: rows over ``z = [q, v, u, u', u'', 1]``
#: (``nz = 2n + 3r + 1``): friction-free accelerations ``A0`` (n), relative velocities ``Gz``,
#: friction-free relative accelerations ``C0``, static limits ``Ls``, kinetic forces ``Lk`` and
#: normal forces ``Nz`` of the friction elements (m each; ``load[j]`` 1 where the normal force
#: varies, 0 for a constant one), the power rows (track velocity under each friction element
#: ``Vf``; force ``Tf`` and track velocity ``Tv`` of each spring or damper attached to the
#: track; relative velocity ``Dv`` and coefficient ``cd`` of each damper), ``Wm = M^-1 Wf``, the
#: Delassus matrix ``G`` and the weights ``wgt`` (nominal static limits) that share a redundant
#: lock's force
ExactModel = namedtuple("ExactModel", ["A0", "Gz", "C0", "Ls", "Lk", "Nz", "load", "Vf", "Tf",
                                       "Tv", "Dv", "cd", "Wm", "G", "wgt", "sl", "vd", "n", "m",
                                       "r", "nz"])

#: the input as the closed-form propagator sees it: ``om``, ``Om`` as in `KernelInput`, the
#: polynomial part (``knots``, ``coef`` as in `KernelInput`; ``bk`` (R, K+1) the knot times
#: each channel sees, ``knots + delay``, computed once so that every piece starts at one
#: representable time), the channel delays and ``R``: the number of channels with a
#: polynomial part (0 or r)
ClosedInput = namedtuple("ClosedInput", ["om", "Om", "knots", "coef", "bk", "delays", "R"])

#: what the exact event loop returns: rows (times, states, modes, event flags), the events
#: (time, element, kind code), counters and the status with the time reached. ``counters``:
#: see `EXACT_COUNTERS`.
ExactRun = namedtuple("ExactRun", ["ts", "ys", "modes", "is_event", "ev_t", "ev_j", "ev_k",
                                   "counters", "diag", "status", "t_stop"])

#: names of ``ExactRun.counters`` (one int64 array, so the kernel's signature never changes)
EXACT_COUNTERS = ("cells", "rejected", "nfev", "mode_builds", "mode_hits", "mode_misses",
                  "propagators", "taylor_cells", "root_searches", "selections")
#: names of ``ExactRun.diag`` (float64): the largest velocity change a projection onto the stick
#: constraints made (m/s; rounding-level unless an event was missed)
EXACT_DIAG = ("max_projection",)

#: `Rows` of an exact run and, when asked for, the cumulative works (N, 3)
ExactRows = namedtuple("ExactRows", ["u", "du", "acc", "vrel", "Ff", "work"])
