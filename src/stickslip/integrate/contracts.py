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

``Wm = M^-1 Wf`` (n, m), ``G = Wf^T M^-1 Wf`` the Delassus matrix (m, m), ``fs``/``fk`` static
limits and kinetic forces (m,), ``cd`` damper coefficients (md,).

`KernelInput` -- the track input: ``kind`` (`HARMONIC` or `SPLINE`), ``data`` (rows
``[amplitude, omega, phase]`` or ``[t_k, a0, a1, a2, a3]``) and the channel delays (r,).
"""

from __future__ import annotations

from collections import namedtuple

KernelModel = namedtuple("KernelModel", ["L", "Wm", "G", "fs", "fk", "cd", "n", "m", "r", "p",
                                         "md"])

KernelInput = namedtuple("KernelInput", ["kind", "data", "delays"])
HARMONIC = 0
SPLINE = 1

#: what a Runge-Kutta kernel returns: accepted times (N,), states (N, 2n), counters, status
RKRun = namedtuple("RKRun", ["ts", "ys", "n_steps", "n_rejected", "nfev", "status"])

#: rows of a run: forces and inputs the Result shows, evaluated at the recorded states
Rows = namedtuple("Rows", ["u", "du", "acc", "vrel", "Ff"])

#: what the exact event loop returns: rows (times, states, modes, event flags), the events
#: (time, element, kind code), counters (steps or cells, rejected steps, RHS evaluations) and
#: the status with the time reached
ExactRun = namedtuple("ExactRun", ["ts", "ys", "modes", "is_event", "ev_t", "ev_j", "ev_k",
                                   "n_steps", "n_rejected", "nfev", "status", "t_stop"])

#: `Rows` of an exact run and, when asked for, the cumulative works (N, 3)
ExactRows = namedtuple("ExactRows", ["u", "du", "acc", "vrel", "Ff", "work"])
