"""The seed's printed stick forces (its Eq. 7-10), for comparison with the consistent ones.

Where the seed's printed Eq. (8)-(10) differ from the consistent stick forces
-----------------------------------------------------------------------------
With ``m1 y1'' = -Fel1 - Ff1 + Fel2 + Ff2`` and ``m2 y2'' = -Fel2 - Ff2`` (``docs/design.md``),
the printed equations compute each stuck stage's force from one body's balance with the track
acceleration, ``Ff1 = sat(Fel2 - Fel1 - m1 x'')`` and ``Ff2 = sat(-Fel2 - m2 x'')``
(``sat`` clips to ``±FsMax``; the signs were lost in the paper's text and are restored here by
Newton). The consistent forces (zero relative acceleration of every stuck stage) are:

* both stuck (Eq. 10): both bodies move with the track, ``Ff2 = -Fel2 - m2 x''`` (as printed)
  and ``Ff1 = Fel2 + Ff2 - Fel1 - m1 x'' = -Fel1 - (m1 + m2) x''`` -- the printed ``Ff1`` omits
  the secondary's force ``Ff2`` acting on the bogie;
* primary stuck, secondary slipping (Eq. 8): ``Ff1 = Fel2 + Ff2 - Fel1 - m1 x''`` with the slip
  force ``Ff2 = ±FsMax2`` -- again omitted in print;
* secondary stuck, primary slipping (Eq. 9): bogie and carbody move *together*, not with the
  track: ``y'' = -(Fel1 + Ff1) / (m1 + m2)`` and ``Ff2 = -Fel2 - m2 y''``.

stickslip implements the consistent forces for any number of stuck elements (the box problem,
with saturation decided jointly, ``stickslip.integrate._box``); `seed_printed_stick_forces`
evaluates the printed ones (``tests/seed/test_equations.py`` shows they violate Newton where
they differ).
"""

from __future__ import annotations

import numpy as np


def seed_printed_stick_forces(system, q, v, x, xdot, xddot, eta):
    """Friction forces as printed in the seed's Eq. (7)-(10), for the 2-DOF preset only.

    ``q, v``: states ``[y1, y2]``, ``[y1', y2']``; ``x, xdot, xddot``: track input. Returns
    ``[Ff1, Ff2]`` in the mode the band ``|vrel| < eta`` selects: slip forces
    ``FsMax sign(vrel)``, stick forces from single-body balances with the track acceleration.
    For comparison with the consistent box-problem forces; stickslip never integrates with it.
    """
    m1, m2 = system.M[0, 0], system.M[1, 1]
    k1, k2 = system.springs.coef
    fs1, fs2 = system.fs_max
    vrel = np.array([v[0] - xdot, v[1] - v[0]])
    fel1 = k1 * (q[0] - x)
    fel2 = k2 * (q[1] - q[0])
    ff = system.f_kinetic * np.sign(vrel)
    if abs(vrel[0]) < eta:
        ff[0] = np.clip(fel2 - fel1 - m1 * xddot, -fs1, fs1)
    if abs(vrel[1]) < eta:
        ff[1] = np.clip(-fel2 - m2 * xddot, -fs2, fs2)
    return ff
