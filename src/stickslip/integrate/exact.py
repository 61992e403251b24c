"""The `Exact` treatment: set-valued Coulomb friction, event to event (DESIGN.md §2.3, issue 3).

Python side only: checks, the extended-state arrays the kernels read, timing and the `Result`.
The event loops are compiled (``_exact_kernels.py``).

Between events every element is stuck (``vrel == 0`` exactly, stick force from the box problem)
or slipping (``+-f_kinetic``); the dynamics are linear and time-invariant, so for harmonic inputs
the state extended with the track generator ``[sin(w t), cos(w t), 1]`` is propagated exactly by
a matrix exponential (``propagation="expm"``); other inputs use a compiled DOP853 with root
finding on its dense output (``"numerical"``).
"""

from __future__ import annotations

import math
import time
from types import MappingProxyType

import numpy as np

from ..errors import ModelError, SolverError, check_positive
from ..excitation import Harmonic, HarmonicSum
from ..result import EVENT_DTYPE, Result, Stats
from . import _exact_kernels as EK

_STATUS = {EK.STATUS_SUCCESS: "success", EK.STATUS_MAX_STEPS: "max_steps",
           EK.STATUS_STEP_TOO_SMALL: "step_too_small", EK.STATUS_MAX_EVENTS: "max_events",
           EK.STATUS_CHATTERING: "chattering"}
_KIND = np.array(["stick", "slip"])

#: zero tolerances of the event functions, relative to a velocity / force scale (see `_tolerances`)
ZERO_TOL = 1e-12


def simulate_exact(system, excitation, treatment, *, t0, t1, y0, dt_out, rtol, atol, max_events,
                   max_steps, raise_on_failure, max_chatter: int = 16,
                   chatter_window: float = 1e-10) -> Result:
    """Event-driven simulation with set-valued Coulomb friction (called by `simulate`).

    Parameters
    ----------
    system, excitation, treatment, t0, t1, y0, dt_out, rtol, atol, max_events, max_steps,
    raise_on_failure
        As passed by `stickslip.simulate` (already checked there). ``rtol``/``atol`` are used by
        numerical propagation only.
    max_chatter : int
        Zeno guard: this many consecutive mode selections, each within ``chatter_window`` of
        the previous (times ``max(1, |t|)``), stop the run with status ``"chattering"``.
    chatter_window : float
        See ``max_chatter`` (s).

    Returns
    -------
    Result
        Rows on the grid ``t0, t0 + dt_out, ..., t1`` plus two rows (before/after) at every
        event; ``h`` is NaN throughout (the rows are not steps), ``is_event`` marks event rows.
    """
    if isinstance(max_chatter, bool) or not isinstance(max_chatter, int | np.integer) \
            or max_chatter < 1:
        raise ModelError(f"`max_chatter` ({max_chatter!r}) must be a positive integer.")
    chatter_window = check_positive("chatter_window", chatter_window,
                                    "the Zeno detection window in s", allow_zero=True)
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
    y0 = np.array(y0, dtype=float)
    if prop == "expm":
        return _run_expm(system, excitation, treatment, t0, t1, y0, dt_out, max_events,
                         max_steps, raise_on_failure, max_chatter, chatter_window)
    return _run_numerical(system, excitation, treatment, t0, t1, y0, dt_out, rtol, atol,
                          max_events, max_steps, raise_on_failure, max_chatter, chatter_window)


# -------------------------------------------------------------------------------------------
# arrays
# -------------------------------------------------------------------------------------------
def expm_layout(system, excitation, ka=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, Abase, lay)`` for the expm layout ``x = [q, v, sin w_h t, cos w_h t ..., 1]``.

    Input channel i sees ``x(t - tau_i)``, i.e. each harmonic with phase
    ``phi_hi = phi_h - w_h tau_i``; ``A sin(w t + phi) = A cos(phi) sin(w t) + A sin(phi) cos(w t)``,
    so all channels share one ``[sin, cos]`` pair per harmonic (2H + 1 extra components).
    ``ka``: ``system.kernel_arrays()`` if already at hand.
    """
    ka = system.kernel_arrays() if ka is None else ka
    L = ka[0]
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
    return X, Abase, _lay(ka, nx)


def inputs_layout(system, ka=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(X, Abase, lay)`` for the inputs layout ``x = [q, v, u, u', u'', 1]``."""
    ka = system.kernel_arrays() if ka is None else ka
    L = ka[0]
    nz = L.shape[1]
    X = np.zeros((L.shape[0], nz + 1))
    X[:, :nz] = L
    return X, np.zeros((nz + 1, nz + 1)), _lay(ka, nx=nz + 1)


def _lay(ka, nx) -> np.ndarray:
    return np.array(list(ka[6]) + [nx], dtype=np.int64)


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


def _base_arrays(ka):
    L, Wm, G, fs, fk, cd, lay = ka
    return Wm, G, fs, fk, cd


# -------------------------------------------------------------------------------------------
# expm propagation
# -------------------------------------------------------------------------------------------
_WARM: set = set()


def _run_expm(system, excitation, treatment, t0, t1, y0, dt_out, max_events, max_steps,
              raise_on_failure, max_chatter, chatter_window):
    ka = system.kernel_arrays()
    X, Abase, lay = expm_layout(system, excitation, ka)
    Wm, G, fs, fk, cd = _base_arrays(ka)
    tol = _tolerances(system, excitation, t0, t1, y0)
    args = (X, Wm, G, fs, fk, lay, Abase)
    if "expm" not in _WARM:  # load (or compile) once per process, so wall_time is the solve
        EK.solve_expm(*args, t0, t1, y0, dt_out, tol, max_events, 1, max_chatter,
                      chatter_window)
        _WARM.add("expm")
    tic = time.perf_counter()
    ts, ys, ms, isev, ev_t, ev_j, ev_k, counts, status, t_stop = EK.solve_expm(
        *args, t0, t1, y0, dt_out, tol, max_events, max_steps, max_chatter, chatter_window)
    wall = time.perf_counter() - tic
    from ..simulate import kernel_excitation

    ekind, edata, edelays = kernel_excitation(system, excitation)
    u, du, acc, vrel, Ff, _ = EK.evaluate_rows_exact(
        0, X, Wm, G, fs, fk, cd, lay, Abase, ekind, edata, edelays, ts, ys, ms, False)

    def works():  # on first access of Result.work (exact integrals over every row interval)
        return EK.evaluate_rows_exact(0, X, Wm, G, fs, fk, cd, lay, Abase, ekind, edata,
                                      edelays, ts, ys, ms, True)[5]

    return _result(system, excitation, treatment, "expm", ts, ys, ms, isev, ev_t, ev_j, ev_k,
                   counts, status, t_stop, wall, u, du, acc, vrel, Ff, works, 0, 0,
                   {"propagation": "expm", "dt_out": dt_out}, raise_on_failure, t1,
                   max_chatter, chatter_window)


def _dop853_tableau():
    """scipy's DOP853 coefficients (Hairer's dop853.f): ``A`` (16, 16) including the three
    extra stages of the dense output, ``B`` (12), ``C`` (16), ``E3``/``E5`` (13), ``D`` (4, 16)."""
    from scipy.integrate._ivp import dop853_coefficients as dc

    c = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731
    return (c(dc.A), c(dc.B), c(dc.C[:dc.N_STAGES_EXTENDED]), c(dc.E3), c(dc.E5), c(dc.D))


def _run_numerical(system, excitation, treatment, t0, t1, y0, dt_out, rtol, atol, max_events,
                   max_steps, raise_on_failure, max_chatter, chatter_window):
    from ..simulate import kernel_excitation

    ka = system.kernel_arrays()
    X, Abase, lay = inputs_layout(system, ka)
    Wm, G, fs, fk, cd = _base_arrays(ka)
    tol = _tolerances(system, excitation, t0, t1, y0)
    ekind, edata, edelays = kernel_excitation(system, excitation)
    tab = _dop853_tableau()
    # the dense output is sampled at 8 points per step for sign changes: keep a step below
    # 1/2 rad of the fastest undamped mode (or track harmonic), like the expm grid
    max_step = min(EK.H_RHO / _omega_c(system, excitation, t0, t1), t1 - t0)
    args = (X, Wm, G, fs, fk, cd, lay, ekind, edata, edelays) + tab
    if "numerical" not in _WARM:
        EK.solve_numerical(*args, t0, t1, y0, dt_out, rtol, atol, max_step, tol, max_events, 1,
                           max_chatter, chatter_window)
        _WARM.add("numerical")
    tic = time.perf_counter()
    ts, ys, ms, isev, ev_t, ev_j, ev_k, counts, status, t_stop = EK.solve_numerical(
        *args, t0, t1, y0, dt_out, rtol, atol, max_step, tol, max_events, max_steps,
        max_chatter, chatter_window)
    wall = time.perf_counter() - tic
    n = system.n_dof
    u, du, acc, vrel, Ff, _ = EK.evaluate_rows_exact(
        1, X, Wm, G, fs, fk, cd, lay, Abase, ekind, edata, edelays, ts, ys, ms, False)
    works = np.ascontiguousarray(ys[:, 2 * n:2 * n + 3])
    return _result(system, excitation, treatment, "dop853", ts, ys[:, :2 * n], ms, isev, ev_t,
                   ev_j, ev_k, counts, status, t_stop, wall, u, du, acc, vrel, Ff, works,
                   int(counts[8]), int(counts[7]), {"propagation": "numerical", "dt_out": dt_out,
                                    "rtol": rtol, "atol": atol},
                   raise_on_failure, t1, max_chatter, chatter_window)


def _result(system, excitation, treatment, integrator, ts, ys, ms, isev, ev_t, ev_j, ev_k,
            counts, status, t_stop, wall, u, du, acc, vrel, Ff, works, nfev, n_rejected,
            settings, raise_on_failure, t1, max_chatter, chatter_window) -> Result:
    n = system.n_dof
    events = np.zeros(ev_t.size, dtype=EVENT_DTYPE)
    events["t"] = ev_t
    events["element"] = ev_j
    events["kind"] = _KIND[ev_k] if ev_k.size else np.zeros(0, dtype="U5")
    st = _STATUS[int(status)]
    stats = Stats(n_steps=int(counts[0]), n_rejected=int(n_rejected), nfev=int(nfev),
                  n_events=int(counts[1]), wall_time_s=wall, status=st, integrator=integrator,
                  events_by_kind=MappingProxyType({"stick": int(counts[2]),
                                                   "slip": int(counts[3])}))
    res = Result(
        system=system, excitation=excitation, treatment=treatment,
        t=ts, q=ys[:, :n].copy(), v=ys[:, n:].copy(), a=acc, u=u, du=du, vrel=vrel, Ff=Ff,
        mode=np.ascontiguousarray(ms, dtype=np.int8), h=np.full(ts.size, np.nan), work=works,
        stats=stats, is_event=isev.copy(), events=events,
        settings=MappingProxyType(dict(settings)),
    )
    if st != "success" and raise_on_failure:
        where = f"(stopped at t = {float(t_stop):.12g} s of {t1:g} s, {stats.n_events} events, " \
                f"{stats.n_steps} steps)"
        msg = stats.message
        if st == "chattering":
            msg = (f"{msg} {max_chatter} mode selections followed each other within "
                   f"{chatter_window:g} s at t = {float(t_stop):.12g} s; last elements "
                   f"switching: {_last_switching(system, events)}. The model may be degenerate "
                   "(e.g. a zero Delassus entry) or `chatter_window`/`max_chatter` too strict.")
        raise SolverError(f"{msg} {where}", status=st, result=res)
    return res


def _last_switching(system, events) -> str:
    if not events.size:
        return "none"
    names = system.friction_names
    tail = events[-6:]
    return ", ".join(f"{names[int(e['element'])]}->{e['kind']}" for e in tail)
