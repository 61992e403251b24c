"""Report: a learned slip law (the seed's §5.4) beside the law that generated its data.

    .venv/bin/python benchmarks/bench_learned.py [--hidden 16] [--noise 0.01] [--repeat 9]

A Stribeck damper (breakaway 5000 N, Coulomb level 3500 N, vs = 10 mm/s, viscous 2000 N s/m)
on a test rig: 20 s of strokes of growing amplitude (10 -> 30 mm at 1 Hz), sampled at 1 kHz,
with Gaussian noise of ``--noise`` times the breakaway force on the force. A `LearnedLaw` is
fitted to the first 75 % of the samples (`fit_learned`); the rest is held out. Then the seed's
2-DOF structure with those dampers in both stages, at the seed case (A = 20 mm, omega = 5
rad/s, 10 s), under Karnopp(1e-6) RK23 at the seed's tolerances and under Exact (the seed's
hybrid: the learned law while slipping, exact set-valued stick): the true Stribeck law against
the learned one -- the largest displacement difference, stick fractions, and the compiled solve
times (medians of ``--repeat``) with their ratio.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "benchmarks")]

from stickslip import Exact, Harmonic, Karnopp, simulate  # noqa: E402
from stickslip.friction_laws import Stribeck  # noqa: E402
from stickslip.learned import fit_learned  # noqa: E402
from stickslip.seed.laws import seed_dampers  # noqa: E402

from _timing import solve_time, table  # noqa: E402

TRUE = Stribeck(f_coulomb=3500.0, f_static=5000.0, v_stribeck=0.01, delta=2.0, viscous=2000.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hidden", type=int, default=16)
    ap.add_argument("--noise", type=float, default=0.01)
    ap.add_argument("--repeat", type=int, default=9)
    a = ap.parse_args()
    t = np.arange(0.0, 20.0, 1e-3)
    x = (0.01 + 0.02 * t / t[-1]) * np.sin(2 * np.pi * t)
    F = TRUE.response(t, x) + np.random.default_rng(1).normal(0.0, a.noise * 5000.0, t.size)
    tic = time.perf_counter()
    fit = fit_learned(t, x, F, hidden=a.hidden)
    t_fit = time.perf_counter() - tic
    print(f"## Learned slip law ({a.hidden} tanh units), fitted in {t_fit:.2f} s on "
          f"{fit.n_train} slip samples (noise {a.noise * 5000:g} N rms)")
    print(f"- fitted: rms {fit.train['rms_N']:.2f} N, R² {fit.train['r2']:.6f}")
    print(f"- held out ({fit.n_held_out} samples): rms {fit.held_out['rms_N']:.2f} N, "
          f"R² {fit.held_out['r2']:.6f}")
    v = np.linspace(1e-3, 0.2, 400)
    dv = np.abs(fit.law.slip_force(np.r_[-v, v]) - TRUE.slip_force(np.r_[-v, v]))
    print(f"- curve against the true law, 1-200 mm/s: max {dv.max():.2f} N "
          f"({dv.max() / 5000:.2%} of the breakaway force)\n")

    exc = Harmonic(0.02, 5.0)
    systems = (("Stribeck (true)", seed_dampers(f_kinetic=3500.0, v_stribeck=0.01,
                                                viscous=2000.0)),
               ("learned", seed_dampers(f_kinetic=3500.0, slip_law=fit.law)))
    for title, treat, kw in (
            ("Karnopp(1e-6) RK23, rtol 1e-8, atol 1e-6", Karnopp(1e-6),
             dict(t_span=10.0, rtol=1e-8, atol=1e-6)),
            ("Exact() (the hybrid: exact set-valued stick; slip modes by DOP853), rtol 1e-10",
             Exact(), dict(t_span=10.0, rtol=1e-10))):
        rows = []
        res = {}
        for name, sy in systems:
            wall, r = solve_time(lambda s=sy: simulate(s, exc, treat, **kw), a.repeat)
            res[name] = (wall, r)
        w0, r0 = res["Stribeck (true)"]
        for name, (wall, r) in res.items():
            q0 = np.column_stack([np.interp(r.t, r0.t, r0.q[:, i]) for i in range(2)])
            err = float(np.abs(r.q - q0).max())
            sf = ", ".join(f"{s:.1%}" for s in r.stick_fraction())
            n = f"{r.stats.n_steps}" + (f" ({r.stats.n_events} events)"
                                        if isinstance(treat, Exact) else "")
            rows.append((name, f"{wall * 1e3:.2f} ms", f"{wall / w0:.2f}", n, sf,
                         f"{err:.2e}", f"{err / np.abs(r0.q).max():.2%}"))
        print(f"## The seed case with these dampers, {title}")
        table(rows, ["solve (median)", "cost ratio", "steps", "stuck (primary, secondary)",
                     "max |Δq| (m)", "of max |q|"])
        print()


if __name__ == "__main__":
    main()
