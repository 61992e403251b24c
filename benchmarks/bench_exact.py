"""`Exact()` against every other way of solving the seed case, in one run: a work-precision table.

    python benchmarks/bench_exact.py [--quick] [--repeat N] [--no-siconos] [--json out.json]

Case: the seed's 2-DOF (Table 1), track ``x = 0.02 sin(5 t)``, 10 s from rest, output grid 1 ms.

Rows (wall time = median of warm repeats; numba kernels are compiled/loaded before timing):

* ``Exact()`` -- event-driven, exact matrix-exponential propagation. ``solve`` is
  ``stats.wall_time_s`` (the compiled event loop, producing every output row); ``simulate`` is
  the whole call (checks, forces and accelerations of every row, Result).
* ``Exact("numerical")`` -- the same mode logic on the compiled DOP853 (rtol 1e-10).
* compiled Karnopp (eta = 1e-6): RK23 at the seed's tolerances (RelTol 1e-8, AbsTol 1e-6, as
  MATLAB ode23), and RK45 at rtol 1e-10.
* scipy ``solve_ivp`` Karnopp RK23 with a lean plain-Python right-hand side -- what the seed
  did in MATLAB, now in Python, as a competent user would write it (``benchmarks/peers.py``).
* scipy DOP853 with terminal events, rtol 1e-12 -- the independent exact reference
  (``tests/reference/event_2dof.py``, hand-written mode logic).
* Siconos Moreau-Jean time stepping (MoreauJeanOSI + Relay) at a few step sizes, if Debian's
  ``python3-siconos`` is installed (``apt-get install python3-siconos``; it runs under
  ``/usr/bin/python3``, see ``benchmarks/SICONOS.md``); skipped with a note otherwise.

Error: the largest ``|y_i - y_i,exact|`` (m) over each method's own output times, the exact
solution evaluated there by cubic Hermite interpolation of an ``Exact()`` run on a 0.1 ms grid
(its interpolation error is < 1e-13 m: every stick/slip switch is a row). ``Exact()`` itself is
checked against the DOP853 event reference on the 1 ms grid.

``--quick``: fewer repeats and no Siconos at dt = 1e-5 (about 15 s instead of about 1 min).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from reference import event_2dof as ref_event  # noqa: E402

import peers  # noqa: E402

from stickslip import Exact, Harmonic, Karnopp, seed_2dof, simulate  # noqa: E402
from _timing import median_time  # noqa: E402  (benchmarks/ is on sys.path for a script)

A, OMEGA, T_END = 0.02, 5.0, 10.0
EXC = Harmonic(A, OMEGA)


class ExactInterpolant:
    """Cubic Hermite interpolation of an Exact result (rows t, q, v; a mode switch is a row
    pair at one instant, so no interval straddles a switch)."""

    def __init__(self, res):
        self.t, self.q, self.v = res.t, res.q, res.v

    def __call__(self, tq):
        t, q, v = self.t, self.q, self.v
        tq = np.clip(np.asarray(tq, float), t[0], t[-1])
        i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, t.size - 2)
        h = t[i + 1] - t[i]
        s = (tq - t[i]) / h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        return (h00[:, None] * q[i] + h10[:, None] * h[:, None] * v[i]
                + h01[:, None] * q[i + 1] + h11[:, None] * h[:, None] * v[i + 1])


def err(interp, t, y):
    return float(np.abs(interp(t) - np.asarray(y)).max())


def siconos_rows(dts, repeat, interp, note):
    py = "/usr/bin/python3"
    peer = ROOT / "benchmarks" / "siconos_peer.py"
    if not peer.exists() or not Path(py).exists():
        note.append("Siconos: skipped (benchmarks/siconos_peer.py or /usr/bin/python3 missing)")
        return []
    rows = []
    for dt in dts:
        cp = subprocess.run([py, str(peer), "--dt", repr(dt), "--amplitude", repr(A), "--omega",
                             repr(OMEGA), "--t-end", repr(T_END), "--out-grid", "1e-3",
                             "--repeat", str(repeat if dt >= 1e-4 else 1)],
                            capture_output=True, text=True, cwd=ROOT)
        if cp.returncode == 3:
            note.append("Siconos: skipped (not installed: apt-get install python3-siconos)")
            return rows
        try:
            out = json.loads(cp.stdout)
        except json.JSONDecodeError:
            note.append(f"Siconos dt={dt:g}: failed ({cp.stderr.strip()[-200:]})")
            continue
        if not out.get("ok"):
            note.append(f"Siconos dt={dt:g}: failed ({out.get('error')})")
            continue
        e = err(interp, out["t"], np.column_stack([out["y1"], out["y2"]]))
        rows.append((f"Siconos Moreau-Jean, h = {dt:g} s", out["wall_time_s"], e,
                     f"{out['n_steps']} steps"))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, no Siconos at 1e-5 s")
    ap.add_argument("--repeat", type=int, default=None, help="repeats of the fast methods")
    ap.add_argument("--no-siconos", action="store_true", help="skip the Siconos peer")
    ap.add_argument("--json", help="also write the table as JSON here")
    args = ap.parse_args(argv)
    rep_fast = args.repeat or (21 if args.quick else 101)
    rep_slow = 3 if args.quick else 5
    sysm = seed_2dof()
    notes: list[str] = []

    # ---- the converged solution and its own check against the independent reference
    fine = simulate(sysm, EXC, Exact(dt_out=1e-4), t_span=T_END)
    interp = ExactInterpolant(fine)
    t_ref, (grid, Y, M, events) = median_time(
        lambda: ref_event.solve(ref_event.TwoDof(A, OMEGA), t_end=T_END), rep_slow)

    # ---- Exact: solve-only and end-to-end
    simulate(sysm, EXC, Exact(), t_span=T_END)  # warm
    solve_times, tot_times = [], []
    for _ in range(rep_fast):
        tic = time.perf_counter()
        ex = simulate(sysm, EXC, Exact(), t_span=T_END)
        tot_times.append(time.perf_counter() - tic)
        solve_times.append(ex.stats.wall_time_s)
    t_ex, t_ex_tot = statistics.median(solve_times), statistics.median(tot_times)
    g = ~ex.is_event
    ex_vs_ref_q = float(np.abs(ex.q[g] - Y[:, :2]).max())
    ex_vs_ref_v = float(np.abs(ex.v[g] - Y[:, 2:]).max())
    same_events = len(events) == ex.events.size and all(
        (j, k) == (int(e["element"]), str(e["kind"])) for (_, j, k), e in zip(events, ex.events))
    ev_dt = max(abs(a[0] - b["t"]) for a, b in zip(events, ex.events)) if same_events else np.nan
    e_ex = err(interp, ex.t, ex.q)

    rows = [("Exact() expm: compiled solve", t_ex, e_ex, f"{ex.stats.n_events} events, "
             f"{ex.stats.n_steps} cells, {ex.t.size} rows"),
            ("Exact() expm: simulate() end to end", t_ex_tot, e_ex, "incl. forces, Result")]

    # ---- Exact with numerical propagation
    kw = dict(rtol=1e-10, atol=1e-12)
    simulate(sysm, EXC, Exact("numerical"), t_span=T_END, **kw)
    nts = []
    for _ in range(max(3, rep_fast // 5)):
        r = simulate(sysm, EXC, Exact("numerical"), t_span=T_END, **kw)
        nts.append(r.stats.wall_time_s)
    rows.append(("Exact('numerical') DOP853 rtol 1e-10", statistics.median(nts),
                 err(interp, r.t, r.q), f"{r.stats.n_steps} steps, {r.stats.nfev} f-evals"))

    # ---- compiled Karnopp
    for integ, rtol, atol in (("rk23", 1e-8, 1e-6), ("rk45", 1e-10, 1e-12)):
        simulate(sysm, EXC, Karnopp(1e-6), t_span=T_END, integrator=integ, rtol=rtol, atol=atol)
        kts = []
        for _ in range(max(3, rep_fast // 5)):
            r = simulate(sysm, EXC, Karnopp(1e-6), t_span=T_END, integrator=integ, rtol=rtol,
                         atol=atol)
            kts.append(r.stats.wall_time_s)
        rows.append((f"stickslip Karnopp(1e-6) {integ.upper()} rtol {rtol:g}",
                     statistics.median(kts), err(interp, r.t, r.q),
                     f"{r.stats.n_steps} steps, {r.stats.nfev} f-evals"))

    # ---- scipy peers
    t_sp, sol = median_time(lambda: peers.solve("karnopp", A=A, w=OMEGA, t_end=T_END),
                            rep_slow)
    rows.append(("scipy solve_ivp Karnopp(1e-6) RK23 rtol 1e-8 (lean Python RHS)", t_sp,
                 err(interp, sol.t, sol.y[:2].T), f"{sol.t.size - 1} steps, {sol.nfev} f-evals"))
    rows.append(("scipy solve_ivp DOP853 + events rtol 1e-12 (reference)", t_ref,
                 err(interp, grid, Y[:, :2]), f"{len(events)} events"))

    # ---- Siconos
    if args.no_siconos:
        notes.append("Siconos: skipped (--no-siconos)")
    else:
        dts = [1e-3, 1e-4] if args.quick else [1e-3, 1e-4, 1e-5]
        rows += siconos_rows(dts, rep_slow, interp, notes)

    # ---- report
    print(f"Seed case: A = {A} m, omega = {OMEGA} rad/s, {T_END:g} s from rest, dt_out 1 ms "
          f"(repeats: {rep_fast} fast, {rep_slow} slow; medians, warm)")
    print(f"Exact() vs the DOP853 event reference on the grid: max|dq| = {ex_vs_ref_q:.1e} m, "
          f"max|dv| = {ex_vs_ref_v:.1e} m/s; same event sequence: {same_events} "
          f"({len(events)} events, max |dt| = {ev_dt:.1e} s)")
    w = max(len(r[0]) for r in rows)
    print()
    print(f"| {'method':<{w}} | wall time   | max error (m) | x Exact solve | notes")
    print(f"|{'-' * (w + 2)}|-------------|---------------|---------------|------")
    for name, wt, e, extra in rows:
        print(f"| {name:<{w}} | {wt * 1e3:8.3f} ms | {e:13.1e} | {wt / t_ex:13.0f} | {extra}")
    for n_ in notes:
        print(f"note: {n_}")
    speedup = t_ref / t_ex
    print()
    print("targets:")
    print(f"  Exact() <= 1 ms warm          : {t_ex * 1e3:.3f} ms  "
          f"{'PASS' if t_ex <= 1e-3 else 'FAIL'}")
    print(f"  error <= 1e-9 m               : {max(e_ex, ex_vs_ref_q):.1e} m  "
          f"{'PASS' if max(e_ex, ex_vs_ref_q) <= 1e-9 else 'FAIL'}")
    print(f"  >= 300x the scipy event ref.  : {speedup:.0f}x  "
          f"{'PASS' if speedup >= 300 else 'FAIL'}")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"rows": [dict(method=r[0], wall_time_s=r[1], max_error_m=r[2], notes=r[3])
                      for r in rows], "exact_vs_reference_q": ex_vs_ref_q,
             "exact_vs_reference_v": ex_vs_ref_v, "same_events": same_events,
             "speedup_vs_event_reference": speedup, "notes": notes}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
