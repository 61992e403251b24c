"""`Exact()` on the seed case and beyond it, one run, ratios printed.

    python benchmarks/bench_exact.py [--quick] [--only seed,harmonics,vehicle,chain,compile]
                                     [--no-siconos] [--json out.json]

Sections (wall times are medians of warm repeats, ``stats.wall_time_s``: the compiled solve,
output rows included; numba kernels are compiled/loaded before timing):

``seed``
    The seed's 2-DOF (Table 1), track ``0.02 sin(5 t)``, 10 s from rest, rows every 1 ms: a
    work-precision table of every way to solve it -- ``Exact()``; ``Exact("numerical")``;
    compiled Karnopp RK23/RK45; scipy ``solve_ivp`` Karnopp with a lean plain-Python RHS (what
    a competent user writes, ``benchmarks/peers.py``); scipy DOP853 with terminal events (the
    independent exact reference, ``tests/reference/event_2dof.py``); Siconos Moreau-Jean if
    Debian's ``python3-siconos`` is installed (``benchmarks/SICONOS.md``). Error: the largest
    ``|y - y_exact|`` (m) over each method's own output times.
``harmonics``
    The same 2-DOF on a sum of N = 1, 10, 40, 100 harmonics (0.5-5 Hz, 1/f amplitudes, 10 mm
    rms), 10 s: Exact against our Karnopp RK23 on the same case.
``vehicle``
    The Manchester benchmark vehicle (6 DOF: carbody and two bogies, bounce and pitch; four
    wheelsets on the track at 30 m/s) with a spring and a dry-friction element in each of its
    six suspension positions, on a 40-harmonic track (0.5-20 Hz, 3 mm rms), 5 s: Exact against
    Karnopp RK23, and the same profile sampled every 1 ms as a `SampledTrack` (exact for its
    spline; checked against the DOP853 propagation of the same spline).
``chain``
    N bodies in a column, each on a spring and a friction element to the one below, one
    harmonic, 5 s: cost per event against N.
``compile``
    The first ``simulate`` of a structure shape no run has seen, in a fresh process (numba's
    cache warm for the kernels), for every treatment.

``--quick``: fewer repeats, no Siconos at dt = 1e-5.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from builders import chain  # noqa: E402
from reference import event_2dof as ref_event  # noqa: E402

import peers  # noqa: E402

from stickslip import (  # noqa: E402
    Exact, Harmonic, Karnopp, SampledTrack, manchester_benchmark, seed_2dof,
    simulate,
)
from _timing import median_time, solve_time, table, track_harmonics  # noqa: E402

A, OMEGA, T_END = 0.02, 5.0, 10.0
EXC = Harmonic(A, OMEGA)
SECTIONS = ("seed", "harmonics", "vehicle", "chain", "compile")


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


def verdict(ok):
    return "PASS" if ok else "FAIL"


# ------------------------------------------------------------------------------------------
# seed
# ------------------------------------------------------------------------------------------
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


def section_seed(args, out):
    rep_fast = 21 if args.quick else 101
    rep_slow = 3 if args.quick else 5
    sysm = seed_2dof()
    notes: list[str] = []
    fine = simulate(sysm, EXC, Exact(dt_out=1e-4), t_span=T_END)
    interp = ExactInterpolant(fine)
    t_ref, (grid, Y, M, events) = median_time(
        lambda: ref_event.solve(ref_event.TwoDof(A, OMEGA), t_end=T_END), rep_slow)
    simulate(sysm, EXC, Exact(), t_span=T_END)
    solve_times, tot_times = [], []
    for _ in range(rep_fast):
        tic = time.perf_counter()
        ex = simulate(sysm, EXC, Exact(), t_span=T_END)
        tot_times.append(time.perf_counter() - tic)
        solve_times.append(ex.stats.wall_time_s)
    t_ex, t_ex_tot = statistics.median(solve_times), statistics.median(tot_times)
    t_norec, _ = solve_time(lambda: simulate(sysm, EXC, Exact(), t_span=T_END, record=False),
                            rep_fast)
    g = ~ex.is_event
    ex_vs_ref_q = float(np.abs(ex.q[g] - Y[:, :2]).max())
    same_events = len(events) == ex.events.size and all(
        (j, k) == (int(e["element"]), str(e["kind"])) for (_, j, k), e in zip(events, ex.events))
    ev_dt = max(abs(a[0] - b["t"]) for a, b in zip(events, ex.events)) if same_events else np.nan
    e_ex = err(interp, ex.t, ex.q)
    c = ex.settings["counters"]
    rows = [("Exact(): compiled solve", t_ex, e_ex, f"{ex.stats.n_events} events, "
             f"{c['cells']} cells, {ex.t.size} rows"),
            ("Exact(): compiled solve, record=False", t_norec, e_ex, "first and last rows"),
            ("Exact(): simulate() end to end", t_ex_tot, e_ex, "incl. forces, Result")]
    kw = dict(rtol=1e-10, atol=1e-12)
    t_n, r = solve_time(lambda: simulate(sysm, EXC, Exact("numerical"), t_span=T_END, **kw),
                        max(3, rep_fast // 5))
    rows.append(("Exact('numerical') DOP853 rtol 1e-10", t_n, err(interp, r.t, r.q),
                 f"{r.stats.n_steps} steps, {r.stats.nfev} f-evals"))
    for integ, rtol, atol in (("rk23", 1e-8, 1e-6), ("rk45", 1e-10, 1e-12)):
        t_k, r = solve_time(lambda: simulate(sysm, EXC, Karnopp(1e-6), t_span=T_END,
                                             integrator=integ, rtol=rtol, atol=atol),
                            max(3, rep_fast // 5))
        rows.append((f"stickslip Karnopp(1e-6) {integ.upper()} rtol {rtol:g}", t_k,
                     err(interp, r.t, r.q), f"{r.stats.n_steps} steps, {r.stats.nfev} f-evals"))
    t_sp, sol = median_time(lambda: peers.solve("karnopp", A=A, w=OMEGA, t_end=T_END),
                            rep_slow)
    rows.append(("scipy solve_ivp Karnopp(1e-6) RK23 rtol 1e-8 (lean Python RHS)", t_sp,
                 err(interp, sol.t, sol.y[:2].T), f"{sol.t.size - 1} steps, {sol.nfev} f-evals"))
    rows.append(("scipy solve_ivp DOP853 + events rtol 1e-12 (reference)", t_ref,
                 err(interp, grid, Y[:, :2]), f"{len(events)} events"))
    if args.no_siconos:
        notes.append("Siconos: skipped (--no-siconos)")
    else:
        rows += siconos_rows([1e-3, 1e-4] if args.quick else [1e-3, 1e-4, 1e-5], rep_slow,
                             interp, notes)
    print(f"## seed: A = {A} m, omega = {OMEGA} rad/s, {T_END:g} s from rest, dt_out 1 ms "
          f"(medians of {rep_fast} / {rep_slow} repeats)")
    print(f"Exact() vs the DOP853 event reference on the grid: max|dq| = {ex_vs_ref_q:.1e} m; "
          f"same event sequence: {same_events} ({len(events)} events, max |dt| = {ev_dt:.1e} s)")
    table([(n, f"{wt * 1e3:.3f} ms", f"{e:.1e}", f"{wt / t_ex:.0f}", x) for n, wt, e, x in rows],
          ["wall time", "max error (m)", "x Exact", "notes"])
    for n_ in notes:
        print(f"note: {n_}")
    print(f"target: compiled solve <= 150 us: {t_ex * 1e6:.0f} us  {verdict(t_ex <= 150e-6)}; "
          f"x scipy event reference: {t_ref / t_ex:.0f}")
    out["seed"] = {"rows": [dict(method=r[0], wall_time_s=r[1], max_error_m=r[2], notes=r[3])
                            for r in rows], "exact_vs_reference_q": ex_vs_ref_q,
                   "same_events": same_events, "counters": c}


# ------------------------------------------------------------------------------------------
# harmonics
# ------------------------------------------------------------------------------------------
def section_harmonics(args, out):
    rep = 5 if args.quick else 15
    sysm = seed_2dof()
    rows, res = [], {}
    for N in (1, 10, 40, 100):
        exc = track_harmonics(N, 0.01, 0.5, 5.0)
        t_e, ex = solve_time(lambda: simulate(sysm, exc, Exact(), t_span=T_END), rep)
        t_k, ka = solve_time(lambda: simulate(sysm, exc, Karnopp(1e-6), t_span=T_END, atol=1e-6),
                             max(3, rep // 3))
        g = ~ex.is_event
        e_k = float(np.abs(np.interp(ex.t[g], ka.t, ka.q[:, 0]) - ex.q[g, 0]).max())
        res[N] = (t_e, t_k)
        rows.append((f"N = {N}", f"{t_e * 1e3:.2f} ms", f"{ex.stats.n_events}",
                     f"{t_k * 1e3:.1f} ms", f"{e_k:.1e}", f"{t_k / t_e:.1f}"))
    print("## harmonics: seed 2-DOF, 10 s, track = N harmonics")
    table(rows, ["Exact solve", "events", "Karnopp RK23", "Karnopp error (m)", "Karnopp / Exact"])
    r100 = res[100][0] / res[10][0]
    k100 = res[100][1] / res[100][0]
    print(f"target: N = 100 within 3x of N = 10: {r100:.2f}x  {verdict(r100 <= 3)}; "
          f">= 10x Karnopp RK23 at N = 100: {k100:.1f}x  {verdict(k100 >= 10)}")
    out["harmonics"] = {str(N): dict(exact_s=v[0], karnopp_s=v[1]) for N, v in res.items()}


# ------------------------------------------------------------------------------------------
# vehicle
# ------------------------------------------------------------------------------------------
def section_vehicle(args, out):
    rep = 3 if args.quick else 7
    veh = manchester_benchmark(primary="friction", secondary="friction", speed=30.0)
    exc = track_harmonics(40, 0.003, 0.5, 20.0)
    T = 5.0
    t_e, ex = solve_time(lambda: simulate(veh, exc, Exact(), t_span=T), rep)
    t_k, ka = solve_time(lambda: simulate(veh, exc, Karnopp(1e-6), t_span=T, atol=1e-6), max(1, rep // 3))
    g = ~ex.is_event
    e_k = max(float(np.abs(np.interp(ex.t[g], ka.t, ka.q[:, i]) - ex.q[g, i]).max())
              for i in range(veh.n_dof))
    ts = np.arange(-max(veh.input_delays) - 0.01, T + 0.01, 1e-3)  # every wheelset on it
    st = SampledTrack(ts, exc.displacement(ts))
    t_s, sp = solve_time(lambda: simulate(veh, st, Exact(), t_span=T), rep)
    spn = simulate(veh, st, Exact(propagation="numerical"), t_span=T, rtol=1e-12, atol=1e-14)
    # both runs share the output grid: compare its rows (and the event sequences)
    e_s = float(np.abs(sp.q[~sp.is_event] - spn.q[~spn.is_event]).max())
    same_s = sp.events.size == spn.events.size and all(
        a[1] == b[1] and a[2] == b[2] for a, b in zip(sp.events, spn.events))
    c = ex.settings["counters"]
    hit = c["mode_hits"] / max(1, c["mode_hits"] + c["mode_misses"])
    rows = [("Exact, 40 harmonics", f"{t_e * 1e3:.2f} ms", f"{ex.stats.n_events}",
             f"{T / t_e:.0f}", "-"),
            ("Karnopp(1e-6) RK23", f"{t_k * 1e3:.1f} ms", f"{ka.stats.n_steps} steps",
             f"{T / t_k:.0f}", f"{e_k:.1e} vs Exact"),
            ("Exact, SampledTrack 1 ms", f"{t_s * 1e3:.2f} ms", f"{sp.stats.n_events}",
             f"{T / t_s:.0f}", f"{e_s:.1e} vs its DOP853 rtol 1e-12 "
             f"({'same' if same_s else 'different'} events)")]
    print(f"## vehicle: Manchester benchmark, friction in all 6 suspension positions, 30 m/s, "
          f"{T:g} s")
    table(rows, ["solve", "events", "x real time", "max error (m)"])
    print(f"Exact: {c['cells']} cells, {c['mode_builds']} modes built, mode-cache hit rate "
          f"{hit:.0%}, {c['propagators']} cached propagators, max projection "
          f"{c['max_projection']:.1e} m/s")
    print(f"target: <= 5 ms (1000x real time): {t_e * 1e3:.1f} ms  {verdict(t_e <= 5e-3)}; "
          f">= 20x Karnopp: {t_k / t_e:.0f}x  {verdict(t_k / t_e >= 20)}; SampledTrack <= 20 ms: "
          f"{t_s * 1e3:.1f} ms  {verdict(t_s <= 20e-3)}")
    out["vehicle"] = dict(exact_s=t_e, karnopp_s=t_k, karnopp_error_m=e_k, sampled_s=t_s,
                          sampled_error_m=e_s, sampled_same_events=same_s,
                          events=int(ex.stats.n_events), counters=c, hit_rate=hit)


# ------------------------------------------------------------------------------------------
# chain
# ------------------------------------------------------------------------------------------
def section_chain(args, out):
    rep = 3 if args.quick else 7
    rows, res = [], {}
    for N in (2, 4, 8, 16, 24):
        sysm = chain(N)
        exc = Harmonic(0.01, 30.0)
        t_e, ex = solve_time(lambda: simulate(sysm, exc, Exact(), t_span=5.0), rep)
        c = ex.settings["counters"]
        ne = max(1, ex.stats.n_events)
        hit = c["mode_hits"] / max(1, c["mode_hits"] + c["mode_misses"])
        res[N] = dict(exact_s=t_e, events=int(ex.stats.n_events), counters=c)
        rows.append((f"N = {N}", f"{t_e * 1e3:.2f} ms", f"{ex.stats.n_events}",
                     f"{t_e / ne * 1e6:.1f} us", f"{c['mode_builds']}", f"{hit:.0%}"))
    print("## chain: N bodies, a spring and a friction element each, 0.01 sin(30 t), 5 s")
    table(rows, ["Exact solve", "events", "per event", "modes built", "cache hits"])
    t24 = res[24]["exact_s"]
    print(f"target: N = 24 <= 60 ms: {t24 * 1e3:.1f} ms  {verdict(t24 <= 60e-3)}")
    out["chain"] = {str(k): v for k, v in res.items()}


# ------------------------------------------------------------------------------------------
# compile
# ------------------------------------------------------------------------------------------
FIRST = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, {tests!r})
    tic = time.perf_counter()
    from builders import random_structure
    import numpy as np
    from stickslip import Exact, Harmonic, Karnopp, Regularized, simulate
    t_import = time.perf_counter() - tic
    treatment = {treatment}
    sys_ = random_structure(np.random.default_rng({seed}), n_bodies={nb}, n_friction={nf})
    tic = time.perf_counter()
    simulate(sys_, Harmonic(0.01, 7.0), treatment, t_span=0.5)
    print(time.perf_counter() - tic, t_import)
""")


def section_compile(args, out):
    rows, res = [], {}
    for k, (name, tr) in enumerate((("Regularized", "Regularized(1e4)"),
                                    ("Karnopp", "Karnopp(1e-6)"), ("Exact", "Exact()"),
                                    ("Exact numerical", "Exact(propagation='numerical')"))):
        # warm numba's cache for this treatment on some other shape first
        for seed, nb, nf in ((100 + k, 2, 3), (200 + k, 4, 7)):
            code = FIRST.format(tests=str(ROOT / "tests"), treatment=tr, seed=seed, nb=nb,
                                nf=nf)
            cp = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            if cp.returncode:
                raise RuntimeError(cp.stderr[-2000:])
        first, imp = (float(v) for v in cp.stdout.split())
        res[name] = first
        rows.append((name, f"{first:.2f} s", f"{imp:.2f} s"))
    print("## compile: first simulate of a never-seen shape (4 bodies, 7 friction elements) "
          "in a fresh process, numba cache warm")
    table(rows, ["first simulate", "import"])
    worst = max(res.values())
    print(f"target: <= 3 s for every treatment: worst {worst:.2f} s  {verdict(worst <= 3.0)}")
    out["compile"] = res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, no Siconos at 1e-5 s")
    ap.add_argument("--only", default=",".join(SECTIONS),
                    help=f"comma-separated sections ({', '.join(SECTIONS)})")
    ap.add_argument("--no-siconos", action="store_true", help="skip the Siconos peer")
    ap.add_argument("--json", help="also write the numbers as JSON here")
    args = ap.parse_args(argv)
    chosen = [s.strip() for s in args.only.split(",") if s.strip()]
    bad = [s for s in chosen if s not in SECTIONS]
    if bad:
        ap.error(f"--only: unknown section(s) {', '.join(bad)}; choose from "
                 f"{', '.join(SECTIONS)}")
    out: dict = {}
    for s in chosen:
        globals()[f"section_{s}"](args, out)
        print()
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
