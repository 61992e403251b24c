"""Driver of the `Exact` treatment: set-valued Coulomb friction, event to event.

Python side only: the arrays the kernels read (`ExactModel`, `ClosedInput`, `KernelInput`),
the checks that no input can make the solve run out of time resolution or memory, timing, and
the `RunOutput`. The one event loop is compiled (``_exact_loop.py``) once per propagator (each
entry point compiles only its own):
the closed form (``_closed_data.py`` per mode, ``_closed.py`` per cell: harmonic and
piecewise-polynomial inputs, exact) and DOP853 (``_numerical.py``,
``Exact(propagation="numerical")``, the cross-check). The method and its guarantees:
``docs/exact.md``.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict

import numpy as np

from ..errors import ModelError
from ..excitation import kernel_input
from ..result import RunOutput
from . import _exact_loop as EL
from . import _exact_rows as ER
from . import _numerical as NU
from ._closed_data import H_RHO, JMAX
from ._inputs import input_scales
from ._warm import once, readonly
from .contracts import EXACT_COUNTERS, EXACT_DIAG, ClosedInput, ExactModel

#: the address space the per-mode caches may reserve (level 1: every mode's rows; level 2:
#: the cached propagators of the modes that pay for them). 3^m modes exist, a run visits a
#: few hundred; memory is touched only for the slots a run fills, and kept for the next run
#: of the same shape (`workspace`)
LEVEL1_BYTES = 256e6
LEVEL2_BYTES = 256e6
MODE_SLOTS = (64, 1024)
LEVEL2_SLOTS = (4, 256)
#: the most memory the output rows may take before a run is refused
ROWS_BYTES = 4e9
#: workspaces (the per-mode caches' memory) kept per thread, one per structure shape: a run
#: reuses the pages the last run of its shape touched instead of faulting in fresh ones
WORKSPACES = 2
_LOCAL = threading.local()


def solve(system, excitation, treatment, s) -> RunOutput:
    """Event-driven simulation (``s``: `simulate`'s checked settings; ``rtol``/``atol`` are
    used by numerical propagation only).

    Rows on the grid ``t0, t0 + dt_out, ..., t1`` plus two rows (before/after) at every event
    (with ``record=False`` only the first and last rows); ``h`` is NaN throughout (the rows
    are not steps), ``is_event`` marks event rows.
    """
    nonlinear = system.nonlinear_slip.any()
    if nonlinear and treatment.propagation == "expm":
        name = system.friction_names[int(np.argmax(system.nonlinear_slip))]
        raise ModelError(
            f"friction element {name!r} has a Stribeck, viscous or learned slip law: "
            "its slip modes are nonlinear, without a closed form; use Exact() or "
            "Exact(propagation='numerical').")
    # a nonlinear slip mode is propagated numerically (DOP853, root finding on its dense
    # output); stick stays set-valued and the events exact to the integrator's tolerance
    prop = "numerical" if treatment.propagation == "numerical" or nonlinear else "expm"
    em = exact_model(system)
    ki = kernel_input(excitation, system.input_delays)
    ci = closed_input(ki, system.n_inputs)
    _check_grid(system, treatment, s, ki)
    y0 = np.array(s.y0, dtype=float)
    tr = treatment
    ws = workspace(em, ci, s.record, prop == "expm")
    if prop == "expm":
        args = (em, ki, ci)
        rest = (tr.max_events, s.max_steps, tr.max_chatter, tr.chatter_window, ws)
        kernel = EL.solve_closed
        integrator = "expm"
    else:
        tab = NU.dop853_tableau()
        hmax = H_RHO / _omega_c(system, ki, s.t0, s.t1)
        args = (em, ki, ci)
        rest = (tr.max_events, s.max_steps, tr.max_chatter, tr.chatter_window, ws,
                s.rtol, s.atol, hmax, tab)
        kernel = EL.solve_numerical
        integrator = "dop853"
    once(kernel, lambda: kernel(*args, 0.0, 1e-6, y0, 1e-6, s.record, *rest))
    tic = time.perf_counter()
    run = kernel(*args, s.t0, s.t1, y0, tr.dt_out, s.record, *rest)
    wall = time.perf_counter() - tic
    slots = cache_slots(em, ci, s.record)[0]  # (the rows' and works' mode caches)
    rows = ER.exact_rows(em, ki, run.ts, run.ys, run.modes, slots)
    counters = dict(zip(EXACT_COUNTERS, (int(c) for c in run.counters)))
    counters.update(zip(EXACT_DIAG, (float(d) for d in run.diag)))

    def works():  # on first access of Result.work (exact integrals over every row interval)
        rows_in = readonly(run.ts, run.ys, run.modes)  # one signature (`_warm.readonly`)
        if em.vd:  # nonlinear slip modes: the trapezoid over the rows
            return ER.row_works(em, ki, *rows_in, slots)
        return ER.exact_works(em, ki, ci, *rows_in, s.t1 - s.t0, slots, *ER.gauss_rules())

    settings = {"propagation": prop if prop == "numerical" else "expm", "dt_out": tr.dt_out,
                "record": s.record, "counters": counters}
    if prop == "numerical":
        settings.update(rtol=s.rtol, atol=s.atol.tolist())
    detail = f"{run.ev_t.size} events, {counters['cells']} steps"
    if run.status == EL.CHATTERING:
        detail = (f"{tr.max_chatter} mode selections followed each other within "
                  f"{tr.chatter_window:g} s at t = {float(run.t_stop):.12g} s; last elements "
                  f"switching: {_last_switching(system, run)}. The model may be degenerate or "
                  "`chatter_window`/`max_chatter` too strict. " + detail)
    n = system.n_dof
    return RunOutput(
        t=run.ts, y=np.ascontiguousarray(run.ys[:, :2 * n]), a=rows.acc, u=rows.u,
        du=rows.du, vrel=rows.vrel, Ff=rows.Ff, mode=run.modes, h=np.full(run.ts.size, np.nan),
        work=works, n_steps=counters["cells"], n_rejected=counters["rejected"],
        nfev=counters["nfev"], wall_time_s=wall, status=run.status, integrator=integrator,
        settings=settings, t_stop=float(run.t_stop), is_event=run.is_event,
        event_t=run.ev_t, event_element=run.ev_j, event_kind=run.ev_k, detail=detail,
    )


def workspace(em, ci, record, closed):
    """The per-mode caches for a run of this shape (`_exact_loop.ExactWorkspace`): the last
    one made in this thread for the same sizes, or a new one (the `WORKSPACES` most recent
    shapes are kept). Each run empties it before use, so a result never depends on the run
    before; what is kept is the memory. Fresh, a vehicle's caches fault in ~10 MB of pages
    per run: 21 % of a solve's perf samples were the kernel's page handling, and kept the
    solve is 5-9 % faster (the least of alternating runs)."""
    slots, slots2 = cache_slots(em, ci, record)
    n2 = 2 * em.n
    nx, N, ne = n2 + 1 + 4 * ci.R, ci.om.size, max(3 * em.m, 1)
    # the closed-form caches: one slot each for numerical propagation (which does not use them)
    cslots, slots2 = (slots, slots2) if closed else (1, 1)
    jrows = JMAX - 1 if (record and closed) else 1
    sizes = (em.n, em.m, em.nz, slots, cslots, slots2, nx, n2, N, ne, jrows)
    spaces = getattr(_LOCAL, "spaces", None)
    if spaces is None:
        spaces = _LOCAL.spaces = OrderedDict()
    ws = spaces.pop(sizes, None)  # a workspace is known by the sizes it was made with
    if ws is None:
        while len(spaces) >= WORKSPACES:
            spaces.popitem(last=False)
        ws = EL.new_workspace(*sizes)
    spaces[sizes] = ws
    return ws


def cache_slots(em, ci, record) -> tuple[int, int]:
    """Level-1 and level-2 cache slots: as many as ``LEVEL1_BYTES``/``LEVEL2_BYTES`` hold,
    within ``MODE_SLOTS``/``LEVEL2_SLOTS``."""
    n2, m, N = 2 * em.n, em.m, ci.om.size
    nx, ne, nsw = n2 + 1 + 4 * ci.R, max(3 * m, 1), 2 * N
    per1 = 8 * (m * em.nz + em.n * em.nz + ne * em.nz + 2 * ne + m * m  # mode rows
                + nx * nx + 2 * n2 * nsw + ne * (6 * nx + nsw + 3))  # closed-form data
    per2 = 8 * ((JMAX - 1 if record else 1) * n2 * (nx + 2 * N) + 2 * nx * nx + 2 * N)
    clamp = lambda v, lim: int(max(lim[0], min(lim[1], v)))  # noqa: E731
    return clamp(LEVEL1_BYTES // per1, MODE_SLOTS), clamp(LEVEL2_BYTES // per2, LEVEL2_SLOTS)


def exact_model(system) -> ExactModel:
    """The `ExactModel` of a System: its kernel rows with a constant column appended."""
    km = system.kernel_model()
    n, m, r, p, md = km.n, km.m, km.r, km.p, km.md
    # a Stribeck or viscous slip law: z gains one column per element, E_j, its slip force's
    # excess over the Coulomb level (`_modes.slip_columns`), before the constant
    vd = int(system.nonlinear_slip.any())
    base_z = 2 * n + 3 * r
    nz = base_z + (m if vd else 0) + 1
    L = np.zeros((km.L.shape[0], nz))
    L[:, :base_z] = km.L
    rows = lambda a, b: np.ascontiguousarray(L[a:b])  # noqa: E731
    const = lambda v: np.ascontiguousarray(  # noqa: E731
        np.column_stack([np.zeros((m, nz - 1)), np.asarray(v, float).reshape(m, 1)]))
    base = n + 3 * m
    c = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731
    # the normal force N = n0 + Nr . z (1 for a constant element) and the limits mu N
    Nz = const(km.n0)
    Nz[:, :base_z] = km.Nr
    Lk = km.fk[:, None] * Nz
    if vd:
        Lk[:, base_z:base_z + m] += np.eye(m)  # the slipping force fk N + E
    sl = np.vstack([km.sl, km.fs[None, :], km.fk[None, :]])  # (`_modes.slip_excess`)
    # dependent elements share their force in proportion to their limits at equilibrium
    wgt = np.maximum(system.fs_max, 1e-12 * max(float(system.fs_max.max(initial=0.0)), 1e-300))
    return ExactModel(
        A0=rows(0, n), Gz=rows(n, n + m), C0=rows(n + m, n + 2 * m), Ls=c(km.fs[:, None] * Nz),
        Lk=c(Lk), Nz=Nz, load=np.array(km.ld, np.int8),
        Vf=rows(n + 2 * m, n + 3 * m), Tf=rows(base, base + p), Tv=rows(base + p, base + 2 * p),
        Dv=rows(base + 2 * p, base + 2 * p + md), cd=c(km.cd), Wm=c(km.Wm), G=c(km.G),
        wgt=c(wgt), sl=c(sl), vd=vd, n=n, m=m, r=r, nz=nz)


def closed_input(ki, r) -> ClosedInput:
    """The `ClosedInput` of a `KernelInput`: its harmonics, and the knot times each channel
    sees."""
    R = r if ki.knots.size else 0
    bk = np.ascontiguousarray(ki.knots[None, :] + ki.delays[:R, None]) if R else \
        np.zeros((0, 0))
    return ClosedInput(ki.om, ki.Om, ki.knots, ki.coef, bk, ki.delays, R)


def _omega_c(system, ki, t0, t1) -> float:
    """Highest undamped natural frequency of the friction-free structure, or the highest track
    harmonic, or ``1 / (t1 - t0)`` (rad/s)."""
    w, shortest = input_scales(ki)
    return max(system.omega_max, 1.0 / (t1 - t0), w, 1.0 / shortest)


def _check_grid(system, treatment, s, ki) -> None:
    """Refuse, before any memory is taken, a run the time resolution or the memory cannot
    carry: cells shorter than the spacing of floating-point times, an output interval below
    it, or more output rows than ``ROWS_BYTES`` hold."""
    tmax = max(abs(s.t0), abs(s.t1))
    res = 1e3 * np.spacing(tmax) if tmax > 0 else 0.0
    if treatment.dt_out <= res:
        raise ModelError(
            f"`dt_out` ({treatment.dt_out:g} s) is below the time resolution at t = {tmax:g} s "
            f"({np.spacing(tmax):.3g} s between representable times): increase dt_out or "
            "shift `t_span` towards 0.")
    h = H_RHO / _omega_c(system, ki, s.t0, s.t1)
    if h <= res:
        raise ModelError(
            f"`t_span` ({s.t0:g}, {s.t1:g}) s: near t = {tmax:g} s the representable times are "
            f"{np.spacing(tmax):.3g} s apart, too coarse for this structure's fastest motion "
            f"(cells of {h:.3g} s): shorten the span or shift it towards 0.")
    if s.record:
        rows = (s.t1 - s.t0) / treatment.dt_out + 1
        per_row = 8 * (1 + 2 * system.n_dof + 2 * system.n_inputs + system.n_dof
                       + 3 * system.n_friction) + system.n_friction
        if rows * per_row > ROWS_BYTES:
            raise ModelError(
                f"`t_span`/`dt_out` asks for {rows:.3g} output rows ({rows * per_row / 1e9:.3g} "
                f"GB): increase dt_out (Exact(dt_out=...)) or run with record=False.")


def _last_switching(system, run) -> str:
    if not run.ev_t.size:
        return "none"
    from ..codes import EVENT_KINDS

    names = system.friction_names
    return ", ".join(f"{names[int(j)]}->{EVENT_KINDS[int(k)]}"
                     for j, k in zip(run.ev_j[-6:], run.ev_k[-6:]))
