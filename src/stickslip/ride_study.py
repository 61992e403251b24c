"""``stickslip ride``: a vehicle on a random track at several speeds -- comfort and damper
figures per speed, as an xarray dataset, figures and a short report.

Every speed runs the *same* profile (one realization of the PSD, from ``seed``) over
``distance`` metres from a static start (`stickslip.track.static_start`), on local processes
or a Dask cluster through the sweep's engines (`stickslip.sweep.engines.run_tasks`). Every
finished run is appended to a journal (``out/ride.journal.jsonl``, the sweep's format): a
stopped study resumes where it stopped, and a changed case (vehicle, track, distance,
treatment...) is recomputed, never mixed in.

Per speed it records, at the carbody floor over each bogie and at the centre: the Wb-weighted
rms acceleration, Sperling's Wz, the EN 12299 vertical comfort term (``6 a_ZP95^Wb``, NaN when
the run is shorter than one 5-s window) and the peak acceleration; per friction element: stick
fraction, dissipated energy and stick-slip cycles; and the solve's wall time and events. With
``viscous=True`` (a preset with viscous dampers: the Manchester vehicle) the viscous-damped
variant runs beside it.

The vehicle is a preset (``vehicle``) or a model file (``system``: a TOML file that places its
inputs in m, ``input_positions``, so that each speed gives its delays; a body named
``carbody``). The track is a PSD (``"fra:4"``, with ``wavelengths``, ``harmonics`` and
``seed``) or a track file (``*.toml``, `stickslip.track_files`: random irregularity, defects and
a measured profile, its own settings).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ModelError

FLOOR_POINTS = ("over bogie 1", "centre", "over bogie 2")


@dataclass(frozen=True)
class RideCase:
    vehicle: str | None
    params: tuple
    track: str
    wavelengths: tuple[float, float]
    harmonics: int
    seed: int
    distance: float
    treatment: str
    system_file: tuple | None = None  # (path, sha256) of a model file instead of a preset

    @property
    def subject(self) -> str:
        return self.vehicle if self.system_file is None else f"model file {self.system_file[0]}"

    def system(self, speed):
        from .model.files import system_file
        from .model.vehicles import vehicle_system

        if self.system_file is not None:
            return system_file(path=self.system_file[0], sha256=self.system_file[1],
                               speed=speed)
        return vehicle_system(self.vehicle, speed, dict(self.params))

    def profile(self):
        from .track import RandomProfile, parse_track
        from .track_files import is_track_file, read_track

        if is_track_file(self.track):
            return read_track(self.track).profile
        return RandomProfile(parse_track(self.track), self.wavelengths, self.harmonics,
                             self.seed)


def floor_arms(system) -> tuple[float, float, float]:
    """Lever arms (m) of the floor points over the bogies and at the centre: the secondary
    suspensions' (or pivots') carbody points, else the end wheelsets' spread."""
    arms = sorted({e.p.x for e in system.elements
                   if getattr(e.p, "body", None) == "carbody" and e.p.x != 0.0})
    if len(arms) >= 2:
        return arms[-1], 0.0, arms[0]
    return 0.0, 0.0, 0.0


def run_speed(case: RideCase, speed: float, variant: str = "") -> dict:
    """One speed: simulate and measure (module docstring). Never raises: a failure is
    recorded in ``status``/``message``."""
    from . import BodyPoint, simulate
    from .ride import comfort_vertical, damper, point_acceleration, sperling, uniform
    from .ride import weighted_rms
    from .track import at_speed, static_start
    from .treatments import make_treatment

    if variant == "viscous":
        case = dataclasses.replace(case, params=tuple(sorted(
            {**dict(case.params), "primary": "viscous", "secondary": "viscous"}.items())))
    out: dict = {"status": "error", "message": ""}
    try:
        sy = case.system(speed)
        sig = at_speed(case.profile(), speed)
        q0, v0 = static_start(sy, sig)
        T = case.distance / speed
        tr = make_treatment(case.treatment, {"dt_out": 2e-3} if case.treatment == "exact"
                            else {})
        res = simulate(sy, sig, tr, t_span=T, q0=q0, v0=v0, raise_on_failure=False)
        arms = floor_arms(sy)
        out.update({key: [] for key in ("wb_rms", "sperling", "comfort", "peak")})
        for arm in arms:
            t, a = uniform(res, point_acceleration(res, BodyPoint("carbody", arm)), dt=2e-3)
            dt = t[1] - t[0]
            out["wb_rms"].append(weighted_rms(a, dt, "Wb"))
            out["sperling"].append(sperling(a, dt))
            out["comfort"].append(comfort_vertical(a, dt) if t[-1] - t[0] >= 5.0 else math.nan)
            out["peak"].append(float(np.abs(a).max()))
        figs = [damper(res, name) for name in sy.friction_names]
        out.update(elements=list(sy.friction_names),
                   stick_fraction=[d.stick_fraction for d in figs],
                   dissipated_J=[d.dissipated_J for d in figs],
                   cycles=[d.stick_slip_cycles for d in figs],
                   wall_time_s=res.stats.wall_time_s, n_events=res.stats.n_events,
                   status=res.stats.status, message="" if res.stats.success else
                   res.stats.message, t_end=T)
    except Exception as exc:  # noqa: BLE001  (one speed never stops the study)
        out["message"] = f"{type(exc).__name__}: {exc}"
    return out


def ride_batch(case: RideCase, batch) -> list:
    """The runs of one task: ``[(key, run_speed(...)), ...]`` for ``(key, (speed, variant))``
    (a module-level function: local workers and Dask pickle it)."""
    return [(key, run_speed(case, v, var)) for key, (v, var) in batch]


def _warm(case: RideCase, speed: float) -> None:
    """Load the kernels of the case's treatment (numba's on-disk cache) before the workers
    fork, so that they inherit them: a 1-ms run."""
    from . import Harmonic, simulate
    from .treatments import make_treatment

    with contextlib.suppress(Exception):
        simulate(case.system(speed), Harmonic(1e-3, 1.0), make_treatment(case.treatment, {}),
                 t_span=1e-3, raise_on_failure=False, record=False)


def run_config(case: RideCase, speed: float, variant: str) -> dict:
    """What a run's journal entry is keyed on: the whole case (a track file by its SHA-256
    too), the speed and the variant."""
    from ._toml import sha256
    from .track_files import is_track_file

    cfg = {"study": "ride", "case": dataclasses.asdict(case), "speed": speed,
           "variant": variant}
    if is_track_file(case.track):
        cfg["track_sha256"] = sha256(case.track, "track file")
    return cfg


def ride(vehicle: str | None = None, *, system=None, track: str = "fra:4",
         speeds=(10.0, 20.0, 30.0, 40.0), distance: float = 1000.0, treatment: str = "exact",
         seed: int = 1, wavelengths=(2.0, 100.0), harmonics: int = 200, params=None,
         viscous: bool = False, workers: int | None = None, engine=None, out=None,
         journal=None, resume: bool = True, progress: bool = True):
    """Run the ride study and return its `xarray.Dataset` (written to ``out/ride.nc`` with
    figures and ``report.md`` when ``out`` is given). ``vehicle``: a preset's name, or
    ``system``: a model file's path (module docstring).

    ``engine``: `stickslip.sweep.Processes` (default, ``workers`` local processes, all cores
    without it) or `stickslip.sweep.Dask`. ``journal``: the record of finished runs (default
    ``out/ride.journal.jsonl`` with ``out``, none without); ``resume=False`` starts it afresh.
    ``attrs["n_computed"]``/``attrs["n_reused"]`` count the runs computed and taken from it."""
    import xarray as xr

    from .model.files import file_factory
    from .sweep.engines import Dask, Processes, run_tasks
    from .sweep.journal import Journal, read_journal
    from .sweep.plan import point_key

    speeds = [float(v) for v in speeds]
    if not speeds or any(not v > 0 for v in speeds):
        raise ModelError(f"`speeds` ({speeds!r}) must be positive speeds in m/s.")
    if not distance > 0:
        raise ModelError(f"`distance` ({distance!r}) must be > 0 m.")
    params = dict(params or {})
    if (vehicle is None) == (system is None):
        raise ModelError("ride needs a vehicle: a preset (`vehicle`, --vehicle) or a model "
                         "file (`system`, --system), one of them.")
    sfile = None
    if system is not None:
        if params or viscous:
            raise ModelError("a model file gives the whole vehicle: drop the preset "
                             "parameters (--param) and --viscous (edit the file instead).")
        f = file_factory(system)
        sfile = (f.keywords["path"], f.keywords["sha256"])
    case = RideCase(vehicle, tuple(sorted(params.items())), str(track), tuple(wavelengths),
                    int(harmonics), int(seed), float(distance), treatment, sfile)
    case.profile()  # the track checked once
    sy = case.system(speeds[0])  # names and values checked once
    if not sy.n_friction:
        given = ", ".join(f"{k}={v}" for k, v in sorted(params.items())) or "its defaults"
        raise ModelError(f"{case.subject} with {given} has no friction elements: give it "
                         "friction dampers (e.g. --param primary=friction).")
    if "carbody" not in {b.name for b in sy.bodies}:
        raise ModelError(f"{case.subject} has no body named 'carbody': the ride figures are "
                         "taken on the carbody floor.")
    if engine is None:
        engine = Processes(workers)
    elif workers is not None:
        raise ModelError("give `workers` (local processes) or `engine`, not both.")
    if not isinstance(engine, Processes | Dask):
        raise ModelError(f"`engine` ({engine!r}) must be Processes(...) or Dask(...).")
    if out is not None:
        from .io import output_dir

        out = output_dir(out)
    jpath = Path(journal) if journal is not None else (
        out / "ride.journal.jsonl" if out is not None else None)
    variants = [""] + (["viscous"] if viscous else [])
    configs = {}
    runs = {}
    for var in variants:
        for v in speeds:
            cfg = run_config(case, v, var)
            configs[point_key(cfg)] = cfg
            runs[point_key(cfg)] = (v, var)
    done = {}
    if jpath is not None:
        if resume:
            done = {k: r for k, r in read_journal(jpath).items() if k in runs}
        else:
            with contextlib.suppress(FileNotFoundError):
                jpath.unlink()
    todo = [[(k, runs[k])] for k in runs if k not in done]  # one run per task
    n_reused = len(runs) - len(todo)
    if todo:
        from tqdm import tqdm

        tasks = run_tasks(engine, ride_batch, (case,), todo, warm=lambda: _warm(case, speeds[0]))
        with contextlib.closing(tasks), Journal(jpath) as jr, \
                tqdm(total=len(todo), unit="run", desc="ride", leave=False,
                     disable=not progress) as bar:
            for results in tasks:
                done.update(results)
                jr.append(results, configs)
                bar.update(len(results))
    results = {runs[k]: done[k] for k in runs}
    ds = _dataset(xr, case, speeds, variants, results, sy)
    ds.attrs.update(n_computed=len(todo), n_reused=n_reused, engine=engine.describe())
    if out is not None:
        _write(ds, out, case)
    return ds


#: dataset variable -> (result key, dims after (damping, speed), units, long name)
VARIABLES = {
    "wb_rms": ("wb_rms", ("point",), "m/s^2", "Wb-weighted rms acceleration"),
    "sperling": ("sperling", ("point",), "1", "Sperling ride index Wz"),
    "comfort": ("comfort", ("point",), "1", "EN 12299 vertical term 6 a_ZP95^Wb"),
    "peak_acc": ("peak", ("point",), "m/s^2", "peak vertical acceleration"),
    "stick_fraction": ("stick_fraction", ("element",), "1", "fraction of the run stuck"),
    "dissipated": ("dissipated_J", ("element",), "J", "energy dissipated by the element"),
    "cycles": ("cycles", ("element",), "1", "stick-to-slip transitions"),
    "wall_time_s": ("wall_time_s", (), "s", "compiled solve wall time"),
    "n_events": ("n_events", (), "1", "stick/slip events"),
}


def _dataset(xr, case, speeds, variants, results, sy):
    sizes = {"point": len(FLOOR_POINTS), "element": sy.n_friction}
    data = {}
    for var, (key, dims, units, long_name) in VARIABLES.items():
        a = np.full((len(variants), len(speeds)) + tuple(sizes[d] for d in dims), np.nan)
        for i, variant in enumerate(variants):
            if variant == "viscous" and dims == ("element",):
                continue  # the viscous variant has no friction elements
            for k, v in enumerate(speeds):
                if key in results[(v, variant)]:
                    a[i, k] = results[(v, variant)][key]
        data[var] = (("damping", "speed") + dims, a, {"units": units, "long_name": long_name})
    data["status"] = (("damping", "speed"), np.array(
        [[results[(v, variant)]["status"] for v in speeds] for variant in variants]))
    return xr.Dataset(
        data,
        coords={"damping": ["friction"] + (["viscous"] if len(variants) > 1 else []),
                "speed": ("speed", speeds, {"units": "m/s"}),
                "point": list(FLOOR_POINTS), "element": list(sy.friction_names)},
        attrs={"vehicle": case.subject, "params": repr(dict(case.params)),
               "track": case.track, "wavelengths_m": list(case.wavelengths),
               "harmonics": case.harmonics, "seed": case.seed, "distance_m": case.distance,
               "treatment": case.treatment},
    )


def _write(ds, out: Path, case) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .sweep.dataset import write_dataset

    write_dataset(ds, out / "ride.nc")
    v = ds.speed.values
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for d in ds.damping.values:
        for p in ds.point.values:
            ax[0].plot(v, ds.wb_rms.sel(damping=d, point=p), marker="o",
                       ls="-" if d == "friction" else "--", label=f"{d}, {p}")
    ax[0].set(xlabel="speed (m/s)", ylabel="Wb-weighted rms (m/s²)",
              title="carbody floor, vertical")
    ax[0].legend(fontsize=7)
    for e in ds.element.values:
        ax[1].plot(v, ds.stick_fraction.sel(damping="friction", element=e), marker=".", label=e)
    ax[1].set(xlabel="speed (m/s)", ylabel="stick fraction", ylim=(0, 1),
              title="friction dampers")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "ride.png", dpi=120)
    plt.close(fig)
    from .track_files import is_track_file, read_track

    track = (f"{read_track(case.track).description} (track file {case.track})"
             if is_track_file(case.track) else
             f"one realization (seed {case.seed}, {case.harmonics} harmonics, wavelengths "
             f"{case.wavelengths[0]:g}-{case.wavelengths[1]:g} m)")
    lines = [f"# Ride: {case.subject} on {case.track}", "",
             f"{case.distance:g} m of {track}, treatment {case.treatment}"
             + (f", preset parameters {dict(case.params)}." if case.system_file is None
                else "."), "",
             "| damping | speed (m/s) | Wb rms centre (m/s²) | Wz centre | comfort centre | "
             "mean stick fraction | solve (ms) | status |", "|---|---|---|---|---|---|---|---|"]
    for d in ds.damping.values:
        for s in v:
            r = ds.sel(damping=d, speed=s)
            sf = float(r.stick_fraction.mean()) if d == "friction" else float("nan")
            lines.append(f"| {d} | {s:g} | {float(r.wb_rms.sel(point='centre')):.3f} | "
                         f"{float(r.sperling.sel(point='centre')):.2f} | "
                         f"{float(r.comfort.sel(point='centre')):.2f} | {sf:.2f} | "
                         f"{float(r.wall_time_s) * 1e3:.1f} | {str(r.status.values)} |")
    lines += ["", "![comfort and stick fraction against speed](ride.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
