"""The seed's structure with three friction laws in its dampers (the seed's §2.2-2.3 list what
real dry-friction dampers do besides Coulomb): Coulomb (the seed's, under Exact), Stribeck
(breakaway at the seed's 5000 N, a Coulomb level 30 % lower, under Karnopp) and LuGre (the same
Stribeck curve with bristles, `LuGreModel`).

`friction_law_study` runs them on one case and returns one row per law: stick fraction and peak
friction force per stage, largest carbody displacement, energy dissipated by friction, the
solver's counters and its compiled solve time (median); `fig_friction_laws` draws the relative
velocities and friction forces over the last two seconds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..excitation import Harmonic
from ..metrics import median_solve_time
from ..model.components import FrictionElement
from ..model.presets import seed_2dof
from ..model.system import System
from ..simulate import simulate
from ..treatments import Exact, Karnopp, LuGreModel
from .compare import SEED_CASE, SEED_TOLERANCES

#: the Stribeck variant: Coulomb level 0.7 of the breakaway force, Stribeck velocity 10 mm/s
KINETIC_RATIO = 0.7
V_STRIBECK = 0.01
#: LuGre bristles: 50 um of pre-sliding at 5000 N; their damping sigma1 acts on z' ~ v while
#: slipping too, so it is kept to a tenth of the breakaway force at 0.1 m/s (half of critical on
#: the bogie, 5.5e5 N s/m, gave 55 kN friction force peaks)
LUGRE_SIGMA0 = 1e8
LUGRE_SIGMA1 = 5e3


def seed_dampers(**fields) -> System:
    """The seed's 2-DOF structure (Table 1) with these fields of both friction elements
    changed (e.g. ``f_kinetic=3500.0, v_stribeck=0.01``)."""
    base = seed_2dof()
    els = tuple(replace(e, **fields) if isinstance(e, FrictionElement) else e
                for e in base.elements)
    return System(base.bodies, els, base.input_delays)


def stribeck_2dof(kinetic_ratio: float = KINETIC_RATIO, v_stribeck: float = V_STRIBECK):
    """The seed's 2-DOF structure with Stribeck dampers: the breakaway force is the seed's
    FsMax (5000 N), falling to ``kinetic_ratio`` of it over ``v_stribeck`` (m/s)."""
    fs = seed_2dof().fs_max[0]
    return seed_dampers(f_kinetic=kinetic_ratio * fs, v_stribeck=v_stribeck)


def _lugre() -> LuGreModel:
    return LuGreModel(sigma0=LUGRE_SIGMA0, sigma1=LUGRE_SIGMA1, v_stribeck=V_STRIBECK)


def friction_law_study(amplitude: float = SEED_CASE["amplitude"],
                       omega: float = SEED_CASE["omega"], t_end: float = SEED_CASE["t_end"],
                       *, min_time_s: float = 0.05):
    """Rows (one per law) and the three results, on the seed's case (module docstring)."""
    exc = Harmonic(amplitude, omega)
    stribeck = stribeck_2dof()
    cases = [("Coulomb", seed_2dof(), Exact()),
             ("Stribeck", stribeck, Karnopp(SEED_CASE["eta"])),
             ("LuGre", stribeck, _lugre())]
    rows, results = [], {}
    for name, system, tr in cases:
        kw = dict(t_span=t_end, raise_on_failure=False)
        if tr.solver == "rk":
            kw.update(SEED_TOLERANCES)
        res = simulate(system, exc, tr, **kw)
        wall, _ = median_solve_time(lambda s=system, t=tr, k=kw: simulate(
            s, exc, t, record=False, **k).stats.wall_time_s, 1, min_time_s=min_time_s)
        results[name] = res
        st = res.stick_fraction() if res.stats.success else np.full(2, np.nan)
        rows.append({
            "law": name, "treatment": tr.describe(), "status": res.stats.status,
            "stick_fraction": {n: float(v) for n, v in zip(system.friction_names, st)},
            "max_abs_Ff_N": {n: float(np.abs(res.Ff[:, j]).max())
                             for j, n in enumerate(system.friction_names)},
            "max_abs_y2_m": float(np.abs(res.q[:, 1]).max()),
            "dissipated_friction_J": float(res.energy_balance()["dissipated_friction"]),
            "n_steps": int(res.stats.n_steps), "nfev": int(res.stats.nfev),
            "n_events": int(res.stats.n_events), "wall_time_s": float(wall),
        })
    return rows, results


def fig_friction_laws(results, t_window=(8.0, 10.0)):
    """Relative velocity and friction force of both stages over ``t_window`` for each law."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True, constrained_layout=True)
    for name, res in results.items():
        w = (res.t >= t_window[0]) & (res.t <= t_window[1])
        for j in range(2):
            ax[0, j].plot(res.t[w], res.vrel[w, j], lw=1, label=name)
            ax[1, j].plot(res.t[w], res.Ff[w, j] / 1e3, lw=1, label=name)
    for j, stage in enumerate(("primary", "secondary")):
        ax[0, j].set_title(f"{stage} stage")
        ax[0, j].set_ylabel("relative velocity (m/s)")
        ax[1, j].set_ylabel("friction force (kN)")
        ax[1, j].set_xlabel("t (s)")
    for a in ax.ravel():
        a.grid(alpha=0.3)
    ax[0, 0].legend(loc="best")
    return fig


__all__ = ["fig_friction_laws", "friction_law_study", "seed_dampers", "stribeck_2dof"]
