"""Driver of the `Exact` treatment: set-valued Coulomb friction, event to event.

Python side only: the extended-state arrays the kernels read, timing, and the `RunOutput`.
The event loops are compiled (``_exact_kernels.py``); the method is in ``docs/exact.md``.

Between events every element is stuck (``vrel == 0`` exactly, stick force from the box problem)
or slipping (``+-f_kinetic``); the dynamics are linear and time-invariant, so for harmonic inputs
the state extended with the track generator ``[sin(w t), cos(w t), 1]`` is propagated exactly by
a matrix exponential (``propagation="expm"``); other inputs use a compiled DOP853 with root
finding on its dense output (``"numerical"``).
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import ModelError
from ..excitation import Harmonic, HarmonicSum, kernel_input
from ..result import RunOutput
from . import _exact_kernels as EK
from ._warm import once

#: zero tolerances of the event functions, relative to a velocity / force scale (see `_tolerances`)
ZERO_TOL = 1e-12


def solve(system, excitation, treatment, s) -> RunOutput:
    """Event-driven simulation (``s``: `simulate`'s checked settings; ``rtol``/``atol`` are
    used by numerical propagation only).

    Rows on the grid ``t0, t0 + dt_out, ..., t1`` plus two rows (before/after) at every event;
    ``h`` is NaN throughout (the rows are not steps), ``is_event`` marks event rows.
    """
    harmonic = isinstance(excitation, Harmonic | HarmonicSum)
    prop = treatment.propagation
    if prop == "auto":
        prop = "expm" if harmonic else "numerical"
    elif prop == "expm" and not harmonic:
        raise ModelError(
            f"`propagation` ('expm') needs a Harmonic or HarmonicSum excitation, got "
            f"{type(excitation).__name__}: a sampled profile is not the output of a linear "
            "oscillator. Use Exact(propagation='numerical') or 'auto'."
        )
    if system.n_friction > 39:
        raise ModelError(f"`system` has {system.n_friction} friction elements; the exact "
                         "treatment supports at most 39 (mode codes are base-3 int64).")
    y0 = np.array(s.y0, dtype=float)
    if prop == "expm":
        return _run_expm(system, excitation, treatment, s, y0)
    return _run_numerical(system, excitation, treatment, s, y0)


# -------------------------------------------------------------------------------------------
# arrays
# -------------------------------------------------------------------------------------------
def expm_layout(system, excitation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, Abase, lay)`` for the expm layout ``x = [q, v, sin w_h t, cos w_h t ..., 1]``.

    Input channel i sees ``x(t - tau_i)``, i.e. each harmonic with phase
    ``phi_hi = phi_h - w_h tau_i``; ``A sin(w t + phi) = A cos(phi) sin(w t) + A sin(phi) cos(w t)``,
    so all channels share one ``[sin, cos]`` pair per harmonic (2H + 1 extra components).
    """
    km = system.kernel_model()
    L = km.L
    n, r = system.n_dof, system.n_inputs
    terms = excitation.terms
    H = len(terms)
    nx = 2 * n + 2 * H + 1
    nz = 2 * n + 3 * r
    Z = np.zeros((nz, nx))
    Z[:2 * n, :2 * n] = np.eye(2 * n)
    Abase = np.zeros((nx, nx))
    Abase[:n, n:2 * n] = np.eye(n)
    for h, term in enumerate(terms):
        A, w = term.amplitude, term.omega
        iS, iC = 2 * n + 2 * h, 2 * n + 2 * h + 1
        Abase[iS, iC] = w
        Abase[iC, iS] = -w
        for i, tau in enumerate(system.input_delays):
            phi = term.phase - w * tau
            c, s = math.cos(phi), math.sin(phi)
            Z[2 * n + i, iS] += A * c
            Z[2 * n + i, iC] += A * s
            Z[2 * n + r + i, iS] += -A * w * s
            Z[2 * n + r + i, iC] += A * w * c
            Z[2 * n + 2 * r + i, iS] += -A * w * w * c
            Z[2 * n + 2 * r + i, iC] += -A * w * w * s
    X = np.ascontiguousarray(L @ Z)
    return X, Abase, _lay(km, nx)


def inputs_layout(system) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, Abase, lay)`` for the inputs layout ``x = [q, v, u, u', u'', 1]``."""
    km = system.kernel_model()
    L = km.L
    nz = L.shape[1]
    X = np.zeros((L.shape[0], nz + 1))
    X[:, :nz] = L
    return X, np.zeros((nz + 1, nz + 1)), _lay(km, nx=nz + 1)


def _lay(km, nx) -> np.ndarray:
    """Sizes ``[n, m, r, p, md, nx]`` as the event loops read them."""
    return np.array([km.n, km.m, km.r, km.p, km.md, nx], dtype=np.int64)


def _tolerances(system, excitation, t0, t1, y0) -> np.ndarray:
    """Zero tolerances of the event functions: ``ZERO_TOL`` times a velocity scale for the
    relative velocities, times ``fs_j`` for the stick-force margins.

    The velocity scale is the largest of the initial velocities, the track velocity and the
    velocity a friction force gives in a characteristic time ``1/omega_c``
    (``fs_j G_jj / omega_c``), ``omega_c`` the highest undamped natural frequency (or the
    track's, or ``1/(t1 - t0)``).
    """
    m, n = system.n_friction, system.n_dof
    w_c = _omega_c(system, excitation, t0, t1)
    if isinstance(excitation, Harmonic | HarmonicSum):
        v_track = sum(abs(h.amplitude) * h.omega for h in excitation.terms)
    else:
        tt, xx = excitation.t, excitation.x
        v_track = float(np.max(np.abs(np.diff(xx) / np.diff(tt))))
    v_fric = max((system.fs_max[j] * system.G[j, j] / w_c for j in range(m)), default=0.0)
    vscale = max(float(np.max(np.abs(y0[n:]), initial=0.0)), v_track, v_fric, 1e-300)
    tol = np.empty(max(2 * m, 1))
    tol[:] = ZERO_TOL * vscale
    tol[m:2 * m] = ZERO_TOL * system.fs_max
    return tol


def _omega_c(system, excitation, t0, t1) -> float:
    """Highest undamped natural frequency of the friction-free structure, or the highest track
    harmonic, or ``1 / (t1 - t0)`` (rad/s)."""
    lam = np.linalg.eigvals(system.Minv @ system.K).real
    w_c = max(math.sqrt(max(float(lam.max(initial=0.0)), 0.0)), 1.0 / (t1 - t0))
    if isinstance(excitation, Harmonic | HarmonicSum):
        w_c = max(w_c, max(h.omega for h in excitation.terms))
    return w_c


# -------------------------------------------------------------------------------------------
# expm propagation
# -------------------------------------------------------------------------------------------
def _run_expm(system, excitation, treatment, s, y0) -> RunOutput:
    km = system.kernel_model()
    X, Abase, lay = expm_layout(system, excitation)
    tol = _tolerances(system, excitation, s.t0, s.t1, y0)
    args = (X, km.Wm, km.G, km.fs, km.fk, lay, Abase)
    tr = treatment
    once("exact.expm", lambda: EK.solve_expm(*args, s.t0, s.t1, y0, tr.dt_out, tol,
                                            tr.max_events, 1, tr.max_chatter,
                                            tr.chatter_window))
    tic = time.perf_counter()
    run = EK.solve_expm(*args, s.t0, s.t1, y0, tr.dt_out, tol, tr.max_events, s.max_steps,
                        tr.max_chatter, tr.chatter_window)
    wall = time.perf_counter() - tic
    exc = kernel_input(excitation, system.input_delays)

    def rows(work):
        return EK.evaluate_rows_exact(0, X, km.Wm, km.G, km.fs, km.fk, km.cd, lay, Abase,
                                      exc.kind, exc.data, exc.delays, run.ts, run.ys,
                                      run.modes, work)

    r = rows(False)
    # works on first access of Result.work (exact integrals over every row interval)
    return _output(system, tr, s, run, r, lambda: rows(True).work, "expm", wall,
                   {"propagation": "expm", "dt_out": tr.dt_out})


def _dop853_tableau():
    """scipy's DOP853 coefficients (Hairer's dop853.f): ``A`` (16, 16) including the three
    extra stages of the dense output, ``B`` (12), ``C`` (16), ``E3``/``E5`` (13), ``D`` (4, 16)."""
    from scipy.integrate._ivp import dop853_coefficients as dc

    c = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731
    return (c(dc.A), c(dc.B), c(dc.C[:dc.N_STAGES_EXTENDED]), c(dc.E3), c(dc.E5), c(dc.D))


def _run_numerical(system, excitation, treatment, s, y0) -> RunOutput:
    km = system.kernel_model()
    X, Abase, lay = inputs_layout(system)
    tol = _tolerances(system, excitation, s.t0, s.t1, y0)
    exc = kernel_input(excitation, system.input_delays)
    tab = _dop853_tableau()
    # the dense output is sampled at 8 points per step for sign changes: keep a step below
    # 1/2 rad of the fastest undamped mode (or track harmonic), like the expm grid
    max_step = min(EK.H_RHO / _omega_c(system, excitation, s.t0, s.t1), s.t1 - s.t0)
    args = (X, km.Wm, km.G, km.fs, km.fk, km.cd, lay, exc.kind, exc.data, exc.delays) + tab
    tr = treatment
    once("exact.numerical", lambda: EK.solve_numerical(
        *args, s.t0, s.t1, y0, tr.dt_out, s.rtol, s.atol, max_step, tol, tr.max_events, 1,
        tr.max_chatter, tr.chatter_window))
    tic = time.perf_counter()
    run = EK.solve_numerical(*args, s.t0, s.t1, y0, tr.dt_out, s.rtol, s.atol, max_step, tol,
                             tr.max_events, s.max_steps, tr.max_chatter, tr.chatter_window)
    wall = time.perf_counter() - tic
    n = system.n_dof
    r = EK.evaluate_rows_exact(1, X, km.Wm, km.G, km.fs, km.fk, km.cd, lay, Abase, exc.kind,
                               exc.data, exc.delays, run.ts, run.ys, run.modes, False)
    works = np.ascontiguousarray(run.ys[:, 2 * n:2 * n + 3])
    return _output(system, tr, s, run, r, works, "dop853", wall,
                   {"propagation": "numerical", "dt_out": tr.dt_out, "rtol": s.rtol,
                    "atol": s.atol})


def _output(system, treatment, s, run, rows, works, integrator, wall, settings) -> RunOutput:
    """The `RunOutput` of an exact run; with ``record=False`` only its first and last rows
    (the events are kept: they are the run's counters)."""
    n = system.n_dof
    keep = slice(None) if s.record else np.array([0, run.ts.size - 1])
    settings = dict(settings, record=s.record)
    detail = f"{run.ev_t.size} events, {run.n_steps} steps"
    if run.status == EK.CHATTERING:
        detail = (f"{treatment.max_chatter} mode selections followed each other within "
                  f"{treatment.chatter_window:g} s at t = {float(run.t_stop):.12g} s; last "
                  f"elements switching: {_last_switching(system, run)}. The model may be "
                  "degenerate (e.g. a zero Delassus entry) or `chatter_window`/`max_chatter` "
                  "too strict. " + detail)
    t = run.ts[keep]
    if not callable(works):
        works = works[keep]
    return RunOutput(
        t=t, y=np.ascontiguousarray(run.ys[keep, :2 * n]), a=rows.acc[keep], u=rows.u[keep],
        du=rows.du[keep], vrel=rows.vrel[keep], Ff=rows.Ff[keep], mode=run.modes[keep],
        h=np.full(t.size, np.nan), work=works, n_steps=run.n_steps,
        n_rejected=run.n_rejected, nfev=run.nfev, wall_time_s=wall, status=run.status,
        integrator=integrator, settings=settings, t_stop=float(run.t_stop),
        is_event=run.is_event[keep] if s.record else np.zeros(2, bool), event_t=run.ev_t,
        event_element=run.ev_j, event_kind=run.ev_k, detail=detail,
    )


def _last_switching(system, run) -> str:
    if not run.ev_t.size:
        return "none"
    from ..codes import EVENT_KINDS

    names = system.friction_names
    return ", ".join(f"{names[int(j)]}->{EVENT_KINDS[int(k)]}"
                     for j, k in zip(run.ev_j[-6:], run.ev_k[-6:]))
