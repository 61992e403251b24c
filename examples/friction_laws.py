"""Friction laws: Coulomb, Stribeck and LuGre on one prescribed stroke.

A damper driven through x(t) = 10 mm sin(2 pi t) (prescribed relative motion): the force each
law gives, against the relative velocity (left) and the relative displacement (right, the
hysteresis loop). Coulomb jumps at v = 0; Stribeck falls from its breakaway force (900 N) to
its Coulomb level (600 N) with speed; LuGre's bristles make the jump a steep but continuous
pre-sliding branch (stiffness sigma0).
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from stickslip.friction_laws import Coulomb, LuGre, Stribeck  # noqa: E402

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
t = np.linspace(0.0, 2.0, 8001)
x = 0.01 * np.sin(2 * np.pi * t)
v = np.gradient(x, t)
laws = {
    "Coulomb (600 N)": Coulomb(f_kinetic=600.0),
    "Stribeck (900 -> 600 N, vs 20 mm/s)": Stribeck(f_coulomb=600.0, f_static=900.0,
                                                    v_stribeck=0.02),
    "LuGre (same curve, sigma0 1e6 N/m)": LuGre(sigma0=1e6, sigma1=2e3, sigma2=0.0,
                                                f_coulomb=600.0, f_static=900.0,
                                                v_stribeck=0.02),
}
fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
for name, law in laws.items():
    F = law.response(t, x)
    keep = t >= 1.0  # the second stroke: past LuGre's start-up
    ax[0].plot(v[keep], F[keep], lw=1, label=name)
    ax[1].plot(x[keep] * 1e3, F[keep], lw=1, label=name)
ax[0].set(xlabel="relative velocity (m/s)", ylabel="friction force (N)")
ax[1].set(xlabel="relative displacement (mm)", ylabel="friction force (N)")
ax[0].legend(fontsize=7)
fig.tight_layout()
fig.savefig(out / "friction_laws.png", dpi=100)
