"""The seed's case: true stick-slip under Exact, beside Karnopp.

The seed's 2-DOF bogie and half carbody (Table 1) on its sinusoidal track, A = 20 mm and
omega = 5 rad/s, 4 s from rest. Top: the bogie's and carbody's displacements; bottom: the
friction forces of both stages, Exact (solid) and Karnopp(1e-6) (dashed). The shaded spans are
Exact's stick phases of the secondary stage: there its relative velocity is exactly zero and
its force lies anywhere within +-5000 N.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stickslip import Exact, Harmonic, Karnopp, seed_2dof, simulate  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
system, track = seed_2dof(), Harmonic(0.02, 5.0)
exact = simulate(system, track, Exact(), t_span=4.0)
karnopp = simulate(system, track, Karnopp(1e-6), t_span=4.0)

fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
for i, name in enumerate(("bogie y1", "carbody y2")):
    ax[0].plot(exact.t, exact.q[:, i] * 1e3, label=name)
ax[0].plot(exact.t, exact.u[:, 0] * 1e3, "k:", lw=0.8, label="track")
ax[0].set(ylabel="displacement (mm)")
ax[0].legend(fontsize=8, ncol=3)
for j, name in enumerate(system.friction_names):
    line, = ax[1].plot(exact.t, exact.Ff[:, j] / 1e3, label=f"{name}, Exact")
    ax[1].plot(karnopp.t, karnopp.Ff[:, j] / 1e3, "--", color=line.get_color(), lw=0.8,
               label=f"{name}, Karnopp")
stuck = exact.mode[:, 1] == 0
ax[1].fill_between(exact.t, -5.5, 5.5, where=stuck, color="0.85", step="post", lw=0)
ax[1].set(xlabel="t (s)", ylabel="friction force (kN)", ylim=(-5.5, 5.5))
ax[1].legend(fontsize=8, ncol=2)
fig.suptitle(f"Exact: {exact.stats.n_events} events in {exact.stats.wall_time_s * 1e3:.1f} ms; "
             f"Karnopp: {karnopp.stats.n_steps} steps", fontsize=10)
fig.tight_layout()
fig.savefig(out / "seed_stick_slip.png", dpi=100)
