"""Benchmark: the freight presets with load-dependent friction under Exact, Karnopp and tanh.

    .venv/bin/python benchmarks/bench_vehicles.py [--quick] [--t-end 10] [--json FILE]

Each freight preset (`three_piece_wagon` variable and constant, `y25_wagon`; laden) on a
40-harmonic track (0.5-20 Hz, 3 mm rms, log-spaced, amplitudes ~ 1/f, random phases) at
20 m/s for 10 s: `Exact()` (compiled solve, median), `Karnopp(1e-6)` RK23 and tanh
(`Regularized(1e4)`) RK23 at the seed's rtol 1e-8, with their largest displacement error
against Exact on its output grid. Target: Exact >= 1000x faster than real time (<= 10 ms for
10 s). One table; medians; ratios in the same run.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "benchmarks")]

from stickslip import Exact, Karnopp, Regularized, simulate  # noqa: E402
from stickslip.model.vehicles import three_piece_wagon, y25_wagon  # noqa: E402

from _timing import solve_time, table, track_harmonics  # noqa: E402


def error(res, ex):
    g = ~ex.is_event
    return max(float(np.abs(np.interp(ex.t[g], res.t, res.q[:, i]) - ex.q[g, i]).max())
               for i in range(ex.q.shape[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, 2 s")
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--json", default=None, help="also write the numbers as JSON here")
    args = ap.parse_args()
    T = 2.0 if args.quick else args.t_end
    rep = 3 if args.quick else 7
    exc = track_harmonics(40, 0.003, 0.5, 20.0)
    presets = [("three-piece, variable (Barber)", three_piece_wagon(damping="variable")),
               ("three-piece, constant (Ride Control)", three_piece_wagon(damping="constant")),
               ("Y25 (Lenoir links)", y25_wagon())]
    rows, out = [], {}
    for name, sy in presets:
        t_e, ex = solve_time(lambda: simulate(sy, exc, Exact(), t_span=T), rep)
        t_k, ka = solve_time(lambda: simulate(sy, exc, Karnopp(1e-6), t_span=T, atol=1e-6), 1)
        t_t, ta = solve_time(lambda: simulate(sy, exc, Regularized(1e4), t_span=T, atol=1e-6), 1)
        c = ex.settings["counters"]
        hit = c["mode_hits"] / max(1, c["mode_hits"] + c["mode_misses"])
        e_k, e_t = error(ka, ex), error(ta, ex)
        rows.append((name, f"{int(sy.loaded.sum())}", f"{t_e * 1e3:.1f} ms",
                     f"{ex.stats.n_events}", f"{T / t_e:.0f}", f"{t_k * 1e3:.0f} ms",
                     f"{e_k:.1e}", f"{t_k / t_e:.0f}", f"{t_t * 1e3:.0f} ms", f"{e_t:.1e}",
                     f"{t_t / t_e:.0f}", f"{abs(ex.energy_balance()['relative']):.0e}",
                     f"{hit:.0%}"))
        out[name] = dict(exact_s=t_e, karnopp_s=t_k, tanh_s=t_t, karnopp_error_m=e_k,
                         tanh_error_m=e_t, events=int(ex.stats.n_events), counters=c)
    head = ["loaded", "Exact", "events", "x real time", "Karnopp RK23", "its error (m)",
            "x Exact", "tanh RK23", "its error (m)", "x Exact", "energy res.", "cache hits"]
    print(f"## freight presets, laden, 20 m/s, 40 harmonics 0.5-20 Hz 3 mm rms, {T:g} s "
          f"(Exact: median of {rep})")
    table(rows, head)
    worst = max(v["exact_s"] for v in out.values())
    print(f"target: Exact >= 1000x real time: worst {T / worst:.0f}x  "
          f"{'PASS' if T / worst >= 1000 else 'FAIL'}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2, default=float))


if __name__ == "__main__":
    main()
