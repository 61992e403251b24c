"""Parameter sweeps: many `simulate` runs on a grid of named axes, as one `xarray.Dataset`.

``sweep(axes, treatments, system=..., excitation=...)`` runs any system factory x any excitation
factory x treatments over named parameter axes (each axis routed to the system, the excitation,
the treatments or the solver by its name, see `plan`). For every point it records what the seed
compares (its §3.4 and Figure 8): the wall time of the compiled solve, the kernel's counters, the
stick fraction of every friction element, the largest ``|q|`` of every DOF and ``|Ff|`` of every
element, and the run's status. ``docs/study.md`` documents every variable.

The package: `plan` (axes, routing, canonical keys), `point` (one simulation and its metrics),
`engines` (local processes, Dask), `journal` (resumable append-only record), `dataset` (the
xarray schema, netCDF/Zarr IO).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..errors import ModelError
from ..excitation import Harmonic
from ..model.presets import seed_2dof
from .dataset import assemble, check_out, netcdf_engine, open_sweep, write_dataset
from .engines import Dask, Engine, Processes, batch_size_for, execute
from .journal import Journal, read_journal
from .plan import SOLVER_SETTINGS, make_plan, omega_grid
from .point import build_excitation, build_system, run_point

__all__ = ["sweep", "omega_grid", "Processes", "Dask", "open_sweep", "read_journal",
           "write_dataset", "run_point", "SOLVER_SETTINGS"]


def sweep(
    axes: Mapping[str, Sequence],
    treatments: Sequence[str] = ("tanh", "karnopp"),
    *,
    system: Callable[..., Any] = seed_2dof,
    excitation: Callable[..., Any] = Harmonic,
    fixed: Mapping[str, Any] | None = None,
    t_end: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    integrator: str | None = None,
    max_steps: int | None = None,
    record: bool = True,
    repeat: int = 1,
    min_time_s: float = 0.0,
    engine: Engine | None = None,
    out: str | os.PathLike | None = None,
    journal: str | os.PathLike | None = None,
    resume: bool = True,
    progress: bool = True,
    batch_size: int | None = None,
):
    """Simulate every point of a grid and collect the seed's comparison quantities.

    Parameters
    ----------
    axes : mapping of name to values
        The grid, one dimension per name, in order, e.g. ``{"amplitude": [0.002, 0.02],
        "omega": omega_grid(1, 100, 500)}``. A name is a keyword of ``system`` and/or of
        ``excitation``, a treatment parameter (``C``, ``stick_level``, ``eta``, ``dt_out``, ...)
        or a solver setting (``t_end``, ``rtol``, ``atol``, ``integrator``, ``max_steps``); a
        prefix (``system.``, ``excitation.``, ``treatment.``, ``solver.``) routes it explicitly.
        A point that does not depend on a parameter (``eta`` for tanh) is computed once and
        repeated along that dimension.
    treatments : sequence of names
        Friction treatments from the registry (``"tanh"``, ``"karnopp"``, ``"exact"``).
    system, excitation : callable
        Factories: ``system(**params) -> System`` (default `seed_2dof`) and
        ``excitation(**params)`` (default `Harmonic`, i.e. ``amplitude`` and ``omega``).
        Module-level functions or classes (picklable) for process and Dask engines.
    fixed : mapping, optional
        Values of parameters that are not swept, routed like the axes (e.g. ``{"C": 9000}``).
    t_end, rtol, atol, integrator, max_steps
        Solver settings of every run (each starts at rest at t = 0; defaults rtol 1e-8, atol
        scaled to each run's motion as in `simulate`, RK23, 10 million steps; the seed's study
        passes its published atol 1e-6). ``t_end`` is required (here, in ``fixed`` or as an
        axis).
    record : bool
        Record every row (default), needed for ``stick_fraction``, ``max_abs_y`` and
        ``max_abs_Ff``. With False only the counters and the wall time are computed (about half
        the cost); the three metrics are then NaN.
    repeat, min_time_s
        Timing: each point is solved ``repeat`` times, and again (up to 20 times) while the total
        timed solve is below ``min_time_s``; ``wall_time_s`` is the median. Counters are those of
        the first run (the kernels are deterministic).
    engine : Processes or Dask, optional
        Where to run (default ``Processes()``: all local cores).
    out : path, optional
        Write the dataset there: netCDF-4 (``.nc``) or Zarr (``.zarr``), atomically.
    journal : path, optional
        The append-only journal of finished points (JSON lines); default
        ``<out>.journal.jsonl`` when ``out`` is given, none otherwise.
    resume : bool
        Reuse the points already in the journal (default). False starts the journal afresh.
    progress : bool
        Show a progress bar with rate and ETA on stderr.
    batch_size : int, optional
        Points per task (default: about 16, a multiple of the number of treatments).

    Returns
    -------
    xarray.Dataset
        Dims ``treatment, <axes...>`` and ``element``/``dof`` for per-element/per-DOF
        variables (named from the system); variables ``wall_time_s, n_steps, n_rejected, nfev,
        n_events, stick_fraction, max_abs_y, max_abs_Ff, t_reached_s, n_timed, status,
        message``; units in each variable's ``attrs["units"]``. ``attrs["n_computed"]`` and
        ``attrs["n_reused"]`` count the points computed by this call and taken from the journal.

    Examples
    --------
    >>> from stickslip import sweep, omega_grid, Processes
    >>> ds = sweep({"amplitude": [0.02], "omega": omega_grid(1, 100, 5)}, ["karnopp"],
    ...            t_end=1.0, engine=Processes(1), progress=False)
    >>> ds.nfev.dims
    ('treatment', 'amplitude', 'omega')
    """
    from .. import __version__

    fixed = dict(fixed or {})
    for name, value in (("t_end", t_end), ("rtol", rtol), ("atol", atol),
                        ("integrator", integrator), ("max_steps", max_steps)):
        if value is not None:
            if name in fixed or name in (axes or {}):
                raise ModelError(f"`{name}` is given twice (keyword and axes/fixed).")
            fixed[name] = value
    plan = make_plan(axes=axes, treatments=treatments, system=system, excitation=excitation,
                     fixed=fixed, record=record, repeat=repeat, min_time_s=min_time_s)
    engine = Processes() if engine is None else engine
    if not isinstance(engine, Processes | Dask):
        raise ModelError(f"`engine` ({engine!r}) must be Processes(...) or Dask(...).")
    # every distinct model and excitation is built (and so checked) before any computation;
    # all models must have the same DOFs and friction elements (the dataset's dims)
    first = None
    c0 = plan.configs[plan.order[0]]
    for sp in {_json(c["system_params"]) for c in plan.configs.values()}:
        s = build_system(plan.system, _unjson(sp), c0["system"])
        if first is None:
            first = s
        elif (s.dof_names, s.friction_names) != (first.dof_names, first.friction_names):
            raise ModelError("`system` must give the same DOFs and friction elements for every "
                             "value of the parameters swept.")
    for ep in {_json(c["excitation_params"]) for c in plan.configs.values()}:
        build_excitation(plan.excitation, _unjson(ep), c0["excitation"])
    out_path = check_out(out)
    jpath = Path(journal) if journal is not None else (
        out_path.with_name(out_path.name + ".journal.jsonl") if out_path is not None else None)

    done: dict[str, dict] = {}
    if jpath is not None:
        if resume:
            done = read_journal(jpath)
        else:
            with contextlib.suppress(FileNotFoundError):
                jpath.unlink()
    todo = [(k, plan.configs[k]) for k in plan.order if k not in done]
    n_reused = len(plan.order) - len(todo)

    tic = time.perf_counter()
    if todo:
        bs = batch_size_for(batch_size, len(todo), engine, len(plan.treatments))
        batches = [todo[i:i + bs] for i in range(0, len(todo), bs)]
        runs = execute(engine, plan, batches)
        preload = None
        with contextlib.closing(runs), Journal(jpath) as jr, \
                _progress(len(todo), progress) as bar:
            for results in runs:
                for key, res in results:
                    done[key] = res
                jr.append(results, plan.configs)
                bar.update(len(results))
                if preload is None:  # the workers run by now: no fork after this import
                    preload = threading.Thread(
                        target=_import_io, daemon=True,
                        args=(out_path if isinstance(engine, Processes) else None,))
                    preload.start()
        if preload is not None:
            preload.join()
    elapsed = time.perf_counter() - tic

    ds = assemble(plan, done, first, __version__)
    ds.attrs.update({
        "n_points": len(plan.order), "n_computed": len(todo), "n_reused": n_reused,
        "engine": engine.describe(), "elapsed_s": elapsed,
    })
    if out_path is not None:
        write_dataset(ds, out_path)
    return ds


def _import_io(out_path) -> None:
    """Import xarray and warm the netCDF writer (a one-variable dataset written to memory)
    while the workers compute, instead of after them (measured: 0.4 s less at the end); not
    on Dask, where xarray would lock the in-memory file through the cluster."""
    with contextlib.suppress(Exception):
        import io

        import numpy as np
        import xarray as xr

        if out_path is not None and out_path.suffix != ".zarr":
            ds = xr.Dataset({"x": ("d", np.zeros(1)), "s": ("d", np.array(["a"]))})
            ds.to_netcdf(io.BytesIO(), engine=netcdf_engine())


def _json(d) -> str:
    import json

    return json.dumps(d, sort_keys=True)


def _unjson(s: str) -> dict:
    import json

    return json.loads(s)


@contextlib.contextmanager
def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    bar = tqdm(total=total, unit="pt", desc="sweep", file=sys.stderr, disable=not enabled,
               smoothing=0.05, mininterval=0.5, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
