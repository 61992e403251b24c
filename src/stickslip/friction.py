"""Friction treatments: how a simulation handles the friction elements' set-valued law.

The same `System` runs under each treatment (a choice made at `simulate`, not a property of the
model), so comparisons are fair.

* `Regularized(C)` -- the seed's continuous model (§3.2): ``Ff = FslipMax tanh(C vrel)``.
  Smooth but stiff (slope ``FslipMax C``); it never truly sticks.
* `Karnopp(eta)` -- the seed's discontinuous switch model (§2.4.1, §3.3): slip with
  ``Ff = FslipMax sign(vrel)`` for ``|vrel| >= eta``; inside the band the element sticks, with
  the stick forces that make the stuck elements' relative accelerations zero, saturated at
  ``FsMax`` -- the solution of the box problem of DESIGN.md §2 over all stuck elements.
* `Exact()` -- set-valued Coulomb friction, event-driven: ``vrel == 0`` exactly while stuck.

Where the seed's printed Eq. (8)-(10) differ from the consistent stick forces
-----------------------------------------------------------------------------
With ``m1 y1'' = -Fel1 - Ff1 + Fel2 + Ff2`` and ``m2 y2'' = -Fel2 - Ff2`` (DESIGN.md §1), the
printed equations compute each stuck stage's force from one body's balance with the track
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
with saturation decided jointly); `seed_printed_stick_forces` evaluates the printed ones for
comparison (``tests/test_friction.py`` shows they violate Newton where they differ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ModelError, check_positive

REGULARIZED = 0
KARNOPP = 1
EXACT = 2


@dataclass(frozen=True, slots=True)
class Regularized:
    """The seed's continuous (tanh-regularized) friction law, ``Ff = FslipMax tanh(C vrel)``.

    Parameters
    ----------
    C : float
        Steepness in s/m (> 0); the seed uses 9000 s/m (Table 1).
    stick_level : float
        An element counts as (apparently) stuck -- ``mode`` 0 in results -- while
        ``|Ff| < stick_level * FslipMax``, the seed's way of reading stick phases off a
        regularized solution (its Fig. 4). Default 0.99, i.e. ``|vrel| < atanh(0.99)/C``.
    """

    C: float = 9000.0
    stick_level: float = 0.99

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "C",
            check_positive("C", self.C, "the steepness of the tanh friction law in s/m"),
        )
        s = float(self.stick_level)
        if not 0.0 < s < 1.0:
            raise ModelError(
                f"`stick_level` ({self.stick_level!r}) must be in (0, 1): it is the fraction of "
                "FslipMax below which a regularized element counts as stuck."
            )

    name = "tanh"

    @property
    def code(self) -> int:
        return REGULARIZED

    @property
    def kernel_param(self) -> float:
        return self.C

    @property
    def stick_band(self) -> float:
        """Half-width (m/s) of the velocity band read as stick: ``atanh(stick_level) / C``."""
        return float(np.arctanh(self.stick_level) / self.C)


@dataclass(frozen=True, slots=True)
class Karnopp:
    """The seed's switch model with a stick band ``|vrel| < eta`` (m/s).

    Parameters
    ----------
    eta : float
        Half-width of the stick band in m/s (> 0); the seed uses 1e-4 ... 1e-6 (Table 1).
    """

    eta: float = 1e-6

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "eta",
            check_positive("eta", self.eta, "the half-width of the stick band in m/s"),
        )

    name = "karnopp"

    @property
    def code(self) -> int:
        return KARNOPP

    @property
    def kernel_param(self) -> float:
        return self.eta

    @property
    def stick_band(self) -> float:
        return self.eta


@dataclass(frozen=True, slots=True)
class Exact:
    """Set-valued Coulomb friction, integrated event to event.

    Parameters
    ----------
    propagation : {"auto", "expm", "numerical"}
        ``"expm"``: exact matrix-exponential propagation between events (harmonic inputs);
        ``"numerical"``: a compiled adaptive high-order integrator with root finding on its dense
        output (any input); ``"auto"`` (default) picks ``"expm"`` whenever the input allows.
    """

    propagation: str = "auto"

    def __post_init__(self) -> None:
        if self.propagation not in ("auto", "expm", "numerical"):
            raise ModelError(
                f"`propagation` ({self.propagation!r}) must be 'auto', 'expm' or 'numerical'."
            )

    name = "exact"

    @property
    def code(self) -> int:
        return EXACT

    @property
    def kernel_param(self) -> float:
        return 0.0

    @property
    def stick_band(self) -> float:
        return 0.0


Treatment = Regularized | Karnopp | Exact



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
