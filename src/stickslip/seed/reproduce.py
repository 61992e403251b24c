"""`reproduce`: the seed's whole study -- Figures 2-8, its η and C studies, and a report.

Every output file is documented in ``docs/study.md``. The report is rendered from the study's
data by `stickslip.seed.report` (a Jinja2 template, Markdown to HTML by Python-Markdown).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import check_count, check_positive
from ..excitation import Harmonic
from ..io import output_dir, write_json, write_text
from ..metrics import median_solve_time, stick_metrics, trajectory_error
from ..model.presets import seed_2dof
from ..plotting import save_png
from ..simulate import simulate
from ..sweep import Processes, omega_grid, sweep
from ..treatments import Exact, Karnopp, Regularized
from . import figures as F
from .compare import C_STUDY, ETA_STUDY, SEED_CASE, SEED_TOLERANCES, Comparison, compare, jsonable
from .laws import fig_friction_laws, friction_law_study
from .report import render_report

#: the η and C studies at single cases (name -> (A in m, ω in rad/s))
STUDY_CASES = {"seed case: A = 20 mm, ω = 5 rad/s": (0.02, 5.0),
               "long stick: A = 2 mm, ω = 2 rad/s": (0.002, 2.0)}


@dataclass(frozen=True, eq=False)
class Reproduction:
    """What `reproduce` wrote: ``files`` (name -> path), the seed-case `Comparison`, the
    Fig. 8 sweep dataset, and the wall time of the whole job."""

    out: Path
    files: dict
    comparison: Comparison
    fig8: Any
    elapsed_s: float
    timings: dict

    def summary(self) -> str:
        return (f"wrote {len(self.files)} files to {self.out} in {self.elapsed_s:.1f} s "
                f"(report: {self.files['report.html'].name}, {self.files['report.md'].name})")


def reproduce(
    out,
    *,
    n_omega: int = 500,
    n_omega_study: int = 40,
    engine=None,
    timing_workers: int = 1,
    progress: bool = True,
    min_time_s: float = 0.01,
    resume: bool = True,
) -> Reproduction:
    """Reproduce the seed's study: Figures 2-8, the η and C studies, and a report.

    Parameters
    ----------
    out : path
        Output directory (created if missing). See ``docs/study.md`` for every file.
    n_omega : int
        Frequencies of the Fig. 8 sweep, log-spaced in 1-100 rad/s (the seed: 500).
    n_omega_study : int
        Frequencies of the η-study sweep (``min(n_omega, n_omega_study)``).
    engine : Processes or Dask, optional
        Where the η-study sweep runs (default: local processes, all cores).
    timing_workers : int
        Local processes of the Fig. 8 timing sweep (default 1). One process gives the most
        faithful wall times: on this project's 2-vCPU machine, two concurrent workers made the
        95th percentile of the time per RHS evaluation 2.2x (tanh) to 2.6x (Karnopp) its
        median, against 1.1x in one process, for a 1.5x faster sweep.
    progress : bool
        Progress bars on stderr.
    min_time_s : float
        Fig. 8 timing: each point is solved again (up to 20 times) until its timed solves add
        up to this (s); its wall time is their median. Keeps the ratio of cheap points honest.
    resume : bool
        Reuse sweep points already journaled in ``out`` (default).

    Returns
    -------
    Reproduction
    """
    tic = time.perf_counter()
    # every input is checked before anything is written
    n_omega = check_count("n_omega", n_omega, minimum=2)
    n_omega_study = check_count("n_omega_study", n_omega_study, minimum=2)
    timing_workers = check_count("timing_workers", timing_workers)
    min_time_s = check_positive("min_time_s", min_time_s, "the least timed solve per Fig. 8 "
                                "point in s", allow_zero=True)
    outdir = output_dir(out)
    engine = Processes() if engine is None else engine
    files: dict[str, Path] = {}
    timings: dict[str, float] = {}

    def save(fig, name):
        p = outdir / name
        save_png(fig, p)
        files[name] = p

    def lap(name, t0):
        timings[name] = time.perf_counter() - t0
        return time.perf_counter()

    t0 = time.perf_counter()
    system = seed_2dof()
    sc = SEED_CASE
    cmp_ = compare(sc["amplitude"], sc["omega"], t_end=sc["t_end"], C=sc["C"], eta=sc["eta"],
                   system=system)
    rt, rk, rx = (cmp_.results[t] for t in ("tanh", "karnopp", "exact"))
    t0 = lap("seed case: compare (3 treatments x 3 tolerances)", t0)

    win = (8.0, 10.0)
    save(F.fig2_velocities(rk, t_window=win), "fig2_velocities.png")
    save(F.fig3_friction_forces(rt, rk, t_window=win), "fig3_friction_forces.png")
    save(F.fig4_step_size(rt, rk, t_window=win), "fig4_step_size.png")
    save(F.fig5_relative_velocities(rt, rk, t_window=win), "fig5_relative_velocities.png")
    save(F.fig5_relative_velocities(rt, rk, t_window=win, zoom=50.0, res_exact=rx),
         "fig6_relative_velocities_x50.png")
    save(F.fig7_friction_laws(system, C=sc["C"], eta=sc["eta"], res_tanh=rt, res_karnopp=rk),
         "fig7_friction_laws.png")
    t0 = lap("figures 2-7", t0)

    # Fig. 8: both treatments, the same compiled RK23 at the same tolerances, timed the same
    # way (Stats.wall_time_s, record=False, median of repeated solves for the cheap points)
    grid = {"amplitude": (0.002, 0.02), "omega": omega_grid(1.0, 100.0, n_omega)}
    ds8 = sweep(grid, ("tanh", "karnopp"), fixed={"C": sc["C"], "eta": sc["eta"]},
                t_end=sc["t_end"], **SEED_TOLERANCES, record=False, min_time_s=min_time_s,
                engine=Processes(timing_workers), out=outdir / "fig8_sweep.nc", resume=resume,
                progress=progress)
    files["fig8_sweep.nc"] = outdir / "fig8_sweep.nc"
    t0 = lap(f"Fig. 8 sweep ({ds8.attrs['n_points']} points, "
             f"{ds8.attrs['n_computed']} computed)", t0)

    # η study (§4.2): Karnopp over a coarser grid for each η, with every metric
    grid_s = {"amplitude": (0.002, 0.02),
              "omega": omega_grid(1.0, 100.0, min(n_omega, n_omega_study)),
              "eta": list(ETA_STUDY)}
    dse = sweep(grid_s, ("karnopp",), t_end=sc["t_end"], **SEED_TOLERANCES, record=True, engine=engine,
                out=outdir / "eta_study.nc", resume=resume, progress=progress)
    files["eta_study.nc"] = outdir / "eta_study.nc"
    t0 = lap(f"η-study sweep ({dse.attrs['n_points']} points)", t0)
    save(F.fig8_time_ratio(ds8, stick=dse), "fig8_time_ratio.png")
    save(F.fig_eta_study(dse), "fig_eta_study.png")
    t0 = lap("figures 8 and η", t0)

    # the η and C studies at single cases, with errors against Exact
    eta_rows, c_rows = [], []
    for name, (A, w) in STUDY_CASES.items():
        exc = Harmonic(A, w)
        ref = simulate(system, exc, Exact(), t_span=sc["t_end"], raise_on_failure=False)
        for eta in ETA_STUDY:
            eta_rows.append(_study_row(name, "eta", eta, system, exc, Karnopp(eta), ref,
                                       sc["t_end"]))
        for C in C_STUDY:
            c_rows.append(_study_row(name, "C", C, system, exc, Regularized(C), ref,
                                     sc["t_end"]))
    save(F.fig_C_study(c_rows, "Exact"), "fig_C_study.png")
    t0 = lap("η and C studies at two cases", t0)

    # beyond Coulomb (seed §2.2-2.3): Stribeck and LuGre dampers on the seed's case
    law_rows, law_results = friction_law_study(sc["amplitude"], sc["omega"], sc["t_end"])
    save(fig_friction_laws(law_results, t_window=win), "fig_friction_laws.png")
    t0 = lap("friction laws (Coulomb, Stribeck, LuGre)", t0)

    summary8 = fig8_summary(ds8)
    study = {"comparison": cmp_.to_dict(), "fig8_summary": summary8, "eta_study": eta_rows,
             "C_study": c_rows, "friction_laws": law_rows, "reference": "Exact",
             "timings_s": timings}
    context = dict(comparison=cmp_, ds8=ds8, summary8=summary8, eta_rows=eta_rows,
                   c_rows=c_rows, law_rows=law_rows, system=system, timings=timings, engine=engine,
                   n_omega=n_omega, timing_workers=Processes(timing_workers))
    elapsed = time.perf_counter() - tic
    md, page = render_report(context, outdir, elapsed)
    for name, text in (("report.md", md), ("report.html", page)):
        write_text(outdir / name, text)
        files[name] = outdir / name
    study["elapsed_s"] = elapsed
    write_json(outdir / "study.json", jsonable(study))
    files["study.json"] = outdir / "study.json"
    return Reproduction(out=outdir, files=files, comparison=cmp_, fig8=ds8,
                        elapsed_s=time.perf_counter() - tic, timings=timings)


def _study_row(case, pname, pval, system, exc, tr, ref, t_end) -> dict:
    """One row of the η or C study: the run's cost, stick metrics and error against ``ref``."""
    r = simulate(system, exc, tr, t_span=t_end, raise_on_failure=False, **SEED_TOLERANCES)
    err = trajectory_error(r, ref) if ref.stats.success else None
    met = stick_metrics(r)
    wall, _ = median_solve_time(lambda: simulate(system, exc, tr, t_span=t_end, record=False,
                                                 raise_on_failure=False, **SEED_TOLERANCES
                                                 ).stats.wall_time_s,
                                1, min_time_s=0.01)
    names = system.friction_names
    mx = r.max_abs()
    return {
        "case": case, pname: pval, "status": r.stats.status, "nfev": r.stats.nfev,
        "n_steps": r.stats.n_steps, "wall_time_s": wall,
        "stick_fraction": {nm: float(met["stick_fraction"][j]) for j, nm in enumerate(names)},
        "creep": float(np.nanmax(met["creep"])) if np.any(np.isfinite(met["creep"])) else 0.0,
        "max_abs_q": {nm: mx[nm] for nm in system.dof_names},
        "error": float(np.max(err["y_rel"])) if err is not None else math.nan,
        "vrel_error": float(np.max(err["vrel_abs"])) if err is not None else math.nan,
        "stick_pp": float(np.max(np.abs(err["stick_fraction_pp"]))) if err is not None
        else math.nan,
    }


def fig8_summary(ds) -> list[dict]:
    """Fig. 8 in numbers: per amplitude, the min/median/max time and RHS-evaluation ratios
    (tanh / Karnopp), their values at selected frequencies, and the bounds the tests check."""
    out = []
    t_, k_ = ds.sel(treatment="tanh"), ds.sel(treatment="karnopp")
    for A in ds.amplitude.values:
        tr = (t_.wall_time_s / k_.wall_time_s).sel(amplitude=A).values
        nr = (t_.nfev / k_.nfev).sel(amplitude=A).values.astype(float)
        ok = ((t_.status == "success") & (k_.status == "success")).sel(amplitude=A).values
        om = ds.omega.values
        row = {"amplitude_m": float(A), "n_failed": int((~ok).sum()),
               "time_ratio_min": float(np.nanmin(tr[ok])), "time_ratio_median":
               float(np.nanmedian(tr[ok])), "time_ratio_max": float(np.nanmax(tr[ok])),
               "nfev_ratio_min": float(np.nanmin(nr[ok])), "nfev_ratio_median":
               float(np.nanmedian(nr[ok])), "nfev_ratio_max": float(np.nanmax(nr[ok])),
               "at": []}
        for w in (1, 2, 5, 10, 20, 50, 100):
            i = int(np.argmin(np.abs(np.log(om / w))))
            row["at"].append({"omega": float(om[i]), "time_ratio": float(tr[i]),
                              "nfev_ratio": float(nr[i])})
        lo, hi = om <= 2, om >= 20
        row["nfev_ratio_min_omega_le_2"] = float(np.nanmin(nr[lo])) if lo.any() else math.nan
        row["nfev_ratio_max_omega_ge_20"] = float(np.nanmax(nr[hi])) if hi.any() else math.nan
        out.append(row)
    return out
