"""Benchmark: the seed's full Fig. 8 sweep, end to end, against scipy's solve_ivp; `reproduce`.

    .venv/bin/python benchmarks/bench_sweep.py [--n-omega 500] [--scipy-sample 8] [--skip-reproduce]

1. ``stickslip sweep`` of the full Fig. 8 grid (2 amplitudes x 500 log-spaced omega in
   1-100 rad/s x {tanh, karnopp}, t = 0-10 s, RK23, rtol 1e-8, atol 1e-6), timed end to end as a
   fresh process (interpreter start, imports, kernel loading, pool, journal, netCDF): with
   ``--no-record`` (counters and wall times: what Fig. 8 needs) and with every metric.
   Target: <= 30 s on a 2-core machine.
   The floor is the sum of the points' compiled-solve wall times divided by the workers: the
   sweep's overhead above it (start-up, imports, kernel loading, pool, journal, dataset) is
   printed; target <= 10 % of the floor.
2. A sample of the same sweep's points through ``scipy.integrate.solve_ivp(method="RK23")`` with
   the lean plain-Python right-hand sides of ``benchmarks/peers.py`` -- what a competent Python
   user would write: the tanh law, and the Karnopp switch model with the consistent stick forces --
   extrapolated to the full sweep two ways: (a) each treatment's median scipy seconds per RHS
   evaluation times the sweep's total RHS evaluations of that treatment (scipy's RK23 and
   stickslip's take the same steps: same tableau, same step control); (b) the sample's mean time
   per point times the number of points.
3. ``stickslip reproduce`` end to end at the full grid as a fresh process. Target: <= 2 min.

Prints one table with medians and ratios.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import peers  # benchmarks/ is on sys.path for a script

HERE = Path(__file__).resolve().parent
STICKSLIP = [sys.executable, "-m", "stickslip"]

def scipy_point(treatment, A, w, t_end=10.0):
    tic = time.perf_counter()
    sol = peers.solve(treatment, A, w, t_end)
    return time.perf_counter() - tic, sol.nfev, sol.status


def run(cmd, env=None) -> tuple[float, str]:
    tic = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    el = time.perf_counter() - tic
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-2000:]}")
    return el, p.stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-omega", type=int, default=500)
    ap.add_argument("--scipy-sample", type=int, default=8,
                    help="points of the sweep run through solve_ivp (even: both treatments)")
    ap.add_argument("--skip-reproduce", action="store_true")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args()

    import stickslip
    from stickslip.sweep import open_sweep

    load0 = os.getloadavg()
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep."))
    grid = ["--amplitudes", "0.002,0.02", "--omega-min", "1", "--omega-max", "100",
            "--n-omega", str(args.n_omega), "--treatments", "tanh,karnopp", "--t-end", "10",
            "--rtol", "1e-8", "--atol", "1e-6", "--integrator", "rk23", "--fresh", "--quiet"]
    if args.workers:
        grid += ["--workers", str(args.workers)]
    n_points = 2 * args.n_omega * 2
    el, line = run(STICKSLIP + ["sweep"] + grid + ["--no-record", "--out", str(tmp / "a.nc")])
    print(line, file=sys.stderr)
    rows.append(("stickslip sweep --no-record (end to end)", n_points, el, "target <= 30 s"))
    ds = open_sweep(tmp / "a.nc")
    el, line = run(STICKSLIP + ["sweep"] + grid + ["--out", str(tmp / "b.nc")])
    print(line, file=sys.stderr)
    rows.append(("stickslip sweep, all metrics (end to end)", n_points, el, ""))
    solve_sum = float(ds.wall_time_s.sum())
    workers = args.workers or os.cpu_count() or 1
    floor = solve_sum / workers
    rows.append(("  sum of compiled-solve wall times (no-record run)", n_points, solve_sum, ""))
    rows.append((f"  floor: that sum / {workers} workers", n_points, floor,
                 f"overhead of the sweep above it: {(rows[0][2] / floor - 1) * 100:.0f} % "
                 "(target <= 10 %)"))

    # scipy sample: spread over cheap and costly points, both treatments at each (A, omega)
    picks = [(0.002, 1.0), (0.02, 5.0), (0.002, 20.0), (0.02, 100.0), (0.02, 1.0),
             (0.002, 5.0), (0.02, 20.0), (0.002, 100.0)][: max(1, args.scipy_sample // 2)]
    per_nfev = {"tanh": [], "karnopp": []}
    sample_t = []
    print(f"{'scipy sample':<22}{'A [m]':>8}{'omega':>9}{'scipy [s]':>11}{'nfev scipy':>12}"
          f"{'nfev ours':>11}{'ours [ms]':>11}{'speed-up':>10}", file=sys.stderr)
    for A, w in picks:
        i = int(np.argmin(np.abs(ds.omega.values - w)))
        wg = float(ds.omega.values[i])
        for tr in ("tanh", "karnopp"):
            t, nfev, status = scipy_point(tr, A, wg)
            p = ds.sel(treatment=tr, amplitude=A, omega=wg)
            ours = float(p.wall_time_s)
            per_nfev[tr].append(t / nfev)
            sample_t.append(t)
            print(f"{tr:<22}{A:>8g}{wg:>9.3g}{t:>11.3f}{nfev:>12d}{int(p.nfev):>11d}"
                  f"{ours * 1e3:>11.2f}{t / ours:>10.0f}", file=sys.stderr)
    nfev_total = {tr: float(ds.nfev.sel(treatment=tr).sum()) for tr in per_nfev}
    scipy_a = sum(np.median(per_nfev[tr]) * nfev_total[tr] for tr in per_nfev)
    scipy_b = float(np.mean(sample_t)) * n_points
    rows.append((f"scipy solve_ivp RK23, {len(sample_t)} points measured", len(sample_t),
                 sum(sample_t), ""))
    rows.append(("scipy, full sweep extrapolated (a) s/nfev x total nfev", n_points, scipy_a,
                 f"{scipy_a / rows[0][2]:.0f}x the stickslip sweep"))
    rows.append(("scipy, full sweep extrapolated (b) mean s/point x points", n_points, scipy_b,
                 f"{scipy_b / rows[0][2]:.0f}x the stickslip sweep"))
    for tr in per_nfev:
        rows.append((f"  scipy median time per RHS evaluation, {tr}", 0,
                     float(np.median(per_nfev[tr])) * 1e6, "µs (not s)"))
        ours_ns = float(np.median((ds.wall_time_s / ds.nfev).sel(treatment=tr))) * 1e9
        rows.append((f"  stickslip median time per RHS evaluation, {tr}", 0, ours_ns,
                     "ns (not s)"))

    if not args.skip_reproduce:
        el, line = run(STICKSLIP + ["reproduce", "--out", str(tmp / "repro"), "--n-omega",
                                    str(args.n_omega), "--fresh", "--quiet"])
        print(line, file=sys.stderr)
        rows.append((f"stickslip reproduce --n-omega {args.n_omega} (end to end)", 0, el,
                     "target <= 120 s"))

    print(f"\nstickslip {stickslip.__version__}, {os.cpu_count()} CPUs, Python "
          f"{sys.version.split()[0]}; load average before {load0[0]:.2f}, after "
          f"{os.getloadavg()[0]:.2f} (other work on the machine inflates every time); "
          f"outputs in {tmp}")
    print(f"{'what':<58}{'points':>8}{'time':>12}  note")
    for what, n, t, note in rows:
        unit = "" if "not s" in note else " s"
        print(f"{what:<58}{n if n else '':>8}{t:>10.2f}{unit:<2}  {note}")


if __name__ == "__main__":
    main()
