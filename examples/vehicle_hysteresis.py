"""A friction damper in service: the Manchester vehicle on an FRA class 4 track.

The Manchester benchmark vehicle (carbody and two bogies, bounce and pitch) with dry-friction
dampers in its secondary suspension, on one realization of the FRA class 4 vertical
irregularity at 30 m/s, 4 s from the static equilibrium on the track, under Exact. Left: the
hysteresis loop of the front secondary damper (force against its relative displacement): the
horizontal edges are slip at +-its 6 kN limit, the vertical lines stick (no relative motion while
the force moves within the limit). Right: the carbody floor's vertical acceleration at the
centre.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stickslip import BodyPoint, Exact, simulate  # noqa: E402
from stickslip.model.vehicles import vehicle_system  # noqa: E402
from stickslip.ride import damper, point_acceleration, uniform, weighted_rms  # noqa: E402
from stickslip.track import RandomProfile, at_speed, fra_psd, static_start  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
V = 30.0
system = vehicle_system("manchester", V, {"secondary": "friction"})
track = at_speed(RandomProfile(fra_psd(4), (2.0, 100.0), 100, seed=1), V)
q0, v0 = static_start(system, track)
res = simulate(system, track, Exact(dt_out=2e-3), t_span=4.0, q0=q0, v0=v0)

d = damper(res, system.friction_names[0])
t, a = uniform(res, point_acceleration(res, BodyPoint("carbody", 0.0)), dt=2e-3)
fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
ax[0].plot(d.deflection * 1e3, d.force / 1e3, lw=0.7)
ax[0].set(xlabel="relative displacement (mm)", ylabel="friction force (kN)",
          title=f"{d.name}: stuck {d.stick_fraction:.0%}, {d.stick_slip_cycles} cycles, "
                f"{d.dissipated_J:.0f} J")
ax[1].plot(t, a, lw=0.6)
ax[1].set(xlabel="t (s)", ylabel="acceleration (m/s²)",
          title=f"carbody centre: Wb rms {weighted_rms(a, t[1] - t[0], 'Wb'):.3f} m/s²")
for a_ in ax:
    a_.title.set_fontsize(9)
fig.tight_layout()
fig.savefig(out / "vehicle_hysteresis.png", dpi=100)
