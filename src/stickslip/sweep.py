"""Parameter sweeps: many `simulate` runs on a grid, as one `xarray.Dataset`.

``sweep(omega, amplitude, treatments, params=...)`` runs the seed's 2-DOF system (or any
`System` factory) on the grid ``treatment x amplitude x omega x <params>`` and records, for every
point, what the seed compares (its §3.4 and Figure 8): the wall time of the compiled solve, the
kernel's counters (accepted and rejected steps, right-hand-side evaluations, events), the stick
fraction of every friction element, the largest ``|y|`` of every DOF and ``|Ff|`` of every
element, and the run's status. `docs/study.md` documents every variable.

Execution
---------
* `Processes` (default): local worker processes, all cores. Points are sent in small batches
  (amortizing the per-task overhead), pairs of treatments at the same ``(amplitude, omega)``
  kept together in one batch so that they are timed under the same machine conditions.
* `Dask`: a Dask distributed cluster -- an existing one (``address``) or a `LocalCluster`
  started for the sweep (``n_workers``). Workers need stickslip installed.

Resumable: with a journal (by default ``<out>.journal.jsonl`` next to ``out``) every finished
batch is appended to the journal as soon as it returns, so a killed run loses at most the
batches in flight, and a rerun computes only the points the journal does not hold. A point is
identified by *every* setting that affects it (treatment and its parameters, amplitude, omega,
model parameters, tolerances, ...), so one journal can serve sweeps that overlap.

A point that fails (step limit, step size underflow, ...) is recorded with its ``status``; it does
not stop the sweep.
"""

from __future__ import annotations

import contextlib
import inspect
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ModelError, check_positive
from .model.presets import seed_2dof

JOURNAL_FORMAT = "stickslip.sweep.journal"
JOURNAL_VERSION = 1

#: Treatments a sweep knows, by name, and the parameters each one depends on.
TREATMENT_PARAMS: dict[str, tuple[str, ...]] = {
    "tanh": ("C", "stick_level"),
    "karnopp": ("eta",),
    "exact": ("dt_out",),
}

#: Settings of every point that can also be swept (``params``), with their units.
SOLVER_PARAMS = ("t_end", "rtol", "atol", "integrator", "max_steps")

UNITS: dict[str, str] = {
    "omega": "rad/s", "amplitude": "m", "t_end": "s", "rtol": "1", "atol": "1 (m, m/s)",
    "integrator": "", "max_steps": "1", "C": "s/m", "stick_level": "1", "eta": "m/s",
    "dt_out": "s", "m1": "kg", "m2": "kg", "k1": "N/m", "k2": "N/m", "fs_max1": "N",
    "fs_max2": "N", "f_slip1": "N", "f_slip2": "N", "c1": "N s/m", "c2": "N s/m",
}

LONG_NAMES: dict[str, str] = {
    "omega": "track angular frequency", "amplitude": "track amplitude A",
    "treatment": "friction treatment", "t_end": "end time", "rtol": "relative tolerance",
    "atol": "absolute tolerance", "C": "tanh steepness", "eta": "Karnopp stick band half-width",
    "stick_level": "tanh stick level (fraction of FslipMax read as stick)",
    "dt_out": "output interval of the exact treatment", "m1": "bogie mass",
    "m2": "half carbody mass", "k1": "primary stiffness", "k2": "secondary stiffness",
    "fs_max1": "primary static friction limit", "fs_max2": "secondary static friction limit",
}

_RESERVED = ("treatment", "amplitude", "omega", "element", "dof")


# -- engines ---------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Processes:
    """Run the sweep in local worker processes.

    Parameters
    ----------
    workers : int or None
        Number of worker processes; ``None`` (default): one per core (``os.cpu_count()``);
        ``1``: in this process, no pool (the lowest overhead, and the most faithful timings on a
        busy machine).
    """

    workers: int | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and (
            isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1
        ):
            raise ModelError(
                f"`workers` ({self.workers!r}) must be a positive integer or None (all cores)."
            )

    @property
    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def describe(self) -> str:
        n = self.n_workers
        return "in-process" if n == 1 else f"{n} local processes"


@dataclass(frozen=True, slots=True)
class Dask:
    """Run the sweep on a Dask distributed cluster.

    Parameters
    ----------
    address : str or distributed.Client or None
        Scheduler address (``"tcp://host:8786"``) of an existing cluster, or a connected
        ``Client``. ``None``: start a ``LocalCluster`` with ``n_workers`` workers.
    n_workers : int or None
        Workers of the `LocalCluster` started when ``address`` is None (default: one per core).
    processes : bool
        `LocalCluster` workers are processes (default) or threads of this process (quick to
        start; the compiled kernels hold the GIL, so threads run one at a time).
    """

    address: Any = None
    n_workers: int | None = None
    processes: bool = True

    def __post_init__(self) -> None:
        if self.n_workers is not None and (
            isinstance(self.n_workers, bool) or not isinstance(self.n_workers, int)
            or self.n_workers < 1
        ):
            raise ModelError(f"`n_workers` ({self.n_workers!r}) must be a positive integer.")
        if self.address is not None and self.n_workers is not None:
            raise ModelError(
                "`address` and `n_workers` of Dask exclude each other: connect to an existing "
                "cluster, or start a LocalCluster with n_workers workers."
            )

    def describe(self) -> str:
        if self.address is None:
            kind = "processes" if self.processes else "threads"
            return f"Dask LocalCluster ({self.n_workers or os.cpu_count()} {kind})"
        return f"Dask cluster at {getattr(self.address, 'scheduler', self.address)}"


Engine = Processes | Dask


# -- grids -----------------------------------------------------------------------------------
def omega_grid(omega_min: float, omega_max: float, n: int, grid: str = "log") -> np.ndarray:
    """``n`` angular frequencies (rad/s) from ``omega_min`` to ``omega_max``, both included.

    ``grid="log"`` (the seed's 500 log-spaced frequencies in 1-100 rad/s) or ``"linear"``.

    Examples
    --------
    >>> omega_grid(1.0, 100.0, 3).tolist()
    [1.0, 10.0, 100.0]
    """
    lo = check_positive("omega_min", omega_min, "the lowest angular frequency in rad/s")
    hi = check_positive("omega_max", omega_max, "the highest angular frequency in rad/s")
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ModelError(f"`n_omega` ({n!r}) must be a positive integer.")
    if hi < lo or (n > 1 and hi == lo):
        raise ModelError(
            f"`omega_max` ({hi!r}) must be > `omega_min` ({lo!r}) for a grid of {n} points."
        )
    if grid == "log":
        return np.geomspace(lo, hi, int(n))
    if grid == "linear":
        return np.linspace(lo, hi, int(n))
    raise ModelError(f"`grid` ({grid!r}) must be 'log' or 'linear'.")


# -- the sweep -------------------------------------------------------------------------------
def sweep(
    omega,
    amplitude=(0.002, 0.02),
    treatments: Sequence[str] = ("tanh", "karnopp"),
    *,
    params: Mapping[str, Sequence] | None = None,
    system: Callable[..., Any] = seed_2dof,
    t_end: float = 10.0,
    rtol: float = 1e-8,
    atol: float = 1e-6,
    integrator: str = "rk23",
    max_steps: int = 10_000_000,
    C: float = 9000.0,
    stick_level: float = 0.99,
    eta: float = 1e-6,
    dt_out: float = 1e-3,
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
    omega : array_like
        Track angular frequencies in rad/s (e.g. ``omega_grid(1, 100, 500)``).
    amplitude : array_like
        Track amplitudes A in m (default: the seed's 2 and 20 mm).
    treatments : sequence of {"tanh", "karnopp", "exact"}
        Friction treatments (`Regularized`, `Karnopp`, `Exact`).
    params : mapping of name to sequence, optional
        Further grid dimensions, one per name, in order: any keyword of ``system`` (for the
        seed: ``m1, m2, k1, k2, fs_max1, fs_max2, f_slip1, f_slip2, c1, c2``), a treatment
        parameter (``C``, ``stick_level``, ``eta``, ``dt_out``) or a solver setting (``t_end``,
        ``rtol``, ``atol``, ``integrator``, ``max_steps``). A name given here overrides the
        keyword of the same name. A point that does not depend on a parameter (``eta`` for
        tanh) is computed once and repeated along that dimension.
    system : callable
        ``system(**model_params) -> System``; default `seed_2dof`. Must be picklable (a
        module-level function) for process and Dask engines.
    t_end : float
        End time in s; every run starts at rest at t = 0.
    rtol, atol, integrator, max_steps
        Passed to `simulate` (the seed: RK23 at rtol 1e-8, atol 1e-6).
    C, stick_level, eta, dt_out
        Treatment parameters: `Regularized(C, stick_level)`, `Karnopp(eta)`, Exact's output
        interval.
    record : bool
        Record every step (default), needed for ``stick_fraction``, ``max_abs_y`` and
        ``max_abs_Ff``. With False only the counters and the wall time are computed (about half
        the cost); the three metrics are then NaN.
    repeat, min_time_s
        Timing: each point is solved ``repeat`` times, and again (up to 20 times) while the total
        timed solve is below ``min_time_s``; ``wall_time_s`` is the median. Counters are those of
        the first run (the kernels are deterministic).
    engine : Processes or Dask, optional
        Where to run (default ``Processes()``: all local cores).
    out : path, optional
        Write the dataset there: netCDF-4 (``.nc``; h5netcdf, or netCDF4 without h5py) or Zarr (``.zarr``, needs the
        ``zarr`` package), atomically.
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
        Dims ``treatment, amplitude, omega, <params...>`` and ``element``/``dof`` for
        per-element/per-DOF variables; variables ``wall_time_s, n_steps, n_rejected, nfev,
        n_events, stick_fraction, max_abs_y, max_abs_Ff, t_reached_s, n_timed, status,
        message``; units in each variable's ``attrs["units"]``. ``attrs["n_computed"]`` and
        ``attrs["n_reused"]`` count the points computed by this call and taken from the journal.

    Examples
    --------
    >>> from stickslip import sweep, omega_grid
    >>> ds = sweep(omega_grid(1, 100, 5), [0.02], ["karnopp"], t_end=1.0,
    ...            engine=Processes(1), progress=False)
    >>> ds.nfev.dims
    ('treatment', 'amplitude', 'omega')
    """
    import xarray as xr

    plan = _plan(
        omega=omega, amplitude=amplitude, treatments=treatments, params=params, system=system,
        fixed=dict(t_end=t_end, rtol=rtol, atol=atol, integrator=integrator,
                   max_steps=max_steps, C=C, stick_level=stick_level, eta=eta, dt_out=dt_out),
        record=record, repeat=repeat, min_time_s=min_time_s,
    )
    engine = Processes() if engine is None else engine
    if not isinstance(engine, Processes | Dask):
        raise ModelError(f"`engine` ({engine!r}) must be Processes(...) or Dask(...).")
    out_path = _check_out(out)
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
        bs = _batch_size(batch_size, len(todo), engine, len(plan.treatments))
        batches = [todo[i:i + bs] for i in range(0, len(todo), bs)]
        runs = _execute(engine, plan.system, batches, plan.treatments)
        with contextlib.closing(runs), _Journal(jpath) as jr, \
                _progress(len(todo), progress) as bar:
            for results in runs:
                for key, res in results:
                    done[key] = res
                jr.append(results, plan.configs)
                bar.update(len(results))
    elapsed = time.perf_counter() - tic

    ds = plan.assemble(done, xr)
    ds.attrs.update({
        "n_points": len(plan.order), "n_computed": len(todo), "n_reused": n_reused,
        "engine": engine.describe(), "elapsed_s": elapsed,
    })
    if out_path is not None:
        write_dataset(ds, out_path)
    return ds


# -- planning --------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Plan:
    treatments: tuple[str, ...]
    amplitude: np.ndarray
    omega: np.ndarray
    param_dims: tuple[tuple[str, np.ndarray], ...]
    system: Callable
    fixed: dict
    configs: dict            # key -> config (every setting of the point)
    order: tuple             # unique keys in computation order
    grid_keys: np.ndarray    # object array of keys, shape of the grid
    dof_names: tuple
    element_names: tuple
    record: bool
    repeat: int
    min_time_s: float

    def assemble(self, done: Mapping[str, dict], xr):
        shape = self.grid_keys.shape
        n_dof, n_el = len(self.dof_names), len(self.element_names)
        scalar_f = {k: np.full(shape, np.nan) for k in ("wall_time_s", "t_reached_s")}
        scalar_i = {k: np.full(shape, -1, dtype=np.int64)
                    for k in ("n_steps", "n_rejected", "nfev", "n_events", "n_timed")}
        status = np.empty(shape, dtype=object)
        message = np.empty(shape, dtype=object)
        sf = np.full(shape + (n_el,), np.nan)
        my = np.full(shape + (n_dof,), np.nan)
        mf = np.full(shape + (n_el,), np.nan)
        for idx in np.ndindex(shape):
            r = done.get(self.grid_keys[idx])
            if r is None:  # not computed (cannot happen after a complete run)
                status[idx], message[idx] = "missing", ""
                continue
            for k in scalar_f:
                scalar_f[k][idx] = r[k]
            for k in scalar_i:
                scalar_i[k][idx] = r[k]
            status[idx], message[idx] = r["status"], r["message"]
            for arr, name in ((sf, "stick_fraction"), (my, "max_abs_y"), (mf, "max_abs_Ff")):
                if r[name] is not None and len(r[name]) == arr.shape[-1]:
                    arr[idx] = r[name]
        dims = ("treatment", "amplitude", "omega") + tuple(n for n, _ in self.param_dims)
        coords = {
            "treatment": ("treatment", np.array(self.treatments, dtype=object),
                          {"long_name": LONG_NAMES["treatment"],
                           "description": "tanh: Regularized(C); karnopp: Karnopp(eta); "
                                          "exact: Exact() (set-valued Coulomb, event-driven)"}),
            "amplitude": ("amplitude", self.amplitude,
                          {"units": "m", "long_name": LONG_NAMES["amplitude"]}),
            "omega": ("omega", self.omega, {"units": "rad/s", "long_name": LONG_NAMES["omega"]}),
            "element": ("element", np.array(self.element_names, dtype=object),
                        {"long_name": "friction element (primary: bogie-track, "
                                      "secondary: carbody-bogie)"}),
            "dof": ("dof", np.array(self.dof_names, dtype=object),
                    {"long_name": "generalized coordinate (y1 bogie, y2 half carbody)"}),
        }
        for name, vals in self.param_dims:
            coords[name] = (name, vals, {"units": UNITS.get(name, ""),
                                         "long_name": LONG_NAMES.get(name, name)})
        V = lambda data, d, **attrs: (d, data, attrs)  # noqa: E731
        data_vars = {
            "wall_time_s": V(scalar_f["wall_time_s"], dims, units="s",
                             long_name="wall time of the compiled solve (median of n_timed runs)"),
            "n_steps": V(scalar_i["n_steps"], dims, units="1", long_name="accepted steps"),
            "n_rejected": V(scalar_i["n_rejected"], dims, units="1", long_name="rejected steps"),
            "nfev": V(scalar_i["nfev"], dims, units="1",
                      long_name="right-hand-side evaluations"),
            "n_events": V(scalar_i["n_events"], dims, units="1",
                          long_name="mode switches located (exact only; 0 otherwise)"),
            "n_timed": V(scalar_i["n_timed"], dims, units="1",
                         long_name="timed solves behind wall_time_s"),
            "t_reached_s": V(scalar_f["t_reached_s"], dims, units="s",
                             long_name="time reached (t_end unless the run failed)"),
            "stick_fraction": V(sf, dims + ("element",), units="1",
                                long_name="fraction of the time span the element is stuck"),
            "max_abs_y": V(my, dims + ("dof",), units="m",
                           long_name="largest |y| of each DOF over the run"),
            "max_abs_Ff": V(mf, dims + ("element",), units="N",
                            long_name="largest |Ff| of each friction element over the run"),
            "status": V(status.astype(str), dims, units="",
                        long_name="success, max_steps, step_too_small, max_events, "
                                  "chattering, or error"),
            "message": V(message.astype(str), dims, units="",
                         long_name="why a point failed (empty on success)"),
        }
        attrs = {
            "title": "stickslip parameter sweep",
            "stickslip_version": _version(),
            "system": _qualname(self.system),
            "record": int(self.record),
            "repeat": self.repeat,
            "min_time_s": self.min_time_s,
            "wall_time_note": "Stats.wall_time_s: the compiled solve only (no compilation, no "
                              "set-up or post-processing), median of n_timed runs",
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        for k, v in self.fixed.items():
            if k not in {n for n, _ in self.param_dims}:
                attrs[k] = v
        return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def _plan(*, omega, amplitude, treatments, params, system, fixed, record, repeat,
          min_time_s) -> _Plan:
    omega = _axis("omega", omega, "the track angular frequency in rad/s", positive=True)
    amplitude = _axis("amplitude", amplitude, "the track amplitude A in m")
    if isinstance(treatments, str):
        treatments = [t.strip() for t in treatments.split(",")]
    treatments = tuple(treatments)
    alias = {"regularized": "tanh"}
    treatments = tuple(alias.get(t, t) for t in treatments)
    for t in treatments:
        if t not in TREATMENT_PARAMS:
            raise ModelError(f"`treatments` holds {t!r}: choose from {sorted(TREATMENT_PARAMS)}.")
    if not treatments or len(set(treatments)) != len(treatments):
        raise ModelError(f"`treatments` ({list(treatments)!r}) must be non-empty and unique.")
    if not callable(system):
        raise ModelError(f"`system` ({system!r}) must be a callable returning a System.")
    sys_names = _system_keywords(system)
    params = dict(params or {})
    param_dims = []
    for name, vals in params.items():
        if name in _RESERVED:
            raise ModelError(f"`params` key {name!r} is a built-in dimension; pass it directly.")
        if name not in sys_names and name not in fixed:
            raise ModelError(
                f"`params` key {name!r} is not a parameter: choose from model parameters "
                f"{sorted(sys_names)}, treatment parameters ['C', 'stick_level', 'eta', "
                f"'dt_out'] or solver settings {list(SOLVER_PARAMS)}.")
        if name == "integrator":
            arr = np.array([str(v) for v in np.atleast_1d(vals)], dtype=object)
        else:
            arr = _axis(name, vals, f"the values of {name}")
            if name == "max_steps":
                arr = arr.astype(np.int64)
                if np.any(arr < 1):
                    raise ModelError(f"`params['max_steps']` ({vals!r}) must be >= 1.")
        if len(set(arr.tolist())) != arr.size:
            raise ModelError(f"`params[{name!r}]` ({list(arr)!r}) has repeated values.")
        param_dims.append((name, arr))
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ModelError(f"`repeat` ({repeat!r}) must be a positive integer.")
    min_time_s = check_positive("min_time_s", min_time_s, "the least total timed solve per "
                                "point in s", allow_zero=True)
    if "exact" in treatments:
        _require_exact()
    fixed = _normalize_fixed(fixed)

    # Every point: its full configuration and a canonical key (deduplicates points that do not
    # depend on a swept parameter, and identifies points in the journal).
    names = [n for n, _ in param_dims]
    shape = (len(treatments), amplitude.size, omega.size) + tuple(v.size for _, v in param_dims)
    grid_keys = np.empty(shape, dtype=object)
    configs: dict[str, dict] = {}
    order: list[str] = []
    sysname = _qualname(system)
    # treatment innermost: the treatments of one (amplitude, omega, ...) run back to back
    axes = [range(amplitude.size), range(omega.size)] + [range(v.size) for _, v in param_dims]
    for rest in itertools.product(*axes):
        for it, tname in enumerate(treatments):
            swept = {n: _py(param_dims[j][1][rest[2 + j]]) for j, n in enumerate(names)}
            val = {**fixed, **swept}
            cfg = {
                "treatment": tname,
                "treatment_params": {p: _py(val[p]) for p in TREATMENT_PARAMS[tname]},
                "amplitude": _py(amplitude[rest[0]]),
                "omega": _py(omega[rest[1]]),
                "system": sysname,
                "system_params": {n: swept[n] for n in names if n in sys_names},
                "solver": {p: _py(val[p]) for p in SOLVER_PARAMS},
                "record": bool(record), "repeat": repeat, "min_time_s": min_time_s,
            }
            key = _key(cfg)
            grid_keys[(it,) + rest] = key
            if key not in configs:
                configs[key] = cfg
                order.append(key)

    # Validate every distinct model and treatment before any computation starts.
    dof_names = element_names = None
    for sp in {json.dumps(c["system_params"], sort_keys=True) for c in configs.values()}:
        s = _build_system(system, json.loads(sp))
        if dof_names is None:
            dof_names, element_names = s.dof_names, s.friction_names
        elif (s.dof_names, s.friction_names) != (dof_names, element_names):
            raise ModelError("`system` must give the same DOFs and friction elements for every "
                             "value of the model parameters swept.")
    for c in {json.dumps([c["treatment"], c["treatment_params"], c["solver"]], sort_keys=True)
              for c in configs.values()}:
        tname, tp, solver = json.loads(c)
        _make_treatment(tname, tp)
        _check_solver(solver)
    return _Plan(
        treatments=treatments, amplitude=amplitude, omega=omega, param_dims=tuple(param_dims),
        system=system, fixed=fixed, configs=configs, order=tuple(order), grid_keys=grid_keys,
        dof_names=tuple(dof_names), element_names=tuple(element_names),
        record=bool(record), repeat=repeat, min_time_s=min_time_s,
    )


def _normalize_fixed(fixed: dict) -> dict:
    """Canonical types (so that ``t_end=10`` and ``t_end=10.0`` are the same point)."""
    out = {}
    for k, v in fixed.items():
        if k == "integrator":
            out[k] = str(v)
        elif k == "max_steps":
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise ModelError(f"`max_steps` ({v!r}) must be a positive integer.")
            out[k] = int(v)
        else:
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                raise ModelError(f"`{k}` ({v!r}) must be a number.") from None
    return out


def _axis(name, values, meaning, positive=False) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ModelError(f"`{name}` ({values!r}) must be numbers: it is {meaning}.") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ModelError(f"`{name}` ({values!r}) must be a non-empty 1-D sequence: {meaning}.")
    if not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
        raise ModelError(f"`{name}` ({values!r}) must be finite{' and > 0' if positive else ''}:"
                         f" it is {meaning}.")
    if np.unique(arr).size != arr.size:
        raise ModelError(f"`{name}` ({values!r}) has repeated values: a grid axis must be unique.")
    return arr


def _system_keywords(system) -> set[str]:
    try:
        sig = inspect.signature(system)
    except (TypeError, ValueError):
        return set()
    return {n for n, p in sig.parameters.items()
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


def _check_solver(solver: dict) -> None:
    from .integrate.tableau import TABLEAUS

    check_positive("t_end", solver["t_end"], "the end time in s")
    check_positive("rtol", solver["rtol"], "the relative tolerance")
    check_positive("atol", solver["atol"], "the absolute tolerance")
    if solver["integrator"] not in TABLEAUS:
        raise ModelError(f"`integrator` ({solver['integrator']!r}) must be one of "
                         f"{sorted(TABLEAUS)}.")
    ms = solver["max_steps"]
    if isinstance(ms, bool) or not isinstance(ms, int) or ms < 1:
        raise ModelError(f"`max_steps` ({ms!r}) must be a positive integer.")


def _require_exact() -> None:
    try:
        from .integrate import exact  # noqa: F401
    except ImportError as exc:
        raise ModelError(
            f"treatment 'exact' is not available in this installation ({exc}); "
            "sweep 'tanh' and 'karnopp' only.") from None


def exact_available() -> bool:
    """True when the `Exact` treatment is implemented (``stickslip.integrate.exact``)."""
    try:
        from .integrate import exact  # noqa: F401
    except ImportError:
        return False
    return True


def _py(x):
    """A JSON-exact Python scalar (floats round-trip through ``repr``)."""
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    return x


def _key(cfg: dict) -> str:
    return json.dumps(cfg, sort_keys=True, separators=(",", ":"))


def _qualname(f) -> str:
    base = getattr(f, "func", f)  # functools.partial
    name = f"{getattr(base, '__module__', '?')}:{getattr(base, '__qualname__', repr(base))}"
    kw = getattr(f, "keywords", None)
    if kw:
        name += "(" + ", ".join(f"{k}={v!r}" for k, v in sorted(kw.items())) + ")"
    return name


def _version() -> str:
    from . import __version__

    return __version__


# -- running points --------------------------------------------------------------------------
_SYSTEMS: dict = {}


def _build_system(factory, sp: dict):
    k = (_qualname(factory), json.dumps(sp, sort_keys=True))
    s = _SYSTEMS.get(k)
    if s is None:
        try:
            s = factory(**sp)
        except ModelError:
            raise
        except TypeError as exc:
            raise ModelError(f"`system` rejected the model parameters {sp!r}: {exc}") from None
        from .model.system import System

        if not isinstance(s, System):
            raise ModelError(f"`system` returned {s!r}, not a System.")
        if len(_SYSTEMS) > 256:
            _SYSTEMS.clear()
        _SYSTEMS[k] = s
    return s


def _make_treatment(name: str, tp: dict):
    from .friction import Exact, Karnopp, Regularized

    if name == "tanh":
        return Regularized(C=tp["C"], stick_level=tp["stick_level"])
    if name == "karnopp":
        return Karnopp(eta=tp["eta"])
    return Exact()


def run_point(factory, cfg: dict) -> dict:
    """Simulate one sweep point; never raises (a failure is returned as its status)."""
    from .excitation import Harmonic
    from .simulate import simulate

    out = {"status": "error", "message": "", "wall_time_s": math.nan, "n_steps": -1,
           "n_rejected": -1, "nfev": -1, "n_events": -1, "n_timed": 0,
           "t_reached_s": math.nan, "stick_fraction": None, "max_abs_y": None,
           "max_abs_Ff": None}
    try:
        system = _build_system(factory, cfg["system_params"])
        tr = _make_treatment(cfg["treatment"], cfg["treatment_params"])
        sv = cfg["solver"]
        kw = dict(t_span=sv["t_end"], rtol=sv["rtol"], atol=sv["atol"],
                  integrator=sv["integrator"], max_steps=sv["max_steps"],
                  raise_on_failure=False, record=cfg["record"])
        if cfg["treatment"] == "exact":
            kw["dt_out"] = cfg["treatment_params"]["dt_out"]
        exc = Harmonic(cfg["amplitude"], cfg["omega"])
        res = simulate(system, exc, tr, **kw)
        walls = [res.stats.wall_time_s]
        # more timed runs: `repeat`, then up to 20 while the total stays below min_time_s
        while len(walls) < cfg["repeat"] or (sum(walls) < cfg["min_time_s"] and len(walls) < 20):
            walls.append(simulate(system, exc, tr, **kw).stats.wall_time_s)
        st = res.stats
        out.update(status=st.status, message="" if st.success else st.message,
                   wall_time_s=float(np.median(walls)), n_steps=st.n_steps,
                   n_rejected=st.n_rejected, nfev=st.nfev, n_events=st.n_events,
                   n_timed=len(walls), t_reached_s=float(res.t[-1]))
        n, m = system.n_dof, system.n_friction
        if cfg["record"]:
            out["stick_fraction"] = [float(x) for x in res.stick_fraction()]
            out["max_abs_y"] = [float(x) for x in np.max(np.abs(res.q), axis=0)]
            out["max_abs_Ff"] = [float(x) for x in np.max(np.abs(res.Ff), axis=0)]
        else:
            out["stick_fraction"] = [math.nan] * m
            out["max_abs_y"] = [math.nan] * n
            out["max_abs_Ff"] = [math.nan] * m
    except Exception as exc:  # a point never stops the sweep: record why it failed
        out["message"] = f"{type(exc).__name__}: {exc}"
        try:
            system = _build_system(factory, cfg["system_params"])
            n, m = system.n_dof, system.n_friction
        except Exception:
            n = m = 0
        out["stick_fraction"] = [math.nan] * m
        out["max_abs_y"] = [math.nan] * n
        out["max_abs_Ff"] = [math.nan] * m
    return out


def run_batch(factory, batch: list[tuple[str, dict]]) -> list[tuple[str, dict]]:
    """Run a batch of ``(key, config)`` points; returns ``(key, result)`` pairs."""
    return [(key, run_point(factory, cfg)) for key, cfg in batch]


def _warm(treatments: Iterable[str]) -> None:
    """Load the compiled kernels once (numba's on-disk cache) before timing anything, and
    before forking workers, so that they inherit them."""
    from .excitation import Harmonic
    from .friction import Exact, Karnopp, Regularized
    from .simulate import simulate

    s = seed_2dof()
    for t in treatments:
        tr = {"tanh": Regularized, "karnopp": Karnopp, "exact": Exact}[t]()
        with contextlib.suppress(Exception):
            simulate(s, Harmonic(0.01, 5.0), tr, t_span=1e-3, raise_on_failure=False)


def _worker_init() -> None:
    """Worker processes die with their parent (Linux), so that a killed sweep leaves no
    orphans computing points nobody will collect."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (inherited by fork)


def _batch_size(batch_size, n_todo, engine, n_treatments) -> int:
    if batch_size is not None:
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ModelError(f"`batch_size` ({batch_size!r}) must be a positive integer.")
        return batch_size
    workers = engine.n_workers if isinstance(engine, Processes) else (engine.n_workers or 8)
    # ~16 tasks per worker for load balance, at most 16 points (a fraction of a second) each,
    # so that a killed run loses little; whole groups of treatments stay together
    bs = max(1, min(16, math.ceil(n_todo / (16 * max(workers, 1)))))
    return max(n_treatments, (bs // n_treatments) * n_treatments)


def _execute(engine, factory, batches, treatments) -> Iterator[list]:
    if isinstance(engine, Dask):
        yield from _execute_dask(engine, factory, batches)
        return
    if engine.n_workers == 1 or len(batches) == 1:
        _warm(treatments)
        for b in batches:
            yield run_batch(factory, b)
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    method = "fork" if sys.platform.startswith("linux") else "spawn"
    if method == "fork":
        _warm(treatments)  # the forked workers inherit the loaded kernels
    ex = ProcessPoolExecutor(max_workers=min(engine.n_workers, len(batches)),
                             mp_context=mp.get_context(method), initializer=_worker_init)
    with _terminate_on_signal(ex):
        try:
            pending = {ex.submit(run_batch, factory, b) for b in batches}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    yield f.result()
        except BaseException:  # interrupted (Ctrl-C, SIGTERM, closed early): stop at once
            _shutdown_now(ex)
            raise
        ex.shutdown(wait=True)


def _shutdown_now(ex) -> None:
    """Stop a pool at once: cancel what has not started and kill running workers."""
    procs = list(getattr(ex, "_processes", {}).values())  # private, but the only handle
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)


@contextlib.contextmanager
def _terminate_on_signal(ex):
    """Turn SIGTERM into a clean stop (workers killed, journal intact), then let the signal
    take its usual effect."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None)):
        yield  # not ours to handle: someone else owns SIGTERM
        return
    received = []

    def handler(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if received:
            _shutdown_now(ex)
            os.kill(os.getpid(), signal.SIGTERM)


def _execute_dask(engine: Dask, factory, batches) -> Iterator[list]:
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if isinstance(engine.address, Client):
        client, own = engine.address, False
    elif engine.address is not None:
        client, own = Client(engine.address), True
    else:
        cluster = LocalCluster(n_workers=engine.n_workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=engine.processes,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client, own = Client(cluster), True
    try:
        futures = client.map(run_batch, [factory] * len(batches), batches, pure=False)
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
    finally:
        if own:
            client.close()
        if cluster is not None:
            cluster.close()


# -- journal ---------------------------------------------------------------------------------
class _Journal:
    """Append-only JSON-lines journal: a header line, then one line per finished point."""

    def __init__(self, path: Path | None):
        self.path = path
        self.fh = None

    def __enter__(self):
        if self.path is not None:
            new = not self.path.exists() or self.path.stat().st_size == 0
            self.fh = open(self.path, "a", encoding="utf-8")
            if new:
                self.fh.write(json.dumps({"format": JOURNAL_FORMAT,
                                          "version": JOURNAL_VERSION}) + "\n")
                self.fh.flush()
        return self

    def append(self, results, configs) -> None:
        if self.fh is None:
            return
        # one write per batch, flushed at once: a killed process leaves whole lines (a torn
        # last line, if any, is skipped when reading)
        text = "".join(json.dumps({"config": configs[k], "result": r}) + "\n"
                       for k, r in results)
        self.fh.write(text)
        self.fh.flush()

    def __exit__(self, *exc):
        if self.fh is not None:
            self.fh.close()
        return False


def read_journal(path) -> dict[str, dict]:
    """The points a journal holds, ``{key: result}`` (the last entry wins; torn or foreign
    lines are skipped)."""
    path = Path(path)
    out: dict[str, dict] = {}
    try:
        fh = open(path, encoding="utf-8")
    except FileNotFoundError:
        return out
    with fh:
        first = True
        for line in fh:
            if not line.endswith("\n"):
                break  # torn last line of a killed run
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if first:
                first = False
                if rec.get("format") != JOURNAL_FORMAT:
                    raise ModelError(f"`journal` ({str(path)!r}) is not a stickslip sweep "
                                     "journal: choose another path.")
                continue
            if isinstance(rec, dict) and "config" in rec and "result" in rec:
                out[_key(rec["config"])] = rec["result"]
    return out


# -- output ----------------------------------------------------------------------------------
def _check_out(out) -> Path | None:
    if out is None:
        return None
    from .io import check_writable

    p = Path(out)
    if p.suffix == ".zarr":
        try:
            import zarr  # noqa: F401
        except ImportError:
            raise ModelError(f"`out` ({str(out)!r}): writing Zarr needs the `zarr` package "
                             "(pip install zarr); or write netCDF (.nc).") from None
        parent = p.parent if str(p.parent) else Path(".")
        if not parent.is_dir():
            raise ModelError(f"`out` ({str(out)!r}): the directory {str(parent)!r} does not "
                             "exist; create it first.")
        return p
    if p.suffix not in (".nc", ".nc4", ".h5"):
        raise ModelError(f"`out` ({str(out)!r}) must end in .nc (netCDF) or .zarr (Zarr).")
    check_writable(p, "out")
    return p


def write_dataset(ds, path) -> None:
    """Write ``ds`` atomically: netCDF via h5netcdf, or a Zarr store (``.zarr``)."""
    import shutil
    import tempfile

    p = Path(path)
    if p.suffix == ".zarr":
        tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent))
        try:
            ds.to_zarr(tmp / "store.zarr", mode="w")
            if p.exists():
                shutil.rmtree(p)
            os.replace(tmp / "store.zarr", p)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return
    from .io import atomic_write

    with atomic_write(p) as tmp:  # (it gives the file the usual umask permissions)
        ds.to_netcdf(tmp, engine=netcdf_engine())


def netcdf_engine() -> str:
    """The netCDF-4 engine to use: ``"h5netcdf"`` (needs h5py), else ``"netcdf4"``."""
    import importlib.util

    if importlib.util.find_spec("h5netcdf") and importlib.util.find_spec("h5py"):
        return "h5netcdf"
    if importlib.util.find_spec("netCDF4"):
        return "netcdf4"
    raise ModelError("writing netCDF needs h5netcdf with h5py, or netCDF4 "
                     "(pip install h5py); or write Zarr (.zarr).")


def open_sweep(path):
    """Open a sweep written by `sweep` (netCDF or Zarr) as an `xarray.Dataset` (loaded)."""
    import xarray as xr

    p = Path(path)
    if p.suffix == ".zarr":
        return xr.open_zarr(p).load()
    with xr.open_dataset(p, engine=netcdf_engine()) as ds:
        return ds.load()


# -- progress --------------------------------------------------------------------------------
@contextlib.contextmanager
def _progress(total: int, enabled: bool):
    from tqdm import tqdm

    bar = tqdm(total=total, unit="pt", desc="sweep", file=sys.stderr, disable=not enabled,
               smoothing=0.05, mininterval=0.5, dynamic_ncols=True)
    try:
        yield bar
    finally:
        bar.close()
