"""The one verb: ``simulate(system, excitation, treatment, *, t_span, ...) -> Result``."""

from __future__ import annotations

import math
import time
from types import MappingProxyType

import numpy as np

from .errors import ModelError, SolverError, check_positive
from .excitation import Harmonic, HarmonicSum, SampledTrack
from .friction import Exact, Karnopp, Regularized
from .integrate import _kernels as K
from .integrate.tableau import TABLEAUS
from .model.system import System
from .result import Result, Stats

_STATUS = {K.STATUS_SUCCESS: "success", K.STATUS_MAX_STEPS: "max_steps",
           K.STATUS_STEP_TOO_SMALL: "step_too_small"}


def simulate(
    system: System,
    excitation,
    treatment,
    *,
    t_span,
    rtol: float = 1e-8,
    atol: float = 1e-6,
    integrator: str = "rk23",
    q0=None,
    v0=None,
    first_step: float | None = None,
    max_step: float = math.inf,
    max_steps: int = 10_000_000,
    dt_out: float = 1e-3,
    max_events: int = 1_000_000,
    record: bool = True,
    raise_on_failure: bool = True,
) -> Result:
    """Simulate ``system`` driven by ``excitation`` with friction ``treatment``.

    Parameters
    ----------
    system : System
        The structure (e.g. `seed_2dof()`).
    excitation : Harmonic, HarmonicSum or SampledTrack
        The track profile under the first wheelset.
    treatment : Regularized, Karnopp or Exact
        How friction is treated.
    t_span : float or (float, float)
        End time, or ``(t0, t1)``, in s.
    rtol, atol : float
        Tolerances of the adaptive Runge-Kutta integrators (the seed's RelTol 1e-8, MATLAB's
        default AbsTol 1e-6). For `Exact` they are used only by numerical propagation.
    integrator : {"rk23", "rk45"}
        Bogacki-Shampine 3(2) (MATLAB ode23, scipy RK23) or Dormand-Prince 5(4).
    q0, v0 : array_like (n,), optional
        Initial displacements and velocities; default: at rest (zeros).
    first_step, max_step, max_steps
        Step-size controls as in scipy's ``solve_ivp`` (default: automatic initial step, no
        maximum step, 10 million steps).
    dt_out : float
        Output grid of `Exact` (s).
    max_events : int
        Event limit of `Exact`.
    record : bool
        Keep every accepted step (default). With False only the first and last rows are kept
        (for sweeps, where only counters and extrema matter -- extrema then need ``record``).
    raise_on_failure : bool
        Raise `SolverError` (carrying the partial result) if the run cannot finish (default);
        with False the result is returned with ``stats.status`` saying why.

    Returns
    -------
    Result

    Examples
    --------
    >>> from stickslip import simulate, seed_2dof, Harmonic, Karnopp
    >>> res = simulate(seed_2dof(), Harmonic(0.02, 5.0), Karnopp(1e-6), t_span=10.0)
    >>> res.stats.status
    'success'
    """
    if not isinstance(system, System):
        raise ModelError(f"`system` ({system!r}) must be a System, e.g. stickslip.seed_2dof().")
    if not isinstance(excitation, Harmonic | HarmonicSum | SampledTrack):
        raise ModelError(
            f"`excitation` ({excitation!r}) must be a Harmonic, HarmonicSum or SampledTrack."
        )
    if not isinstance(treatment, Regularized | Karnopp | Exact):
        raise ModelError(
            f"`treatment` ({treatment!r}) must be Regularized(C), Karnopp(eta) or Exact()."
        )
    t0, t1 = _check_span(t_span)
    rtol = check_positive("rtol", rtol, "the relative tolerance")
    atol = check_positive("atol", atol, "the absolute tolerance")
    if integrator not in TABLEAUS:
        raise ModelError(f"`integrator` ({integrator!r}) must be one of {sorted(TABLEAUS)}.")
    if first_step is not None:
        first_step = check_positive("first_step", first_step, "the initial step in s")
    max_step = float(max_step)
    if not max_step > 0:
        raise ModelError(f"`max_step` ({max_step!r}) must be > 0 (use inf for no limit).")
    max_steps = _check_count("max_steps", max_steps)
    max_events = _check_count("max_events", max_events)
    dt_out = check_positive("dt_out", dt_out, "the output interval of the exact solver in s")
    n = system.n_dof
    y0 = np.zeros(2 * n)
    for name, val, sl in (("q0", q0, slice(0, n)), ("v0", v0, slice(n, 2 * n))):
        if val is not None:
            arr = np.asarray(val, dtype=float).ravel()
            if arr.size != n or not np.all(np.isfinite(arr)):
                raise ModelError(f"`{name}` ({val!r}) must hold {n} finite values, one per DOF "
                                 f"{system.dof_names}.")
            y0[sl] = arr

    if isinstance(treatment, Exact):
        from .integrate.exact import simulate_exact

        return simulate_exact(
            system, excitation, treatment, t0=t0, t1=t1, y0=y0, dt_out=dt_out,
            rtol=rtol, atol=atol, max_events=max_events, max_steps=max_steps,
            raise_on_failure=raise_on_failure,
        )

    tab = TABLEAUS[integrator]
    ka = system.kernel_arrays()
    exc = kernel_excitation(system, excitation)
    tcode = treatment.code
    tpar = np.array([treatment.kernel_param, getattr(treatment, "stick_level", 0.0)])
    if tcode == K.REGULARIZED:
        solver, evaluate, works = (K.rk_solve_regularized, K.evaluate_rows_regularized,
                                   K.work_integrals_regularized)
    else:
        solver, evaluate, works = (K.rk_solve_karnopp, K.evaluate_rows_karnopp,
                                   K.work_integrals_karnopp)
    A, B, C, E = (np.array(x) for x in (tab.a, tab.b, tab.c, tab.e))
    # tuples whose lengths are the sizes: the kernel is specialized (compiled, cached) per
    # structure, with n, m, r and the number of stages as compile-time constants
    dims = ((0,) * n, (0,) * system.n_friction, (0,) * system.n_inputs, (0,) * tab.n_stages)
    args = (dims, ka, exc, tpar, A, B, C, E, tab.error_order)
    _warm_up(solver, args, y0)
    tic = time.perf_counter()
    ts, ys, counts, status = solver(
        *args, t0, t1, y0, rtol, atol, first_step or 0.0, max_step, max_steps, record)
    wall = time.perf_counter() - tic
    hs = np.full(ts.size, np.nan)  # h = t_new - t exactly, so the differences are the steps
    if record:
        hs[1:] = np.diff(ts)
    u, du, acc, vrel, Ff = evaluate(ka, exc, tpar, ts, ys)
    mode = _modes(treatment, vrel, Ff, system.f_kinetic)
    stats = Stats(n_steps=int(counts[0]), n_rejected=int(counts[1]), nfev=int(counts[2]),
                  n_events=0, wall_time_s=wall, status=_STATUS[int(status)],
                  integrator=integrator)
    res = Result(
        system=system, excitation=excitation, treatment=treatment,
        t=ts, q=ys[:, :n], v=ys[:, n:], a=acc, u=u, du=du, vrel=vrel, Ff=Ff, mode=mode,
        h=hs, stats=stats, work=lambda: works(ka, exc, tpar, A, B, C, ts, ys, hs),
        settings=MappingProxyType({"rtol": rtol, "atol": atol, "record": record}),
    )
    if not stats.success and raise_on_failure:
        raise SolverError(f"{stats.message} (stopped at t = {ts[-1]:.9g} s of {t1:g} s, "
                          f"{stats.n_steps} steps)", status=stats.status, result=res)
    return res


_WARM: set = set()


def _warm_up(solver, args, y0) -> None:
    """Load (or compile) ``solver`` for this structure once per process with a one-step run,
    so that ``wall_time_s`` measures the solve, never numba's compilation or cache loading."""
    key = (solver, tuple(len(d) for d in args[0]))
    if key not in _WARM:
        solver(*args, 0.0, 1e-9, y0, 1e-3, 1e-6, 0.0, math.inf, 1, False)
        _WARM.add(key)


def kernel_excitation(system: System, excitation) -> tuple:
    """``(kind, data, delays)`` as the kernels read them (writable, C-contiguous copies)."""
    kind, data = excitation.kernel_arrays()
    return (kind, np.array(data, dtype=float, order="C"),
            np.array(system.input_delays, dtype=float))


def _modes(treatment, vrel, Ff, f_kinetic) -> np.ndarray:
    """0 stick, ±1 slip. Karnopp: inside the band; tanh: ``|Ff| < stick_level FslipMax``."""
    sgn = np.where(vrel > 0, 1, -1).astype(np.int8)
    if isinstance(treatment, Karnopp):
        stuck = np.abs(vrel) < treatment.eta
    else:
        stuck = np.abs(Ff) < treatment.stick_level * f_kinetic
    return np.where(stuck, 0, sgn).astype(np.int8)


def _check_span(t_span) -> tuple[float, float]:
    try:
        if np.ndim(t_span) == 0:
            t0, t1 = 0.0, float(t_span)
        else:
            t0, t1 = (float(x) for x in t_span)
    except (TypeError, ValueError):
        raise ModelError(f"`t_span` ({t_span!r}) must be an end time or (t0, t1) in s.") from None
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        raise ModelError(
            f"`t_span` ({t_span!r}) must have finite t0 < t1 (end time > start, in s)."
        )
    return t0, t1


def _check_count(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ModelError(f"`{name}` ({value!r}) must be a positive integer.")
    return int(value)
