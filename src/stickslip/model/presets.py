"""Ready-made structures: the seed paper's 2-DOF suspension (Table 1) and its primary stage alone."""

from __future__ import annotations

from typing import Annotated

from .._quantity import Quantity
from .components import Body, BodyPoint, Damper, FrictionElement, Spring, TrackPoint
from .system import System

#: Table 1 of the seed paper (Oprea et al., Appl. Sci. 2025, 15, 11769), SI units.
SEED_TABLE1 = {
    "m1": 3000.0,  # bogie mass, kg
    "m2": 10000.0,  # half carbody mass, kg
    "k1": 2.5e6,  # primary suspension rigidity, 2.5 kN/mm
    "k2": 2.5e6,  # secondary suspension rigidity, 2.5 kN/mm
    "fs_max1": 5000.0,  # maximum static friction, primary, N
    "fs_max2": 5000.0,  # maximum static friction, secondary, N
}


def seed_2dof(
    *,
    m1: Annotated[float, Quantity("kg", "bogie mass")] = SEED_TABLE1["m1"],
    m2: Annotated[float, Quantity("kg", "half carbody mass")] = SEED_TABLE1["m2"],
    k1: Annotated[float, Quantity("N/m", "primary stiffness")] = SEED_TABLE1["k1"],
    k2: Annotated[float, Quantity("N/m", "secondary stiffness")] = SEED_TABLE1["k2"],
    fs_max1: Annotated[float, Quantity("N", "primary static friction limit")]
    = SEED_TABLE1["fs_max1"],
    fs_max2: Annotated[float, Quantity("N", "secondary static friction limit")]
    = SEED_TABLE1["fs_max2"],
    f_slip1: Annotated[float | None, Quantity("N", "primary kinetic friction force")] = None,
    f_slip2: Annotated[float | None, Quantity("N", "secondary kinetic friction force")] = None,
    c1: Annotated[float, Quantity("N s/m", "primary viscous damping")] = 0.0,
    c2: Annotated[float, Quantity("N s/m", "secondary viscous damping")] = 0.0,
) -> System:
    """The seed's bogie + half carbody on a track (its Figure 1, Eq. 3-4, Table 1).

    DOFs ``q = [y1, y2]`` (bogie, half carbody, up positive); input ``x`` (track).
    Primary stage (spring ``Fel1 = k1 (y1 - x)``, friction ``primary``) between bogie and track;
    secondary stage (``Fel2 = k2 (y2 - y1)``, friction ``secondary``) between carbody and bogie::

        m1 y1'' = -Fel1 - Ff1 + Fel2 + Ff2,     m2 y2'' = -Fel2 - Ff2

    ``f_slip1``/``f_slip2`` default to the static limits (the seed's FslipMax = FsMax);
    ``c1``/``c2`` add optional viscous dampers in parallel (0: none, as in the seed).

    Examples
    --------
    >>> sys = seed_2dof(m2=12000.0)
    >>> sys.M.diagonal().tolist()
    [3000.0, 12000.0]
    """
    bogie, carbody = BodyPoint("bogie"), BodyPoint("carbody")
    track = TrackPoint(0)
    elements = [
        Spring("k1", bogie, track, k1),
        Spring("k2", carbody, bogie, k2),
        FrictionElement("primary", bogie, track, fs_max1, f_slip1),
        FrictionElement("secondary", carbody, bogie, fs_max2, f_slip2),
    ]
    if c1:
        elements.append(Damper("c1", bogie, track, c1))
    if c2:
        elements.append(Damper("c2", carbody, bogie, c2))
    return System((Body("bogie", m1), Body("carbody", m2)), tuple(elements))


def base_excited_1dof(
    *,
    m: Annotated[float, Quantity("kg", "mass")] = SEED_TABLE1["m1"],
    k: Annotated[float, Quantity("N/m", "stiffness")] = SEED_TABLE1["k1"],
    fs_max: Annotated[float, Quantity("N", "static friction limit")] = SEED_TABLE1["fs_max1"],
    f_slip: Annotated[float | None, Quantity("N", "kinetic friction force")] = None,
) -> System:
    """One mass on a spring and a friction element to the track: the seed's primary stage alone.

    ``m y'' = -k (y - x) - Ff``, ``vrel = y' - x'``. In the relative coordinate ``y - x`` this is
    Den Hartog's forced Coulomb oscillator with force amplitude ``m A omega^2``.
    """
    body, track = BodyPoint("bogie"), TrackPoint(0)
    return System(
        (Body("bogie", m),),
        (Spring("k1", body, track, k), FrictionElement("primary", body, track, fs_max, f_slip)),
    )
