"""Full-vehicle structures (vertical plane): carbody and bogies bouncing and pitching, wheelsets
on the track at their own delays.

Geometry convention: the lever arm ``x`` of a point is measured forwards (in the running
direction) from its body's centre, so a point ahead of the centre rises with a positive pitch
angle. The leading wheelset is track input 0; input i trails it by ``s_i`` metres and sees the
track ``s_i / V`` seconds later (``System.input_delays``).
"""

from __future__ import annotations

from typing import Annotated, Literal

from .._quantity import Quantity
from ..errors import ModelError, check_positive
from .components import Body, BodyPoint, Damper, FrictionElement, Spring, TrackPoint
from .system import System

#: The Manchester benchmark passenger vehicle (Iwnicki, "The Manchester Benchmarks for Rail
#: Vehicle Simulation", Vehicle System Dynamics 30 (1998) 295-313; vehicle 1), the data its
#: vertical model needs, SI units, per vehicle side where marked.
MANCHESTER = {
    "carbody_mass": 32000.0,  # kg
    "carbody_pitch": 1.97e6,  # kg m^2
    "bogie_mass": 2615.0,  # kg (bogie frame)
    "bogie_pitch": 1476.0,  # kg m^2
    "wheelset_mass": 1813.0,  # kg
    "bogie_semi_spacing": 9.5,  # m, carbody centre to bogie centre
    "semi_wheelbase": 1.28,  # m, bogie centre to wheelset
    "primary_k": 1.22e6,  # N/m per axlebox (1.20e6 is also quoted; we use 1.22e6)
    "primary_c": 4.0e3,  # N s/m per axlebox
    "secondary_k": 0.43e6,  # N/m per side
    "secondary_c": 20.0e3,  # N s/m per side
}

Stage = Literal["viscous", "friction", "both", "none"]
_STAGES = ("viscous", "friction", "both", "none")


def _stage(name: str, value: object) -> str:
    if value not in _STAGES:
        raise ModelError(f"`{name}` ({value!r}) must be one of {', '.join(map(repr, _STAGES))}: "
                         "viscous dampers, friction dampers, both in parallel, or springs only.")
    return value


def manchester_benchmark(
    *,
    speed: Annotated[float, Quantity("m/s", "running speed")] = 30.0,
    primary: Annotated[str, Quantity("", "primary dampers: viscous|friction|both|none")]
    = "viscous",
    secondary: Annotated[str, Quantity("", "secondary dampers: viscous|friction|both|none")]
    = "viscous",
    primary_friction: Annotated[float, Quantity("N", "friction limit per wheelset")] = 3000.0,
    secondary_friction: Annotated[float, Quantity("N", "friction limit per bogie")] = 6000.0,
    kinetic_ratio: Annotated[float, Quantity("", "kinetic / static friction")] = 1.0,
    wheelsets: Annotated[str, Quantity("", "track (6 DOF) or contact (10 DOF)")] = "track",
    contact_stiffness: Annotated[float, Quantity("N/m", "wheel-rail stiffness per wheelset")]
    = 2.8e9,
) -> System:
    """The Manchester benchmark passenger vehicle, vertical plane.

    Carbody (bounce ``y1`` and pitch ``theta1``) on two bogies (front ``bogie1``, rear
    ``bogie2``, each bounce and pitch) through a secondary suspension per bogie; each bogie on
    two wheelsets through a primary suspension per wheelset. Data: `MANCHESTER` (Iwnicki 1998,
    vehicle 1), both sides of the vehicle lumped (a stage's stiffness is twice the per-side
    value). The primary stiffness is the 1.22 MN/m per axlebox of the benchmark's data sheet
    (1.20 MN/m is quoted too).

    Parameters
    ----------
    speed : float
        Running speed V in m/s: wheelset i sees the track ``s_i / V`` after the leading one
        (``s = 0, 2.56, 19.0, 21.56`` m).
    primary, secondary : {"viscous", "friction", "both", "none"}
        The damping of each stage: the benchmark's viscous dampers, dry-friction dampers
        instead, both in parallel, or springs only.
    primary_friction, secondary_friction : float
        Static friction limit (N) of the friction damper of one wheelset's primary stage and of
        one bogie's secondary stage (both sides together). Representative values chosen for
        this library (the benchmark has viscous dampers only).
    kinetic_ratio : float
        Kinetic force over static limit, in (0, 1].
    wheelsets : {"track", "contact"}
        ``"track"``: the wheelsets follow the track (6 DOF, 4 inputs); ``"contact"``: each
        wheelset is a DOF (``w1..w4``) on a linearized wheel-rail contact spring (10 DOF).
    contact_stiffness : float
        The linearized Hertzian contact stiffness of one wheelset (both wheels), N/m, for
        ``wheelsets="contact"``. The default 2.8 GN/m (1.4 GN/m per wheel) is representative
        for a 0.46 m wheel under about 80 kN.

    Undamped natural frequencies with the friction elements free (springs only): carbody
    bounce 1.07 Hz and pitch 1.30 Hz, bogie bounce 7.47 Hz (in phase and in antiphase) and
    pitch 11.7 Hz; with ``wheelsets="contact"`` the wheelsets add 198 Hz.

    Examples
    --------
    >>> sys = manchester_benchmark(primary="friction", secondary="friction", speed=40.0)
    >>> sys.dof_names, sys.n_friction, sys.input_delays[2]
    (('y1', 'theta1', 'y2', 'theta2', 'y3', 'theta3'), 6, 0.475)
    """
    d = MANCHESTER
    check_positive("speed", speed, "the running speed in m/s")
    _stage("primary", primary)
    _stage("secondary", secondary)
    check_positive("primary_friction", primary_friction, "the primary friction limit in N")
    check_positive("secondary_friction", secondary_friction, "the secondary friction limit in N")
    check_positive("kinetic_ratio", kinetic_ratio, "the kinetic/static friction ratio")
    if kinetic_ratio > 1.0:
        raise ModelError(f"`kinetic_ratio` ({kinetic_ratio!r}) must be <= 1: the kinetic force "
                         "cannot exceed the static limit.")
    if wheelsets not in ("track", "contact"):
        raise ModelError(f"`wheelsets` ({wheelsets!r}) must be 'track' (6 DOF, wheelsets on "
                         "the track) or 'contact' (10 DOF, wheelsets on contact springs).")
    check_positive("contact_stiffness", contact_stiffness, "the wheel-rail stiffness in N/m")
    a, b = d["bogie_semi_spacing"], d["semi_wheelbase"]
    bodies = [Body("carbody", d["carbody_mass"], d["carbody_pitch"]),
              Body("bogie1", d["bogie_mass"], d["bogie_pitch"]),
              Body("bogie2", d["bogie_mass"], d["bogie_pitch"])]
    # wheelset positions from the leading one: 0, 2b, 2a, 2a + 2b
    s = (0.0, 2.0 * b, 2.0 * a, 2.0 * a + 2.0 * b)
    elements: list = []
    wheel_points = []
    for i in range(4):
        if wheelsets == "contact":
            name = f"wheelset{i + 1}"
            bodies.append(Body(name, d["wheelset_mass"], coordinate=f"w{i + 1}"))
            elements.append(Spring(f"contact{i + 1}", BodyPoint(name), TrackPoint(i),
                                   contact_stiffness))
            wheel_points.append(BodyPoint(name))
        else:
            wheel_points.append(TrackPoint(i))

    def stage(tag, i, p, q, k, c, f, kind):
        elements.append(Spring(f"k{tag}{i}", p, q, k))
        if kind in ("viscous", "both"):
            elements.append(Damper(f"c{tag}{i}", p, q, c))
        if kind in ("friction", "both"):
            elements.append(FrictionElement(f"{'primary' if tag == 'p' else 'secondary'}{i}",
                                            p, q, f, f * kinetic_ratio))

    for i in range(4):
        bogie = "bogie1" if i < 2 else "bogie2"
        arm = b if i % 2 == 0 else -b
        stage("p", i + 1, BodyPoint(bogie, arm), wheel_points[i], 2.0 * d["primary_k"],
              2.0 * d["primary_c"], primary_friction, primary)
    for i, (bogie, arm) in enumerate((("bogie1", a), ("bogie2", -a))):
        stage("s", i + 1, BodyPoint("carbody", arm), BodyPoint(bogie), 2.0 * d["secondary_k"],
              2.0 * d["secondary_c"], secondary_friction, secondary)
    return System(tuple(bodies), tuple(elements), input_delays=tuple(si / speed for si in s))
