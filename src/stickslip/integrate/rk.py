"""Driver of the Runge-Kutta family (`Regularized`, `Karnopp`, `LuGreModel`, `DahlModel`):
arrays in, `RunOutput` out.

The compiled kernels are in ``_rk.py``; this module picks the treatment's specialization,
loads it once per process (`_warm.once`), times the compiled solve and evaluates the rows
(forces, modes) outside the timed region.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..excitation import kernel_input
from ..result import RunOutput
from ..errors import ModelError
from ..treatments import DahlModel, Karnopp, LuGreModel, Regularized
from . import _rk
from ._inputs import input_scales
from ._warm import once, readonly
from .tableau import TABLEAUS

#: treatment class -> (solver, treatment code): the compiled specializations of the solver
#: (the rows and works kernels, outside the timed solve, serve every code)
_KERNELS = {
    Regularized: (_rk.rk_solve_regularized, _rk.REGULARIZED),
    Karnopp: (_rk.rk_solve_karnopp, _rk.KARNOPP),
    LuGreModel: (_rk.rk_solve_dynamic, _rk.DYNAMIC),
    DahlModel: (_rk.rk_solve_dynamic, _rk.DYNAMIC),
}
#: the dynamic models: one internal state per friction element
DYNAMIC = (LuGreModel, DahlModel)
#: the general specializations: load-dependent friction, Stribeck and viscous slip laws
_KERNELS_LOADED = {
    Regularized: (_rk.rk_solve_regularized_loaded, _rk.REGULARIZED_LOADED),
    Karnopp: (_rk.rk_solve_karnopp_loaded, _rk.KARNOPP_LOADED),
}


#: a step turns the fastest input harmonic by at most this angle (rad)
INPUT_TURN = 0.5
#: Karnopp: in the outer half of the band the stick force draws the relative velocity back to
#: the inner half at this fraction of the structure's fastest rate (the highest natural
#: frequency or input harmonic, rad/s): target relative acceleration
#: ``-rate (|vrel| - eta/2) sign(vrel)`` there, 0 inside (the seed's rule). With the seed's rule
#: everywhere a velocity that enters the band stays where it entered, at the band's edge, and
#: the rounding of every step crosses the discontinuity there: a one-mass case took 10^7 steps
#: for 0.7 s at rtol 1e-10 (`benchmarks/fuzz.py`, a draw of 1900-1999)
KARNOPP_RELAX = 0.5


def input_step_bound(ki) -> float:
    """The longest step the input's content allows (s): ``INPUT_TURN / w_max`` of its highest
    harmonic, and the shortest piece of its piecewise cubic. While elements stick nothing in
    the error estimate sees the input oscillate, so without this bound an integrator can step
    over whole periods of the track (a step of 0.32 s over a 0.26 s period was measured)."""
    w, shortest = input_scales(ki)
    return min(INPUT_TURN / w if w > 0.0 else math.inf, shortest)


def _parameters(treatment, system, exc, t_span) -> np.ndarray:
    """The kernels' ``tpar``: ``[C, stick_level]``, the dynamic models' four, or Karnopp's
    ``[eta, rate]`` (``rate``: `KARNOPP_RELAX` times the fastest natural frequency or input
    harmonic, or ``1 / t_span``)."""
    if isinstance(treatment, Regularized):
        return np.array([treatment.C, treatment.stick_level])
    if isinstance(treatment, LuGreModel):
        return np.array([treatment.sigma0, treatment.sigma1, treatment.v_stribeck, 0.0])
    if isinstance(treatment, DahlModel):
        return np.array([treatment.sigma0, treatment.alpha, 0.0, 1.0])
    w, _ = input_scales(exc)
    return np.array([treatment.eta,
                     KARNOPP_RELAX * max(system.omega_max, w, 1.0 / t_span)])


def _internal_state(system, treatment, s):
    """The initial state and absolute tolerances extended by the dynamic models' internal
    states (zero at the start: unloaded bristles), each with a tolerance of ``ATOL_PER_SCALE``
    times its scale (the pre-sliding deflection ``fs / sigma0`` in m for LuGre, the force
    ``fs`` in N for Dahl)."""
    if not isinstance(treatment, DYNAMIC):
        return s.y0, s.atol
    from ..simulate import ATOL_PER_SCALE

    if system.learned.any():
        raise ModelError(f"{type(treatment).__name__} uses the elements' Stribeck curves; "
                         f"{system.friction_names[int(np.argmax(system.learned))]!r} has a "
                         "learned slip law: use Exact, Karnopp or Regularized for it.")
    if system.loaded.any():
        raise ModelError(f"{type(treatment).__name__} needs constant friction limits; "
                         f"{system.friction_names[int(np.argmax(system.loaded))]!r} is "
                         "load-dependent: use Karnopp, Regularized or Exact for it.")
    scale = system.mu_static / (treatment.sigma0 if isinstance(treatment, LuGreModel)
                                else 1.0)
    m = system.n_friction
    return (np.concatenate([s.y0, np.zeros(m)]),
            np.concatenate([s.atol, ATOL_PER_SCALE * scale]))


def solve(system, excitation, treatment, s) -> RunOutput:
    """Integrate with the explicit RK pair ``s.integrator`` (``s``: `simulate`'s checked
    settings)."""
    try:
        general = not isinstance(treatment, DYNAMIC) and (
            system.loaded.any() or system.nonlinear_slip.any())
        solver, tcode = (_KERNELS_LOADED if general else _KERNELS)[type(treatment)]
    except KeyError:
        raise TypeError(f"no Runge-Kutta kernel for {type(treatment).__name__}") from None
    tab = TABLEAUS[s.integrator]
    km = system.kernel_model()
    y0, atol = _internal_state(system, treatment, s)
    exc = kernel_input(excitation, system.input_delays)
    tpar = _parameters(treatment, system, exc, s.t1 - s.t0)
    # the tableau extended by the new state as stage n_stages (row B, node 1: FSAL), the form
    # `_rk._rk_solve`'s stage loop takes
    A = np.vstack([tab.a, tab.b])
    B, E = np.array(tab.b), np.array(tab.e)
    C = np.append(tab.c, 1.0)
    # one compiled signature for every structure: sizes are run-time values (a kernel
    # specialized per shape ran 11 % faster on the seed's tanh case but compiled for 15-30 s
    # for every new shape)
    args = (km, exc, tpar, A, B, C, E, tab.error_order)
    once(solver,
         lambda: solver(*args, 0.0, 1e-9, y0, 1e-3, atol, 0.0, math.inf, 1, False))
    h_max = min(s.max_step, input_step_bound(exc))
    tic = time.perf_counter()
    run = solver(*args, s.t0, s.t1, y0, s.rtol, atol, s.first_step or 0.0, h_max,
                 s.max_steps, s.record)
    wall = time.perf_counter() - tic
    ts, ys = run.ts, run.ys
    hs = np.full(ts.size, np.nan)  # h = t_new - t exactly, so the differences are the steps
    if s.record:
        hs[1:] = np.diff(ts)
    rows = _rk.evaluate_rows(km, exc, tcode, tpar, ts, ys)
    return RunOutput(
        t=ts, y=ys, a=rows.acc, u=rows.u, du=rows.du, vrel=rows.vrel, Ff=rows.Ff,
        mode=_modes(treatment, rows.vrel, rows.Ff,
                    system.kinetic_force(ys[:, :2 * system.n_dof], rows.u, rows.du)), h=hs,
        work=lambda: _rk.work_integrals(km, exc, tcode, tpar, A, B, C, *readonly(ts, ys, hs)),
        n_steps=run.n_steps, n_rejected=run.n_rejected, nfev=run.nfev, wall_time_s=wall,
        status=run.status, integrator=s.integrator, t_stop=float(ts[-1]),
        settings={"rtol": s.rtol, "atol": atol.tolist(), "record": s.record, "max_step": h_max},
        detail=f"{run.n_steps} steps",
    )


def _modes(treatment, vrel, Ff, f_kinetic) -> np.ndarray:
    """0 stick, ±1 slip. Karnopp: inside the band; tanh: ``|Ff| < stick_level FslipMax``
    (``f_kinetic``: the kinetic force at each row, (N, m))."""
    sgn = np.where(vrel > 0, 1, -1).astype(np.int8)
    if isinstance(treatment, Karnopp):
        stuck = np.abs(vrel) < treatment.eta
    elif isinstance(treatment, DYNAMIC):
        stuck = np.abs(vrel) < treatment.stick_velocity
    else:
        stuck = np.abs(Ff) < treatment.stick_level * f_kinetic
    return np.where(stuck, 0, sgn).astype(np.int8)
