"""Compiled `simulate` vs scipy's `solve_ivp` on the seed case, both treatments, one run.

    python benchmarks/bench_rk.py [--repeat-ours 21] [--repeat-scipy 5] [--json out.json]

The peer is the best a competent Python user would write without stickslip: the same 2-DOF model
as a lean plain-Python RHS (floats and `math`, constants folded in, the Karnopp stick forces
written out for two elements; benchmarks/peers.py) given to `solve_ivp(method="RK23")` with the
same tolerances. The general peer (numpy, the box problem enumerated at every call, as a user
would write for any structure; tests/reference/scipy_rk.py, the tests' reference) is a second
column. Ours is timed warm (kernels compiled and loaded), as `stats.wall_time_s` (the compiled
solve) and end to end (`simulate()` including result assembly). Medians of repeats; the
machines are shared and noisy, so read the ratios. Finally a second `stickslip simulate`
process is timed (numba cache warm) end to end.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from reference.scipy_rk import solve_seed  # noqa: E402

import peers  # noqa: E402  (benchmarks/ is on sys.path for a script)
from stickslip import Harmonic, Karnopp, Regularized, seed_2dof, simulate  # noqa: E402
from _timing import median_time  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat-ours", type=int, default=21)
    ap.add_argument("--repeat-scipy", type=int, default=5)
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers as JSON")
    args = ap.parse_args(argv)

    system, track = seed_2dof(), Harmonic(0.02, 5.0)
    rows = []
    for name, treatment in (("tanh", Regularized(9000.0)), ("karnopp", Karnopp(1e-6))):
        simulate(system, track, treatment, t_span=10.0, atol=1e-6)  # warm: compile / load the cache
        walls = []

        def ours():
            res = simulate(system, track, treatment, t_span=10.0, atol=1e-6)
            walls.append(res.stats.wall_time_s)
            return res

        t_ours_e2e, res = median_time(ours, args.repeat_ours)
        t_ours = statistics.median(walls)
        t_scipy, ref = median_time(lambda: peers.solve(name), args.repeat_scipy)
        t_general, gen = median_time(lambda: solve_seed(name), max(1, args.repeat_scipy // 2))
        # the lean peer computes the same solution as the general one (same algorithm)
        agree = float(np.abs(ref.y[:2, -1] - gen.y[:2, -1]).max())
        rows.append(dict(treatment=name, ours_solve_s=t_ours, ours_simulate_s=t_ours_e2e,
                         scipy_s=t_scipy, scipy_general_s=t_general,
                         ratio_solve=t_scipy / t_ours, ratio_simulate=t_scipy / t_ours_e2e,
                         ratio_general=t_general / t_ours, lean_vs_general_m=agree,
                         ours_steps=res.stats.n_steps, scipy_steps=int(ref.t.size - 1),
                         ours_nfev=res.stats.nfev, scipy_nfev=int(ref.nfev)))

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "stickslip", "simulate", "--treatment", "karnopp",
               "--amplitude", "0.02", "--omega", "5", "--t-end", "10",
               "--out", f"{tmp}/run.csv", "--summary", f"{tmp}/run.json"]
        subprocess.run(cmd, check=True, capture_output=True)  # first: fills the numba cache
        cli = []
        for _ in range(3):
            tic = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            cli.append(time.perf_counter() - tic)
    t_cli = statistics.median(cli)

    print("Seed case: omega = 5 rad/s, A = 20 mm, 10 s from rest, RK23, rtol 1e-8, atol 1e-6")
    print(f"medians of {args.repeat_ours} (ours) and {args.repeat_scipy} (scipy) runs\n")
    print("| treatment | stickslip solve | stickslip simulate() | scipy, lean RHS | ratio (solve)"
          " | ratio (simulate) | scipy, general RHS | ratio vs general | steps ours / scipy | "
          "RHS evals ours / scipy |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['treatment']} | {r['ours_solve_s'] * 1e3:.2f} ms | "
              f"{r['ours_simulate_s'] * 1e3:.2f} ms | {r['scipy_s']:.3f} s | "
              f"{r['ratio_solve']:.0f}x | {r['ratio_simulate']:.0f}x | "
              f"{r['scipy_general_s']:.3f} s | {r['ratio_general']:.0f}x | "
              f"{r['ours_steps']} / {r['scipy_steps']} | {r['ours_nfev']} / {r['scipy_nfev']} |")
    for r in rows:
        print(f"lean vs general scipy peer, {r['treatment']}: final |dy| = "
              f"{r['lean_vs_general_m']:.1e} m")
    print(f"\nsecond `stickslip simulate` process (numba cache warm), end to end: {t_cli:.2f} s "
          f"(median of 3)")
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "cli_second_process_s": t_cli}, indent=2))


if __name__ == "__main__":
    main()
