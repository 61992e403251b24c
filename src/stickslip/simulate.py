"""The one verb: ``simulate(system, excitation, treatment, *, t_span, ...) -> Result``.

`simulate` checks what every treatment uses (time span, initial state, tolerances and step
controls of the integrators, ``record``), then hands the run to the driver of the treatment's
solver family (``integrate/rk.py`` or ``integrate/exact.py``, named by the treatment class's
``solver``) and makes the `Result` from its output (`result.build_result`). Options that belong
to one treatment live on it (e.g. ``Exact(dt_out=...)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ModelError, SolverError, check_count, check_positive
from .excitation import is_excitation
from .integrate import exact as _exact
from .integrate import rk as _rk
from .integrate.tableau import TABLEAUS
from .model.system import System
from .result import Result, build_result
from .treatments import TREATMENTS, is_treatment

#: solver family (a treatment class's ``solver``) -> driver
DRIVERS = {"rk": _rk.solve, "exact": _exact.solve}


@dataclass(frozen=True, slots=True)
class Settings:
    """`simulate`'s arguments, checked: what a driver reads."""

    t0: float
    t1: float
    y0: np.ndarray
    rtol: float
    atol: np.ndarray  # (2n,): one per state component
    integrator: str
    first_step: float | None
    max_step: float
    max_steps: int
    record: bool


def simulate(
    system: System,
    excitation,
    treatment,
    *,
    t_span,
    rtol: float = 1e-8,
    atol=None,
    integrator: str = "rk23",
    q0=None,
    v0=None,
    first_step: float | None = None,
    max_step: float = math.inf,
    max_steps: int = 10_000_000,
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
        How friction is treated (its own options, e.g. ``Exact(dt_out=1e-4)``, live on it).
    t_span : float or (float, float)
        End time, or ``(t0, t1)``, in s.
    rtol : float
        Relative tolerance of the adaptive Runge-Kutta integrators (default: the seed's RelTol
        1e-8). For `Exact` it is used only by numerical propagation, like ``atol``.
    atol : float, array_like (2n,) or None
        Absolute tolerance: one number, or one per state component (displacements, then
        velocities). Default None: scaled to the motion, ``1e-5 X`` for displacements and
        ``1e-5 V`` for velocities, where X and V are the track's displacement and velocity
        amplitudes (or the initial state's, if larger; `motion_scales`). A fixed absolute
        tolerance does not fit every problem: MATLAB's 1e-6 (the seed's setting, which its
        study keeps) is 5e-5 of the seed's 20 mm track, but on a 0.1 mm track it let the
        energy balance miss by 86 % (tanh). The values used are ``Result.settings["atol"]``.
    integrator : {"rk23", "rk45"}
        Bogacki-Shampine 3(2) (MATLAB ode23, scipy RK23) or Dormand-Prince 5(4).
    q0, v0 : array_like (n,), optional
        Initial displacements and velocities; default: at rest (zeros).
    first_step, max_step, max_steps
        Step-size controls as in scipy's ``solve_ivp`` (default: automatic initial step, no
        maximum step, 10 million steps; for `Exact`, ``max_steps`` bounds its cells). The
        Runge-Kutta treatments never step over the input: their step is also at most
        ``0.5 / w_max`` of its highest harmonic and its shortest polynomial piece (while
        elements stick nothing else in the error estimate sees the track oscillate); the bound
        used is ``Result.settings["max_step"]``.
    record : bool
        Keep every row (default). With False only the first and last rows are kept, for every
        treatment (for sweeps, where only counters matter); time-history queries then refuse.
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
    if not is_excitation(excitation):
        raise ModelError(
            f"`excitation` ({excitation!r}) must be a Harmonic, HarmonicSum or SampledTrack."
        )
    if not is_treatment(treatment):
        names = ", ".join(f"{c.__name__} ({n!r})" for n, c in TREATMENTS.items())
        raise ModelError(f"`treatment` ({treatment!r}) must be one of {names}.")
    settings = _settings(system, excitation, t_span, rtol, atol, integrator, q0, v0, first_step,
                         max_step, max_steps, record)
    run = DRIVERS[type(treatment).solver](system, excitation, treatment, settings)
    res = build_result(system, excitation, treatment, run)
    if not res.stats.success and raise_on_failure:
        raise SolverError(f"{res.stats.message} (stopped at t = {run.t_stop:.12g} s of "
                          f"{settings.t1:g} s, {run.detail})", status=res.stats.status,
                          result=res)
    return res


def _settings(system, excitation, t_span, rtol, atol, integrator, q0, v0, first_step, max_step,
              max_steps, record) -> Settings:
    t0, t1 = _check_span(t_span)
    rtol = check_positive("rtol", rtol, "the relative tolerance")
    if not isinstance(integrator, str) or integrator not in TABLEAUS:
        raise ModelError(f"`integrator` ({integrator!r}) must be one of {sorted(TABLEAUS)}.")
    if first_step is not None:
        first_step = check_positive("first_step", first_step, "the initial step in s")
    if isinstance(max_step, bool | str):
        raise ModelError(f"`max_step` ({max_step!r}) must be a number > 0 (inf: no limit).")
    try:
        max_step = float(max_step)
    except (TypeError, ValueError):
        raise ModelError(f"`max_step` ({max_step!r}) must be a number > 0 (inf: no limit).") \
            from None
    if not max_step > 0:
        raise ModelError(f"`max_step` ({max_step!r}) must be > 0 (use inf for no limit).")
    max_steps = check_count("max_steps", max_steps)
    if not isinstance(record, bool | np.bool_):
        raise ModelError(f"`record` ({record!r}) must be True or False.")
    n = system.n_dof
    y0 = np.zeros(2 * n)
    for name, val, sl in (("q0", q0, slice(0, n)), ("v0", v0, slice(n, 2 * n))):
        if val is not None:
            try:
                arr = np.asarray(val, dtype=float).ravel()
            except (TypeError, ValueError):
                arr = None
            if arr is None or arr.size != n or not np.all(np.isfinite(arr)):
                raise ModelError(f"`{name}` ({val!r}) must hold {n} finite values, one per DOF "
                                 f"{system.dof_names}.")
            y0[sl] = arr
    atol = _atol(atol, rtol, excitation, y0, n)
    return Settings(t0=t0, t1=t1, y0=y0, rtol=rtol, atol=atol, integrator=integrator,
                    first_step=first_step, max_step=max_step, max_steps=max_steps,
                    record=bool(record))


#: the default absolute tolerance per unit of the motion's scale (see `motion_scales`)
ATOL_PER_SCALE = 1e-5


def motion_scales(excitation, y0, n: int) -> tuple[float, float]:
    """``(X, V)``: the scales of the motion's displacements (m) and velocities (m/s) that the
    run's inputs set -- the track's amplitude (the sum of its harmonics' amplitudes plus the
    largest value of its polynomial part), its velocity amplitude likewise, and the initial
    state. Where one of them is 0 the other stands for it; both 0 (nothing moves): 0.1, so
    that the default tolerance is then MATLAB's 1e-6."""
    h = np.asarray(excitation.harmonics(), dtype=float).reshape(-1, 3)
    X = float(np.abs(h[:, 0]).sum())
    V = float(np.abs(h[:, 0] * h[:, 1]).sum())
    poly = excitation.polynomial()
    if poly is not None:
        coef = np.asarray(poly[1], dtype=float)
        X += float(np.abs(coef[:, 0]).max())
        V += float(np.abs(coef[:, 1]).max())
    X = max(X, float(np.abs(y0[:n]).max(initial=0.0)))
    V = max(V, float(np.abs(y0[n:]).max(initial=0.0)))
    if X == 0.0 and V == 0.0:
        return 0.1, 0.1
    return (X or V), (V or X)


def _atol(atol, rtol, excitation, y0, n) -> np.ndarray:
    """The absolute tolerances (2n,): given (a number, or one per state component), or by
    default ``ATOL_PER_SCALE`` times the motion's scales (`motion_scales`) -- displacements
    and velocities each against their own."""
    if atol is None:
        X, V = motion_scales(excitation, y0, n)
        return np.concatenate([np.full(n, ATOL_PER_SCALE * X), np.full(n, ATOL_PER_SCALE * V)])
    if np.ndim(atol) == 0:
        return np.full(2 * n, check_positive("atol", atol, "the absolute tolerance"))
    try:
        arr = np.array(atol, dtype=float).ravel()
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.size != 2 * n or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise ModelError(f"`atol` ({atol!r:.80}) must be a number > 0, or {2 * n} numbers > 0 "
                         "(one per displacement, then one per velocity), or None (scaled to "
                         "the motion).")
    return arr


def _check_span(t_span) -> tuple[float, float]:
    try:
        if isinstance(t_span, str | bytes | bool):
            raise TypeError
        if np.ndim(t_span) == 0:
            t0, t1 = 0.0, float(t_span)
        else:
            a, b = t_span
            if any(isinstance(x, str | bytes | bool) for x in (a, b)):
                raise TypeError
            t0, t1 = float(a), float(b)
    except (TypeError, ValueError):
        raise ModelError(f"`t_span` ({t_span!r}) must be an end time or (t0, t1) in s.") from None
    if not (math.isfinite(t0) and math.isfinite(t1)) or t1 <= t0:
        raise ModelError(
            f"`t_span` ({t_span!r}) must have finite t0 < t1 (end time > start, in s)."
        )
    return t0, t1
