"""The sweep's `xarray.Dataset`: its schema (every variable with units), writing and reading.

Dims: ``treatment`` and the swept axes in order, plus ``element`` (friction elements) and ``dof``
(generalized coordinates) for per-element and per-DOF variables; their names and descriptions
come from the swept system. ``docs/study.md`` lists every variable.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import ModelError
from ..treatments import TREATMENTS
from .plan import Plan, _qualname
from .point import PER_DOF, PER_ELEMENT, SCALARS_F, SCALARS_I

VARIABLES = {
    "wall_time_s": ("s", "wall time of the compiled solve (median of n_timed runs)"),
    "n_steps": ("1", "accepted steps (Exact: propagation cells)"),
    "n_rejected": ("1", "rejected steps"),
    "nfev": ("1", "right-hand-side evaluations"),
    "n_events": ("1", "mode switches located (Exact only; 0 otherwise)"),
    "n_timed": ("1", "timed solves behind wall_time_s"),
    "t_reached_s": ("s", "time reached (t_end unless the run failed)"),
    "stick_fraction": ("1", "fraction of the time span the element is stuck"),
    "max_abs_y": ("m", "largest |q| of each DOF over the run (rad for pitch)"),
    "max_abs_Ff": ("N", "largest |Ff| of each friction element over the run"),
    "status": ("", "success, max_steps, step_too_small, max_events, chattering, box_failed, "
                   "or error"),
    "message": ("", "why a point failed (empty on success)"),
}


def assemble(plan: Plan, done: Mapping[str, dict], system, version: str):
    """The dataset of ``plan`` from the results ``done`` (key -> result)."""
    import xarray as xr

    shape = plan.shape
    # the distinct points, then scattered onto the grid (one index per grid cell)
    keys = list(plan.order)
    where = {k: i for i, k in enumerate(keys)}
    index = np.array([where[k] for k in plan.grid_keys.ravel()]).reshape(shape)
    got = [done.get(k) for k in keys]
    miss = {"status": "missing", "message": ""}  # not computed (cannot happen after a full run)

    def column(name, fill, per=None):
        vals = [(r[name] if r is not None and (per is None or (r[name] is not None and
                 len(r[name]) == per)) else fill) for r in got]
        return np.asarray(vals)[index]

    arrays = {k: column(k, np.nan).astype(float) for k in SCALARS_F}
    arrays.update({k: column(k, -1).astype(np.int64) for k in SCALARS_I})
    arrays.update({k: column(k, [np.nan] * system.n_friction, system.n_friction).astype(float)
                   for k in PER_ELEMENT})
    arrays.update({k: column(k, [np.nan] * system.n_dof, system.n_dof).astype(float)
                   for k in PER_DOF})
    status = np.asarray([(r or miss)["status"] for r in got], dtype=object)[index]
    message = np.asarray([(r or miss)["message"] for r in got], dtype=object)[index]
    dims = plan.dims
    coords = {
        "treatment": ("treatment", np.array(plan.treatments, dtype=object),
                      {"long_name": "friction treatment",
                       "description": "; ".join(f"{n}: {c.__name__} ({c.label})"
                                                for n, c in TREATMENTS.items()
                                                if n in plan.treatments)}),
        "element": ("element", np.array(system.friction_names, dtype=object),
                    {"long_name": "friction element"}),
        "element_description": ("element", np.array(
            [system.element_descriptions[nm] for nm in system.friction_names], dtype=object),
            {"long_name": "what the friction element joins"}),
        "dof": ("dof", np.array(system.dof_names, dtype=object),
                {"long_name": "generalized coordinate"}),
        "dof_description": ("dof", np.array(system.dof_descriptions, dtype=object),
                            {"long_name": "what the generalized coordinate is"}),
    }
    for a in plan.axes:
        coords[a.name] = (a.name, a.values, {"units": a.unit, "long_name": a.long_name,
                                             "consumer": ", ".join(a.route)})
    data_vars = {}
    for name in SCALARS_F + SCALARS_I:
        data_vars[name] = (dims, arrays[name], _attrs(name))
    for name in PER_ELEMENT:
        data_vars[name] = (dims + ("element",), arrays[name], _attrs(name))
    for name in PER_DOF:
        data_vars[name] = (dims + ("dof",), arrays[name], _attrs(name))
    data_vars["status"] = (dims, status.astype(str), _attrs("status"))
    data_vars["message"] = (dims, message.astype(str), _attrs("message"))
    attrs = {
        "title": "stickslip parameter sweep",
        "stickslip_version": version,
        "system": _qualname(plan.system),
        "excitation": _qualname(plan.excitation),
        "record": int(plan.record),
        "repeat": plan.repeat,
        "min_time_s": plan.min_time_s,
        "wall_time_note": "Stats.wall_time_s: the compiled solve only (no compilation, no "
                          "set-up or post-processing), median of n_timed runs",
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    first = plan.configs[plan.order[0]]
    for k, v in first["solver"].items():
        if k not in plan.routes:  # atol None: scaled to each run's motion
            attrs[k] = "scaled to the motion (1e-5 X, 1e-5 V)" if v is None else v
    for k, v in plan.fixed.items():
        if v is not None:
            attrs[k] = v
    seen = set()
    for key in plan.order:  # each treatment's parameters (those not swept)
        cfg = plan.configs[key]
        if cfg["treatment"] in seen:
            continue
        seen.add(cfg["treatment"])
        for k, v in cfg["treatment_params"].items():
            if k not in plan.routes and v is not None:
                attrs[f"{cfg['treatment']}.{k}"] = v
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def _attrs(name) -> dict:
    unit, long_name = VARIABLES[name]
    return {"units": unit, "long_name": long_name}


def check_out(out) -> Path | None:
    """Fail early (before any computation) if ``out`` cannot be written."""
    if out is None:
        return None
    from ..io import check_writable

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
    with _local_scheduler():
        _write_dataset(ds, Path(path))


@contextlib.contextmanager
def _local_scheduler():
    """The data are in memory: write them without a Dask cluster. With a distributed client
    alive, xarray would take a cluster-wide lock for the file (and log errors once the client
    closes)."""
    try:
        import dask
    except ImportError:
        yield
        return
    with dask.config.set(scheduler="synchronous"):
        yield


def _write_dataset(ds, p: Path) -> None:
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
    from ..io import atomic_write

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
