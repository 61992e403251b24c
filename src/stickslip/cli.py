"""The ``stickslip`` command: a thin layer over the library (one library call, one print).

Errors in the input are reported as one line on stderr with exit code 2, never a traceback;
outputs are written atomically (no partial file is ever left behind).
"""

from __future__ import annotations

import json
import os
import sys

import click
import numpy as np

from .errors import ModelError, SolverError
from .model.vehicles import VEHICLE_NAMES, vehicle_system
from .treatments import TREATMENTS, parameters

EXIT_BAD_INPUT = 2
EXIT_SOLVER_FAILED = 3


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _treatment_option(treatment: str, name: str):
    """A command-line option for one treatment parameter, declared from the registry (its
    default, unit and meaning)."""
    p = next(x for x in parameters(treatment) if x.name == name)
    short = TREATMENTS[treatment].short
    return click.option(_flag(name), name, type=type(p.default), default=p.default,
                        show_default=True, help=f"{short}: {p.doc} ({p.unit}).")


def _meaning(flag: str) -> str:
    """What a flag is, for its error message: the registry's words for a treatment parameter."""
    for cls in TREATMENTS.values():
        for p in parameters(cls):
            if _flag(p.name) == flag:
                return f"the {p.doc} in {p.unit}"
    return _MEANING.get(flag, "a setting of this command")


def _assignment(ptype, value, form, param, ctx) -> tuple[str, str]:
    """``NAME=TEXT`` split and stripped, or a click error showing ``form``."""
    name, sep, text = str(value).partition("=")
    if not sep or not name.strip() or not text.strip():
        ptype.fail(f"{value!r} is not {form}", param, ctx)
    return name.strip(), text.strip()


class _Setting(click.ParamType):
    """``NAME=VALUE``: one preset parameter (a number, or a word such as ``friction``)."""

    name = "NAME=VALUE"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        name, val = _assignment(self, value, "NAME=VALUE (e.g. primary=friction)", param, ctx)
        try:
            return name, float(val)
        except ValueError:
            return name, val


def _with(options):
    """Apply a list of click options (in the order listed)."""
    def decorate(f):
        for opt in reversed(options):
            f = opt(f)
        return f
    return decorate


def _system_option(help: str):
    """``--system FILE``: a TOML model file (`stickslip.model.files`)."""
    return click.option("--system", "system_file", default=None, metavar="FILE",
                        type=click.Path(dir_okay=False), help=help)


_VEHICLE_OPTIONS = [
    click.option("--vehicle", default=None, type=click.Choice(list(VEHICLE_NAMES)),
                 help="A vehicle preset instead of the seed's 2-DOF model (its wheelsets see "
                      "the track s/V apart); its parameters through --speed and --param."),
    click.option("--speed", type=float, default=None,
                 help="Running speed V in m/s of --vehicle [default: the preset's], or of a "
                      "--system file that places its inputs in m (input_positions)."),
    click.option("--param", "vparams", type=_Setting(), multiple=True,
                 help="A --vehicle preset parameter, NAME=VALUE (repeatable), e.g. "
                      "primary=friction or load=empty."),
    _system_option("A TOML model file (System.to_file writes one) instead of the seed's "
                   "model or a --vehicle."),
]


def _vehicle(vehicle, speed, vparams, system_file=None, track=False):
    """The --vehicle preset's or the --system file's System (None: the seed's model).
    ``track``: a --track file takes the speed too (then the seed's model may have one)."""
    if system_file is not None:
        if vehicle is not None or vparams:
            raise ModelError("`--system FILE` gives the whole model: drop --vehicle and "
                             "--param (edit the file instead).")
        from .model.system import System

        return System.from_file(system_file, speed)
    if vehicle is None:
        if (speed is not None and not track) or vparams:
            raise ModelError("`--speed` and `--param` set a --vehicle preset (`--speed` also a "
                             "--system file with input_positions or a --track file): give "
                             f"--vehicle ({', '.join(VEHICLE_NAMES)}).")
        return None
    return vehicle_system(vehicle, speed, dict(vparams))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="stickslip")
def cli() -> None:
    """Railway suspensions (and any linear structure) with dry friction: true stick-slip, fast."""


@cli.command()
@click.option("--treatment", required=True, type=click.Choice(list(TREATMENTS)),
              help="Friction treatment: the seed's continuous tanh law, its Karnopp switch "
                   "model, or exact event-driven Coulomb friction.")
@click.option("--amplitude", default=None, type=float, help="Track amplitude A in m (seed: 0.002 or 0.02).")
@click.option("--omega", default=None, type=float, help="Track angular frequency in rad/s (seed: 1-100).")
@click.option("--track", "track_file", default=None, metavar="FILE",
              type=click.Path(dir_okay=False),
              help="A track file (*.toml: random irregularity, defects, measured profile) "
                   "instead of the sine (--amplitude, --omega), run at --speed (or the file's "
                   "speed) from the static equilibrium on it.")
@click.option("--t-end", required=True, type=float,
              help="End time in s (start at 0: from rest on the sine, from the static "
                   "equilibrium on a --track file).")
@click.option("--rtol", default=1e-8, show_default=True, type=float, help="Relative tolerance (seed: RelTol 1e-8).")
@click.option("--atol", default=None, type=float,
              help="Absolute tolerance  [default: scaled to the motion, 1e-5 of the track's "
                   "amplitude (m) and velocity amplitude (m/s); the seed's study: 1e-6]")
@_treatment_option("karnopp", "eta")
@_treatment_option("tanh", "C")
@click.option("--integrator", default="rk23", show_default=True, type=click.Choice(["rk23", "rk45"]),
              help="Bogacki-Shampine 3(2) (ode23) or Dormand-Prince 5(4) (ode45).")
@_treatment_option("exact", "dt_out")
@click.option("--max-steps", default=10_000_000, show_default=True, type=int, help="Step limit.")
@click.option("--m1", default=3000.0, show_default=True, type=float, help="Bogie mass in kg.")
@click.option("--m2", default=10000.0, show_default=True, type=float, help="Half carbody mass in kg.")
@click.option("--k1", default=2.5e6, show_default=True, type=float, help="Primary stiffness in N/m.")
@click.option("--k2", default=2.5e6, show_default=True, type=float, help="Secondary stiffness in N/m.")
@click.option("--fs-max1", default=5000.0, show_default=True, type=float, help="Primary friction limit in N.")
@click.option("--fs-max2", default=5000.0, show_default=True, type=float, help="Secondary friction limit in N.")
@_with(_VEHICLE_OPTIONS)
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="CSV file: one row per accepted step (exact: output grid plus event rows).")
@click.option("--summary", type=click.Path(dir_okay=False), default=None,
              help="Optional JSON summary (counters, stick fractions, maxima, energy balance).")
@click.pass_context
def simulate(ctx, treatment, amplitude, omega, track_file, t_end, rtol, atol, eta, C,
             integrator, dt_out, max_steps, m1, m2, k1, k2, fs_max1, fs_max2, vehicle, speed,
             vparams, system_file, out, summary) -> None:
    """Simulate the seed's 2-DOF bogie + carbody (or a --vehicle, or a --system file) on a
    sinusoidal track (or a --track file).

    Example: stickslip simulate --treatment karnopp --amplitude 0.02 --omega 5 --t-end 10
    --out run.csv --summary run.json
    """
    from . import Harmonic, seed_2dof
    from . import simulate as run
    from .errors import check_finite, check_positive
    from .io import check_distinct, check_writable, write_json
    from .treatments import make_treatment

    # validate here too, so that each message names the command-line option
    if track_file is None:
        for flag, val in (("--amplitude", amplitude), ("--omega", omega)):
            if val is None:
                raise ModelError(f"`{flag}` is missing: give the sine track (--amplitude and "
                                 "--omega) or a --track file.")
        check_finite("--amplitude", amplitude, "the track amplitude A in m")
        check_positive("--omega", omega, "the track angular frequency in rad/s")
    elif amplitude is not None or omega is not None:
        raise ModelError("`--track FILE` gives the track: drop --amplitude and --omega.")
    for flag, val, meaning in (
        ("--t-end", t_end, "the end time in s"),
        ("--rtol", rtol, "the relative tolerance"),
        *([("--atol", atol, "the absolute tolerance")] if atol is not None else []),
        ("--eta", eta, _meaning("--eta")), ("--C", C, _meaning("--C")),
        ("--dt-out", dt_out, _meaning("--dt-out")),
        ("--m1", m1, "the bogie mass in kg"), ("--m2", m2, "the half carbody mass in kg"),
        ("--k1", k1, "the primary stiffness in N/m"), ("--k2", k2, "the secondary stiffness in N/m"),
        ("--fs-max1", fs_max1, "the primary friction limit in N"),
        ("--fs-max2", fs_max2, "the secondary friction limit in N"),
    ):
        check_positive(flag, val, meaning)
    from .errors import check_count

    check_count("--max-steps", max_steps)
    check_writable(out, "--out")
    if summary is not None:
        check_writable(summary, "--summary")
    check_distinct(**{"--out": out, "--summary": summary})
    # a treatment option the chosen treatment ignores is refused, not silently dropped
    for flag, owner in (("eta", "karnopp"), ("C", "tanh"), ("dt_out", "exact")):
        if owner != treatment and \
                ctx.get_parameter_source(flag) != click.core.ParameterSource.DEFAULT:
            raise ModelError(f"`{_flag(flag)}` is a parameter of --treatment {owner}; "
                             f"--treatment {treatment} does not use it.")
    if track_file is None:
        excitation = Harmonic(amplitude, omega)
    else:
        excitation, speed = _track_signal(track_file, speed)
    system = _vehicle(vehicle, speed, vparams, system_file, track=track_file is not None)
    if system is None:
        system = seed_2dof(m1=m1, m2=m2, k1=k1, k2=k2, fs_max1=fs_max1, fs_max2=fs_max2)
    else:
        seed_flags = [_flag(n) for n in ("m1", "m2", "k1", "k2", "fs_max1", "fs_max2")
                      if ctx.get_parameter_source(n) != click.core.ParameterSource.DEFAULT]
        if seed_flags:
            other = f"--system {system_file}" if system_file else f"--vehicle {vehicle}"
            raise ModelError(f"`{seed_flags[0]}` sets the seed's 2-DOF model, not {other}: "
                             "set the model's parameters there.")
    start = {}
    if track_file is not None:  # from the static equilibrium on the track
        from .track import static_start

        start = dict(zip(("q0", "v0"), static_start(system, excitation)))
    tr = make_treatment(treatment, {"C": C, "eta": eta, "dt_out": dt_out})
    try:
        res = run(system, excitation, tr, t_span=t_end, rtol=rtol, atol=atol,
                  integrator=integrator, max_steps=max_steps, **start)
        failure = None
    except SolverError as exc:  # keep what was computed: write it, then fail
        res, failure = exc.result, exc
    if res is not None:
        res.to_csv(out)
        if summary is not None:
            write_json(summary, res.summary())
        st = res.stats
        sf = ", ".join(f"{k} {v:.1%}" for k, v in res.summary()["stick_fraction"].items())
        click.echo(f"{tr.name}: {st.status}, {st.n_steps} steps ({st.n_rejected} rejected), "
                   f"{st.nfev} RHS evaluations, {st.n_events} events, "
                   f"{st.wall_time_s * 1e3:.2f} ms; stuck {sf}; wrote {out}")
    if failure is not None:
        click.echo(f"stickslip: error: {failure} (partial results written)", err=True)
        sys.exit(EXIT_SOLVER_FAILED)


def _track_signal(track_file, speed):
    """``(signal, speed)``: what the leading wheelset sees on the --track file at ``speed``
    (m/s; default the file's)."""
    from .errors import check_positive
    from .track import at_speed
    from .track_files import read_track

    tf = read_track(track_file)
    speed = speed if speed is not None else tf.speed
    if speed is None:
        raise ModelError(f"the track file {track_file} gives no `speed`: give --speed (m/s).")
    check_positive("--speed", speed, "the running speed in m/s")
    return at_speed(tf.profile, speed), speed


class _FloatList(click.ParamType):
    """A comma-separated list of numbers, e.g. ``0.002,0.02``."""

    name = "LIST"

    def convert(self, value, param, ctx):
        if isinstance(value, list | tuple):
            return [float(v) for v in value]
        try:
            out = [float(v) for v in str(value).split(",") if v.strip()]
        except ValueError:
            self.fail(f"{value!r} is not a comma-separated list of numbers", param, ctx)
        if not out:
            self.fail("the list is empty", param, ctx)
        return out


class _Param(click.ParamType):
    """``NAME=v1,v2,...``: one more sweep dimension."""

    name = "NAME=V1,V2"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        name, vals = _assignment(self, value, "NAME=v1,v2,... (e.g. eta=1e-4,1e-5,1e-6)",
                                 param, ctx)
        items = [v.strip() for v in vals.split(",") if v.strip()]
        if name != "integrator":
            try:
                items = [float(v) for v in items]
            except ValueError:
                self.fail(f"{value!r}: the values of {name} must be numbers", param, ctx)
            if name == "max_steps":
                if any(v != int(v) for v in items):
                    self.fail(f"{value!r}: max_steps must be whole numbers", param, ctx)
                items = [int(v) for v in items]
        return name, items


_MEANING = {
    "--distance": "the length of track run at every speed in m",
    "--omega-min": "the lowest angular frequency in rad/s",
    "--omega-max": "the highest angular frequency in rad/s",
    "--omega": "the track angular frequency in rad/s", "--t-end": "the end time in s",
    "--rtol": "the relative tolerance", "--atol": "the absolute tolerance",
    "--rtol-factor": "the factor by which rtol is loosened and tightened",
}


def _check_flags(positive=(), counts=(), finite=()) -> None:
    """Validate here too, so that each message names the command-line option."""
    from .errors import check_finite, check_positive

    for flag, val in positive:
        if val is not None or flag != "--atol":  # --atol None: scaled to the motion
            check_positive(flag, val, _meaning(flag))
    from .errors import check_count

    for flag, val in counts:
        if val is not None:
            check_count(flag, val)
    for flag, vals in finite:
        for v in vals:
            check_finite(flag, v, "a finite number")


def _engine(workers, scheduler, dask_workers):
    from .sweep import Dask, Processes

    if scheduler is not None and dask_workers is not None:
        raise ModelError("`--scheduler` and `--dask-workers` exclude each other: connect to a "
                         "cluster, or start a local one.")
    if (scheduler is not None or dask_workers is not None) and workers is not None:
        raise ModelError("`--workers` (local processes) cannot be combined with Dask "
                         "(`--scheduler`/`--dask-workers`).")
    if scheduler is not None:
        return Dask(address=scheduler)
    if dask_workers is not None:
        if dask_workers < 1:
            raise ModelError(f"`--dask-workers` ({dask_workers}) must be a positive integer.")
        return Dask(n_workers=dask_workers)
    if workers is not None and workers < 1:
        raise ModelError(f"`--workers` ({workers}) must be a positive integer.")
    return Processes(workers)


_ENGINE_OPTIONS = [
    click.option("--workers", type=int, default=None,
                 help="Local worker processes [default: one per core; 1 = in this process]."),
    click.option("--scheduler", metavar="ADDRESS", default=None,
                 help="Run on an existing Dask cluster (e.g. tcp://host:8786)."),
    click.option("--dask-workers", type=int, default=None, metavar="N",
                 help="Start a Dask LocalCluster with N worker processes for the run."),
    click.option("--quiet", is_flag=True, help="No progress bar on stderr."),
]


@cli.command()
@click.option("--amplitudes", type=_FloatList(), default="0.002,0.02", show_default=True,
              help="Track amplitudes A in m, comma-separated.")
@click.option("--omega-min", type=float, default=1.0, show_default=True,
              help="Lowest angular frequency in rad/s.")
@click.option("--omega-max", type=float, default=100.0, show_default=True,
              help="Highest angular frequency in rad/s.")
@click.option("--n-omega", type=int, default=500, show_default=True,
              help="Number of frequencies (both ends included).")
@click.option("--grid", type=click.Choice(["log", "linear"]), default="log", show_default=True,
              help="Spacing of the frequencies.")
@click.option("--treatments", default="tanh,karnopp", show_default=True,
              help="Comma-separated: tanh, karnopp, exact.")
@click.option("--t-end", type=float, default=10.0, show_default=True,
              help="End time in s (each run starts at rest at t = 0).")
@click.option("--rtol", type=float, default=1e-8, show_default=True, help="Relative tolerance.")
@click.option("--atol", default=None, type=float,
              help="Absolute tolerance  [default: scaled to the motion, 1e-5 of the track's "
                   "amplitude (m) and velocity amplitude (m/s); the seed's study: 1e-6]")
@click.option("--integrator", type=click.Choice(["rk23", "rk45"]), default="rk23",
              show_default=True, help="Runge-Kutta pair of the tanh and Karnopp runs.")
@_treatment_option("karnopp", "eta")
@_treatment_option("tanh", "C")
@click.option("--max-steps", type=int, default=10_000_000, show_default=True,
              help="Step limit per run (a point that hits it is recorded as 'max_steps').")
@click.option("--param", "params", type=_Param(), multiple=True,
              help="One more grid dimension, NAME=v1,v2,... (repeatable): a model parameter "
                   "(m1, m2, k1, k2, fs_max1, fs_max2, f_slip1, f_slip2, c1, c2), C, eta, "
                   "stick_level, rtol, atol, t_end, max_steps or integrator.")
@click.option("--no-record", is_flag=True,
              help="Counters and wall times only (about half the cost); stick_fraction, "
                   "max_abs_y and max_abs_Ff are then NaN.")
@click.option("--repeat", type=int, default=1, show_default=True,
              help="Timed solves per point (wall_time_s is their median).")
@click.option("--min-time", type=float, default=0.0, show_default=True,
              help="Solve a point again (up to 20 times) until its timed solves add up to "
                   "this many seconds.")
@click.option("--batch-size", type=int, default=None, help="Points per task [default: ~16].")
@click.option("--fresh", is_flag=True,
              help="Ignore and restart the journal (recompute every point).")
@click.option("--out", required=True, type=click.Path(dir_okay=True),
              help="Output dataset: .nc (netCDF-4) or .zarr; its journal "
                   "<out>.journal.jsonl makes reruns resume.")
@click.option("--vehicle", default=None, type=click.Choice(list(VEHICLE_NAMES)),
              help="Sweep a vehicle preset instead of the seed's 2-DOF model (its parameters, "
                   "e.g. speed, become axes through --param).")
@click.option("--preset-param", "vparams", type=_Setting(), multiple=True,
              help="A fixed --vehicle preset parameter, NAME=VALUE (repeatable), e.g. "
                   "damping=constant.")
@_system_option("Sweep a TOML model file's structure (System.to_file writes one); a file "
                "with input_positions needs the speed, fixed (--speed) or swept "
                "(--param speed=...).")
@click.option("--speed", type=float, default=None,
              help="Running speed in m/s of a --system file with input_positions.")
@_with(_ENGINE_OPTIONS)
def sweep(amplitudes, omega_min, omega_max, n_omega, grid, treatments, t_end, rtol, atol,
          integrator, eta, C, max_steps, params, no_record, repeat, min_time, batch_size,
          fresh, out, vehicle, vparams, system_file, speed, workers, scheduler, dask_workers,
          quiet) -> None:
    """Sweep frequency x amplitude x treatment (x any --param) and write an xarray dataset.

    Example: stickslip sweep --amplitudes 0.002,0.02 --omega-min 1 --omega-max 100
    --n-omega 500 --treatments tanh,karnopp --t-end 10 --out sweep.nc
    """
    from .sweep import omega_grid
    from .sweep import sweep as run

    _check_flags(positive=[("--omega-min", omega_min), ("--omega-max", omega_max),
                           ("--t-end", t_end), ("--rtol", rtol), ("--atol", atol),
                           ("--eta", eta), ("--C", C)],
                 counts=[("--n-omega", n_omega), ("--max-steps", max_steps),
                         ("--repeat", repeat), ("--batch-size", batch_size)],
                 finite=[("--amplitudes", amplitudes)])
    if min_time < 0:
        raise ModelError(f"`--min-time` ({min_time}) must be >= 0 (seconds of timed solve).")
    names = [p[0] for p in params]
    if len(set(names)) != len(names):
        raise ModelError(f"`--param` names a parameter twice: {names}.")
    axes = {"amplitude": amplitudes, "omega": omega_grid(omega_min, omega_max, n_omega, grid)}
    for name, values in params:
        if name in axes:
            raise ModelError(f"`--param {name}=...`: {name} is already an axis (use "
                             f"--{'amplitudes' if name == 'amplitude' else 'omega-min/max'}).")
        axes[name] = values
    fixed = {k: v for k, v in (("C", C), ("eta", eta), ("t_end", t_end), ("rtol", rtol),
                               ("atol", atol), ("integrator", integrator),
                               ("max_steps", max_steps)) if k not in axes}
    extra = {}
    if system_file is not None:
        from .model.files import file_factory

        if vehicle is not None or vparams:
            raise ModelError("`--system FILE` gives the whole model: drop --vehicle and "
                             "--preset-param (edit the file instead).")
        extra["system"] = file_factory(system_file)
        if speed is not None:
            if "speed" in axes:
                raise ModelError("`--speed` and `--param speed=...`: give one.")
            fixed["speed"] = speed
    elif speed is not None:
        raise ModelError("`--speed` is the speed of a --system file; a --vehicle's speed is "
                         "a --preset-param (or a --param axis).")
    elif vehicle is not None:
        from .model.vehicles import VEHICLES

        vehicle_system(vehicle, None, dict(vparams))  # the names and values checked once
        extra["system"] = VEHICLES[vehicle]
        fixed.update({k: v for k, v in vparams if k not in axes})
    elif vparams:
        raise ModelError("`--preset-param` sets a --vehicle preset: give --vehicle "
                         f"({', '.join(VEHICLE_NAMES)}).")
    ds = run(axes, treatments, fixed=fixed, record=not no_record, repeat=repeat, **extra,
             min_time_s=min_time, batch_size=batch_size, resume=not fresh, out=out,
             engine=_engine(workers, scheduler, dask_workers), progress=not quiet)
    click.echo(_sweep_line(ds, out))


def _sweep_line(ds, out) -> str:
    import collections

    st = collections.Counter(ds.status.values.ravel().tolist())
    failed = ", ".join(f"{n} {k}" for k, n in sorted(st.items()) if k != "success")
    return (f"wrote {out}: {ds.attrs['n_points']} points ({ds.attrs['n_computed']} computed, "
            f"{ds.attrs['n_reused']} from the journal) in {ds.attrs['elapsed_s']:.1f} s on "
            f"{ds.attrs['engine']}; " + (f"failed: {failed}" if failed else "all succeeded"))


@cli.command()
@click.option("--amplitude", type=float, default=0.02, show_default=True,
              help="Track amplitude A in m.")
@click.option("--omega", type=float, default=5.0, show_default=True,
              help="Track angular frequency in rad/s.")
@click.option("--t-end", type=float, default=10.0, show_default=True, help="End time in s.")
@click.option("--treatments", default="tanh,karnopp,exact", show_default=True,
              help="Comma-separated: tanh, karnopp, exact (exact is skipped, with a note, "
                   "where not available).")
@_treatment_option("karnopp", "eta")
@_treatment_option("tanh", "C")
@click.option("--rtol", type=float, default=1e-8, show_default=True, help="Relative tolerance.")
@click.option("--atol", type=float, default=1e-6, show_default=True,
              help="Absolute tolerance (the seed's: MATLAB's default).")
@click.option("--integrator", type=click.Choice(["rk23", "rk45"]), default="rk23",
              show_default=True, help="Runge-Kutta pair of the tanh and Karnopp runs.")
@click.option("--rtol-factor", type=float, default=100.0, show_default=True,
              help="Stability: rerun at rtol x and / this factor.")
@click.option("--repeat", type=int, default=5, show_default=True,
              help="Wall time: median of this many solves.")
@click.option("--format", "fmt", type=click.Choice(["text", "markdown", "json"]),
              default="text", show_default=True, help="Output format on stdout.")
@_with(_VEHICLE_OPTIONS)
def compare(amplitude, omega, t_end, treatments, eta, C, rtol, atol, integrator, rtol_factor,
            repeat, fmt, vehicle, speed, vparams, system_file) -> None:
    """Score the seed's treatments (and Exact) on one case by its §3.4 criteria.

    Example: stickslip compare --amplitude 0.02 --omega 5 --t-end 10
    """
    from .seed import compare as run

    _check_flags(positive=[("--omega", omega), ("--t-end", t_end), ("--rtol", rtol),
                           ("--atol", atol), ("--eta", eta), ("--C", C),
                           ("--rtol-factor", rtol_factor)],
                 counts=[("--repeat", repeat)], finite=[("--amplitude", [amplitude])])
    res = run(amplitude, omega, t_end=t_end, treatments=treatments, eta=eta, C=C, rtol=rtol,
              atol=atol, integrator=integrator, rtol_factor=rtol_factor, repeat=repeat,
              system=_vehicle(vehicle, speed, vparams, system_file))
    click.echo({"text": res.to_text, "markdown": res.to_markdown,
                "json": lambda: json.dumps(res.to_dict(), indent=2)}[fmt]())


@cli.command()
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Output directory (created if missing).")
@click.option("--n-omega", type=int, default=500, show_default=True,
              help="Frequencies of the Fig. 8 sweep (the seed: 500), log-spaced in 1-100 rad/s.")
@click.option("--n-omega-study", type=int, default=40, show_default=True,
              help="Frequencies of the eta-study sweep.")
@click.option("--min-time", type=float, default=0.01, show_default=True,
              help="Fig. 8 timing: repeat a point's solve until this many seconds are timed "
                   "(median).")
@click.option("--timing-workers", type=int, default=1, show_default=True,
              help="Local processes of the Fig. 8 timing sweep (1: the most faithful timings).")
@click.option("--fresh", is_flag=True, help="Recompute the sweeps (ignore their journals).")
@_with(_ENGINE_OPTIONS)
def reproduce(out, n_omega, n_omega_study, min_time, timing_workers, fresh, workers, scheduler,
              dask_workers, quiet) -> None:
    """Reproduce the seed paper: Figures 2-8, its eta and C studies, and a report.

    Example: stickslip reproduce --out repro   (then open repro/report.html)
    """
    from .seed import reproduce as run

    _check_flags(counts=[("--n-omega", n_omega), ("--n-omega-study", n_omega_study),
                         ("--timing-workers", timing_workers)])
    if min_time < 0:
        raise ModelError(f"`--min-time` ({min_time}) must be >= 0 (seconds of timed solve).")
    res = run(out, n_omega=n_omega, n_omega_study=n_omega_study, min_time_s=min_time,
              timing_workers=timing_workers, resume=not fresh, engine=_engine(workers, scheduler, dask_workers),
              progress=not quiet)
    click.echo(res.summary())


class _Speeds(click.ParamType):
    """``LO:HI:N`` (N speeds from LO to HI, m/s) or a comma-separated list."""

    name = "LO:HI:N"

    def convert(self, value, param, ctx):
        if isinstance(value, list | tuple):
            return list(value)
        text = str(value)
        try:
            if ":" in text:
                lo, hi, n = text.split(":")
                if int(n) < 1:
                    raise ValueError
                return [float(v) for v in np.linspace(float(lo), float(hi), int(n))]
            return [float(v) for v in text.split(",") if v.strip()]
        except ValueError:
            self.fail(f"{value!r} is not LO:HI:N (e.g. 10:50:9) or a list of speeds in m/s",
                      param, ctx)


@cli.command()
@click.option("--vehicle", default=None, type=click.Choice(list(VEHICLE_NAMES)),
              help="The vehicle preset (or --system).")
@_system_option("A TOML model file instead of --vehicle: inputs placed in m "
                "(input_positions), a body named carbody.")
@click.option("--param", "vparams", type=_Setting(), multiple=True,
              help="A preset parameter, NAME=VALUE (repeatable), e.g. secondary=friction.")
@click.option("--track", default="fra:4", show_default=True,
              help="Track PSD (fra:1 ... fra:6, erri:low or erri:high) or a track file "
                   "(*.toml: random irregularity, defects, measured profile).")
@click.option("--speeds", type=_Speeds(), default="10:50:5", show_default=True,
              help="Speeds in m/s: LO:HI:N or a comma-separated list.")
@click.option("--distance", type=float, default=1000.0, show_default=True,
              help="Length of track run at every speed, m.")
@click.option("--treatment", type=click.Choice(list(TREATMENTS)), default="exact",
              show_default=True, help="Friction treatment.")
@click.option("--seed", type=int, default=1, show_default=True,
              help="Seed of the track realization (the same profile at every speed).")
@click.option("--harmonics", type=int, default=200, show_default=True,
              help="Harmonics of the synthesized profile.")
@click.option("--wavelengths", type=_FloatList(), default="2,100", show_default=True,
              help="Shortest and longest wavelength of the profile, m.")
@click.option("--viscous", is_flag=True,
              help="Run the viscous-damped variant beside it (presets with viscous dampers).")
@click.option("--fresh", is_flag=True,
              help="Ignore and restart the journal (recompute every run).")
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Output directory: ride.nc, ride.png, report.md and the journal of "
                   "finished runs, ride.journal.jsonl (a stopped study resumes from it).")
@_with(_ENGINE_OPTIONS)
@click.pass_context
def ride(ctx, vehicle, system_file, vparams, track, speeds, distance, treatment, seed,
         harmonics, wavelengths, viscous, fresh, out, workers, scheduler, dask_workers,
         quiet) -> None:
    """A vehicle (preset or model file) on a track (PSD or track file) at several speeds:
    comfort and damper figures.

    Example: stickslip ride --vehicle manchester --param primary=friction
    --param secondary=friction --track fra:4 --speeds 10:50:5 --distance 1000 --viscous
    --out ride
    """
    from .ride_study import ride as run

    _check_flags(positive=[("--distance", distance)], counts=[("--harmonics", harmonics),
                                                               ("--workers", workers)],
                 finite=[("--speeds", speeds)])
    engine = _engine(workers, scheduler, dask_workers)
    if len(wavelengths) != 2:
        raise ModelError(f"`--wavelengths` ({wavelengths}) must be two numbers: the shortest "
                         "and the longest wavelength in m.")
    from .track_files import is_track_file

    if is_track_file(track):
        given = [_flag(n) for n in ("seed", "harmonics", "wavelengths")
                 if ctx.get_parameter_source(n) != click.core.ParameterSource.DEFAULT]
        if given:
            raise ModelError(f"`{given[0]}` sets a PSD track's realization; the track file "
                             f"{track} gives its own ([random] seed, harmonics, wavelengths).")
    ds = run(vehicle, system=system_file, track=track, speeds=speeds, distance=distance,
             treatment=treatment, seed=seed, wavelengths=tuple(wavelengths), harmonics=harmonics,
             params=dict(vparams), viscous=viscous, engine=engine, out=out,
             resume=not fresh, progress=not quiet)
    bad = int((ds.status != "success").sum())
    reused = f" ({ds.attrs['n_reused']} from the journal)" if ds.attrs["n_reused"] else ""
    click.echo(f"wrote {out}/ride.nc, ride.png, report.md: {ds.sizes['speed']} speeds{reused}"
               + (f", {bad} runs failed" if bad else ", all succeeded"))


@cli.command()
@click.argument("loops", type=click.Path(dir_okay=False))
@click.option("--law", type=click.Choice(["coulomb", "stribeck", "dahl", "lugre", "learned"]),
              default="stribeck", show_default=True,
              help="The friction law to fit; learned: a neural-network slip law.")
@click.option("--hidden", type=int, default=16, show_default=True,
              help="learned: hidden units of the network.")
@click.option("--holdout", type=float, default=0.25, show_default=True,
              help="learned: fraction of the samples (the last ones) held out to score it.")
@click.option("--displacement", is_flag=True,
              help="learned: the relative displacement is an input of the network too (a "
                   "friction that changes along the stroke).")
@click.option("--fix", "fixed", type=_Setting(), multiple=True,
              help="Hold a parameter at a value, NAME=VALUE (repeatable), e.g. delta=2.")
@click.option("--free", default=None,
              help="The parameters to fit, comma-separated [default: the law's usual set].")
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Output directory: fit.json, fit.png, fit.csv (learned: learned.json, "
                   "fit.json, fit.png).")
def fit(loops, law, hidden, holdout, displacement, fixed, free, out) -> None:
    """Fit a friction law to measured force-displacement loops (CSV: t, x, F).

    Example: stickslip fit loops.csv --law lugre --out fit
    """
    from .identify import fit_file

    if displacement and law != "learned":
        raise ModelError(f"`--displacement` is an input of a learned law; --law {law} is a "
                         "parametric law of the velocity.")
    if law == "learned":
        from .learned import fit_learned_file

        if fixed or free is not None:
            raise ModelError("`--fix`/`--free` set the parameters of a parametric law; "
                             "--law learned has none (use --hidden and --holdout).")
        res = fit_learned_file(loops, out, hidden=hidden, holdout=holdout,
                               displacement=displacement)
        ho = res.held_out
        click.echo(f"learned ({hidden} tanh units): fitted rms {res.train['rms_N']:.3g} N over "
                   f"{res.n_train} slip samples; held out rms {ho.get('rms_N', float('nan')):.3g}"
                   f" N, R² {ho.get('r2', float('nan')):.6f} over {res.n_held_out}; wrote "
                   f"{out}/learned.json, fit.json, fit.png")
        return

    fx = {}
    for name, value in fixed:
        if isinstance(value, str):
            raise ModelError(f"`--fix {name}={value}`: the value must be a number.")
        fx[name] = value
    names = None if free is None else tuple(n.strip() for n in free.split(",") if n.strip())
    res = fit_file(loops, law, out, free=names, fixed=fx)
    pars = ", ".join(f"{n} = {v:.6g} ± {s:.2g}" for n, v, s in
                     zip(res.names, res.values, res.stderr))
    click.echo(f"{law}: {pars}; rms {res.rms:.3g} N, R² {res.r2:.6f} over {res.n_used} "
               f"samples; wrote {out}/fit.json, fit.png, fit.csv")


@cli.command()
@click.option("--jobs", type=click.IntRange(min=1), default=None,
              help="Processes compiling at once [default: the machine's cores].")
@click.option("--force", is_flag=True,
              help="Compile again even if a complete precompile of these sources is recorded.")
def precompile(jobs, force) -> None:
    """Compile every kernel into numba's cache now, in parallel (~4 min on 2 cores), so that
    every treatment's first run starts in about a second.

    Example: stickslip precompile --jobs 4
    """
    from .precompile import precompile as run

    done = run(jobs=jobs, force=force, progress=lambda line: click.echo(line, err=True))
    if not done:
        click.echo("already precompiled for these sources (use --force to compile again)")
        return
    click.echo(f"compiled {len(done)} kernel families: "
               + ", ".join(f"{k} {v:.0f} s" for k, v in done.items()))


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that every ``finally`` runs: partial outputs are
    removed (`stickslip.io.atomic_write`), sweep workers are stopped, the journal is kept."""


def _on_sigterm(signum, frame):
    raise _Terminated


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; bad input gives one line on stderr and exit code 2; SIGINT
    and SIGTERM stop cleanly with one line and exit codes 130 and 143."""
    import signal
    import threading

    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        cli.main(args=argv, prog_name="stickslip", standalone_mode=False)
    except _Terminated:
        click.echo("stickslip: terminated (SIGTERM): finished outputs are kept, partial ones "
                   "removed; a sweep resumes from its journal", err=True)
        sys.exit(143)
    except click.exceptions.Exit as exc:  # --help, --version
        sys.exit(exc.exit_code)
    except click.exceptions.Abort:
        click.echo("stickslip: interrupted: finished outputs are kept, partial ones removed",
                   err=True)
        sys.exit(130)
    except click.UsageError as exc:
        msg = " ".join(exc.format_message().split())  # click's lists come one per line
        click.echo(f"stickslip: error: {msg} (see `stickslip {_cmd(argv)}--help`)", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except ModelError as exc:
        click.echo(f"stickslip: error: {exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except OSError as exc:
        click.echo(f"stickslip: error: {exc.strerror or exc}: {exc.filename or ''}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def entry() -> None:
    """The ``stickslip`` console script: `main`, then a fast exit. Every output file is
    written and closed by then; skipping the interpreter's teardown of numba, LLVM, xarray and
    HDF5 saves ~0.25 s per command (measured), a tenth of a short run."""
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _cmd(argv) -> str:
    args = sys.argv[1:] if argv is None else argv
    return f"{args[0]} " if args and not args[0].startswith("-") else ""


if __name__ == "__main__":  # pragma: no cover
    main()
