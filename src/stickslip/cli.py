"""The ``stickslip`` command: a thin layer over the library (one library call, one print).

Errors in the input are reported as one line on stderr with exit code 2, never a traceback;
outputs are written atomically (no partial file is ever left behind).
"""

from __future__ import annotations

import json
import sys

import click

from .errors import ModelError, SolverError

EXIT_BAD_INPUT = 2
EXIT_SOLVER_FAILED = 3


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="stickslip")
def cli() -> None:
    """Railway suspensions (and any linear structure) with dry friction: true stick-slip, fast."""


@cli.command()
@click.option("--treatment", required=True, type=click.Choice(["tanh", "karnopp", "exact"]),
              help="Friction treatment: the seed's continuous tanh law, its Karnopp switch "
                   "model, or exact event-driven Coulomb friction.")
@click.option("--amplitude", required=True, type=float, help="Track amplitude A in m (seed: 0.002 or 0.02).")
@click.option("--omega", required=True, type=float, help="Track angular frequency in rad/s (seed: 1-100).")
@click.option("--t-end", required=True, type=float, help="End time in s (start at 0, from rest).")
@click.option("--rtol", default=1e-8, show_default=True, type=float, help="Relative tolerance (seed: RelTol 1e-8).")
@click.option("--atol", default=1e-6, show_default=True, type=float, help="Absolute tolerance (MATLAB's default).")
@click.option("--eta", default=1e-6, show_default=True, type=float, help="Karnopp stick band half-width in m/s.")
@click.option("--C", "C", default=9000.0, show_default=True, type=float, help="tanh steepness in s/m.")
@click.option("--integrator", default="rk23", show_default=True, type=click.Choice(["rk23", "rk45"]),
              help="Bogacki-Shampine 3(2) (ode23) or Dormand-Prince 5(4) (ode45).")
@click.option("--dt-out", default=1e-3, show_default=True, type=float,
              help="Output grid of the exact treatment in s (events are added).")
@click.option("--max-steps", default=10_000_000, show_default=True, type=int, help="Step limit.")
@click.option("--m1", default=3000.0, show_default=True, type=float, help="Bogie mass in kg.")
@click.option("--m2", default=10000.0, show_default=True, type=float, help="Half carbody mass in kg.")
@click.option("--k1", default=2.5e6, show_default=True, type=float, help="Primary stiffness in N/m.")
@click.option("--k2", default=2.5e6, show_default=True, type=float, help="Secondary stiffness in N/m.")
@click.option("--fs-max1", default=5000.0, show_default=True, type=float, help="Primary friction limit in N.")
@click.option("--fs-max2", default=5000.0, show_default=True, type=float, help="Secondary friction limit in N.")
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="CSV file: one row per accepted step (exact: output grid plus event rows).")
@click.option("--summary", type=click.Path(dir_okay=False), default=None,
              help="Optional JSON summary (counters, stick fractions, maxima, energy balance).")
def simulate(treatment, amplitude, omega, t_end, rtol, atol, eta, C, integrator, dt_out,
             max_steps, m1, m2, k1, k2, fs_max1, fs_max2, out, summary) -> None:
    """Simulate the seed's 2-DOF bogie + carbody on a sinusoidal track.

    Example: stickslip simulate --treatment karnopp --amplitude 0.02 --omega 5 --t-end 10
    --out run.csv --summary run.json
    """
    from . import Exact, Harmonic, Karnopp, Regularized, seed_2dof
    from . import simulate as run
    from .errors import check_finite, check_positive
    from .io import atomic_write, check_writable

    # validate here too, so that each message names the command-line option
    check_finite("--amplitude", amplitude, "the track amplitude A in m")
    for flag, val, meaning in (
        ("--omega", omega, "the track angular frequency in rad/s"),
        ("--t-end", t_end, "the end time in s"),
        ("--rtol", rtol, "the relative tolerance"), ("--atol", atol, "the absolute tolerance"),
        ("--eta", eta, "the half-width of the Karnopp stick band in m/s"),
        ("--C", C, "the steepness of the tanh friction law in s/m"),
        ("--dt-out", dt_out, "the output interval of the exact treatment in s"),
        ("--m1", m1, "the bogie mass in kg"), ("--m2", m2, "the half carbody mass in kg"),
        ("--k1", k1, "the primary stiffness in N/m"), ("--k2", k2, "the secondary stiffness in N/m"),
        ("--fs-max1", fs_max1, "the primary friction limit in N"),
        ("--fs-max2", fs_max2, "the secondary friction limit in N"),
    ):
        check_positive(flag, val, meaning)
    if max_steps < 1:
        raise ModelError(f"`--max-steps` ({max_steps}) must be a positive integer.")
    check_writable(out, "--out")
    if summary is not None:
        check_writable(summary, "--summary")
    system = seed_2dof(m1=m1, m2=m2, k1=k1, k2=k2, fs_max1=fs_max1, fs_max2=fs_max2)
    tr = {"tanh": lambda: Regularized(C), "karnopp": lambda: Karnopp(eta), "exact": Exact}[treatment]()
    try:
        res = run(system, Harmonic(amplitude, omega), tr, t_span=t_end, rtol=rtol, atol=atol,
                  integrator=integrator, dt_out=dt_out, max_steps=max_steps)
        failure = None
    except SolverError as exc:  # keep what was computed: write it, then fail
        res, failure = exc.result, exc
    if res is not None:
        res.to_csv(out)
        if summary is not None:
            with atomic_write(summary) as tmp, open(tmp, "w") as fh:
                json.dump(res.summary(), fh, indent=2)
        st = res.stats
        sf = ", ".join(f"{k} {v:.1%}" for k, v in res.summary()["stick_fraction"].items())
        click.echo(f"{tr.name}: {st.status}, {st.n_steps} steps ({st.n_rejected} rejected), "
                   f"{st.nfev} RHS evaluations, {st.n_events} events, "
                   f"{st.wall_time_s * 1e3:.2f} ms; stuck {sf}; wrote {out}")
    if failure is not None:
        click.echo(f"stickslip: error: {failure} (partial results written)", err=True)
        sys.exit(EXIT_SOLVER_FAILED)


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI; bad input gives one line on stderr and exit code 2."""
    try:
        cli.main(args=argv, prog_name="stickslip", standalone_mode=False)
    except click.exceptions.Exit as exc:  # --help, --version
        sys.exit(exc.exit_code)
    except click.exceptions.Abort:
        click.echo("stickslip: aborted", err=True)
        sys.exit(130)
    except click.UsageError as exc:
        msg = exc.format_message().replace("\n", " ")
        click.echo(f"stickslip: error: {msg} (see `stickslip {_cmd(argv)}--help`)", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except ModelError as exc:
        click.echo(f"stickslip: error: {exc}", err=True)
        sys.exit(EXIT_BAD_INPUT)
    except OSError as exc:
        click.echo(f"stickslip: error: {exc.strerror or exc}: {exc.filename or ''}", err=True)
        sys.exit(EXIT_BAD_INPUT)


def _cmd(argv) -> str:
    args = sys.argv[1:] if argv is None else argv
    return f"{args[0]} " if args and not args[0].startswith("-") else ""


if __name__ == "__main__":  # pragma: no cover
    main()
