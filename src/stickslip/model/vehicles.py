"""Full-vehicle structures (vertical plane): carbody and bogies bouncing and pitching, wheelsets
on the track at their own delays.

Geometry convention: the lever arm ``x`` of a point is measured forwards (in the running
direction) from its body's centre, so a point ahead of the centre rises with a positive pitch
angle. The leading wheelset is track input 0; input i trails it by ``s_i`` metres and sees the
track ``s_i / V`` seconds later (``System.input_delays``).
"""

from __future__ import annotations

import inspect
import math
from types import MappingProxyType
from typing import Annotated, Literal

from .._quantity import Quantity
from ..errors import ModelError, check_positive
from .components import (
    Body, BodyPoint, Damper, FrictionElement, Load, LoadedFriction, Spring, TrackPoint,
)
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

    Notes
    -----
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


#: A freight wagon on two three-piece bogies, vertical plane (representative; SI units). Sources:
#: [B1] L. Baruffaldi, MBSim wagon models (UNICAMP, 2013-2016), ``ridecontroltruck.cpp``
#: (AmstedMaxion SS Ride Control), https://github.com/leo-bart/doutorado-repo;
#: [B2] the same author's ``barbertruck.cpp``, https://github.com/leo-bart/mbsim-wagons;
#: [B4] the GDU gondola input of [B1] (Vale), ``input.in``. "ASSUMED" marks a choice of ours.
THREE_PIECE = {
    "carbody_laden": 116.2e3,  # kg, carbody with payload [B4]
    "carbody_empty": 14.0e3,  # kg, ASSUMED (about 23 t tare minus two trucks)
    "pitch_laden": 6.4e5,  # kg m^2 [B4]
    "truck_spacing": 5.41,  # m, between the truck centres [B4]
    "wheelbase": 1.829,  # m [B2, B4]
    "bolster_mass": 911.0,  # kg [B2]; rigid under the carbody's centre bowl (lumped into it)
    "side_frame_mass": 630.0,  # kg per side frame [B2]
    "side_frame_pitch": 280.0,  # kg m^2, ASSUMED (a 630 kg, 2.3 m long bar: m L^2 / 12)
    "adapter_k": 175e6,  # N/m per adapter pad (side frame on an axlebox) [B2]
    "nest_barber": 8.71e6,  # N/m per truck, load springs [B2/B3: 18 x 0.484 MN/m]
    "nest_ride_control": 9.50e6,  # N/m per truck [B1: 18 x 0.528 MN/m]
    "wedge_k_barber": 0.240e6,  # N/m per wedge spring (on the side frame) [B3]
    "wedge_preload_ride_control": 16.4e3,  # N per wedge spring (in the bolster pocket) [B1]
    "wedge_angle_barber": 36.3,  # deg [B2]
    "wedge_angle_ride_control": 37.5,  # deg [B1]
    "wedge_mu": 0.2,  # column friction coefficient [B1 default; 0.1-0.25 in B2-B4]
    "column_offset": 0.25,  # m, wedge column faces from the side-frame centre, ASSUMED
}


def three_piece_wagon(
    *,
    speed: Annotated[float, Quantity("m/s", "running speed")] = 20.0,
    load: Annotated[str, Quantity("", "laden or empty")] = "laden",
    damping: Annotated[str, Quantity("", "variable (Barber) or constant (Ride Control)")]
    = "variable",
    mu: Annotated[float, Quantity("", "wedge-column friction coefficient")] = 0.2,
    kinetic_ratio: Annotated[float, Quantity("", "kinetic / static friction")] = 1.0,
) -> System:
    """A freight wagon on two three-piece bogies with friction wedges (representative data:
    `THREE_PIECE`, with its sources).

    Bodies: the carbody (bounce ``y1``, pitch ``theta1``; each truck's bolster is rigid under its
    centre bowl, so its mass is lumped into the carbody at the truck centre) and four side frames
    (``front_left``, ``front_right``, ``rear_left``, ``rear_right``: bounce and pitch) on their
    wheelsets through adapter pads; the wheelsets follow the track (4 inputs, s/V apart).
    Per side frame: half the truck's spring nest between the bolster and the side-frame centre,
    and two friction wedges on the column faces at ``column_offset`` ahead of and behind the
    centre: 8 `LoadedFriction` elements. A wedge presses on its column with ``N = F_w cot(alpha)``
    (its spring force F_w, wedge angle alpha; friction on the wedge's slope neglected -- with it
    the factor is ``1 / (tan(alpha) -+ mu)``):

    * ``damping="variable"`` (Barber type): the wedge spring sits on the side frame and is
      compressed by the bolster's travel, ``F_w = k_w (delta_static - deflection)``: the normal
      force grows as the bolster moves down and the wedge lifts off when it rises by its static
      deflection. The wedge springs add ``4 k_w`` to each truck's vertical stiffness.
    * ``damping="constant"`` (Ride-Control type): the wedge spring is preloaded in the bolster
      pocket and moves with it, ``F_w`` = its preload, whatever the travel.

    Static deflection ``delta_static = W / k`` with W the truck's share of the carbody's weight
    (g = 9.81 m/s^2). Natural frequencies, wedges free (springs only) / locked:
    ``modes(locked="none" | "all")``: wedges free, laden carbody bounce 2.02 Hz (variable) /
    2.01 Hz (constant) and pitch 2.33 / 2.31 Hz, empty bounce 5.5 Hz; wedges locked, the wagon
    on its adapter pads at 17.2 / 19.7 Hz (docs: ``docs/vehicles.md``).
    """
    d = THREE_PIECE
    check_positive("speed", speed, "the running speed in m/s")
    if load not in ("laden", "empty"):
        raise ModelError(f"`load` ({load!r}) must be 'laden' or 'empty'.")
    if damping not in ("variable", "constant"):
        raise ModelError(f"`damping` ({damping!r}) must be 'variable' (Barber: wedge force "
                         "grows with the spring travel) or 'constant' (Ride Control).")
    check_positive("mu", mu, "the wedge-column friction coefficient")
    _check_ratio(kinetic_ratio)
    mc = d["carbody_laden"] if load == "laden" else d["carbody_empty"]
    pitch = d["pitch_laden"] * mc / d["carbody_laden"]  # ASSUMED: scaled with the mass (empty)
    L2, b, e = d["truck_spacing"] / 2.0, d["wheelbase"] / 2.0, d["column_offset"]
    mb = d["bolster_mass"]
    bodies = [Body("carbody", mc + 2 * mb, pitch + 2 * mb * L2 * L2)]
    variable = damping == "variable"
    nest = d["nest_barber"] if variable else d["nest_ride_control"]
    kw = d["wedge_k_barber"]
    alpha = math.radians(d["wedge_angle_barber" if variable else "wedge_angle_ride_control"])
    cot = 1.0 / math.tan(alpha)
    k_truck = nest + (4.0 * kw if variable else 0.0)
    delta = 0.5 * (mc + 2 * mb) * 9.81 / k_truck  # static deflection of a truck's springs
    elements: list = []
    s = (0.0, 2.0 * b, 2.0 * L2, 2.0 * L2 + 2.0 * b)  # wheelset positions from the leading one
    for t, (truck, arm) in enumerate((("front", L2), ("rear", -L2))):
        for side in ("left", "right"):
            sf = f"{truck}_{side}"
            bodies.append(Body(sf, d["side_frame_mass"], d["side_frame_pitch"]))
            for w, warm in enumerate((b, -b)):
                elements.append(Spring(f"adapter_{sf}{w + 1}", BodyPoint(sf, warm),
                                       TrackPoint(2 * t + w), d["adapter_k"]))
            bolster = BodyPoint("carbody", arm)
            elements.append(Spring(f"nest_{sf}", bolster, BodyPoint(sf), 0.5 * nest))
            for tag, x in (("a", e), ("b", -e)):
                if variable:
                    # the wedge spring: compressed by the bolster's travel (negative deflection)
                    spring = f"wedge_spring_{sf}{tag}"
                    elements.append(Spring(spring, bolster, BodyPoint(sf, x), kw))
                    wedge = LoadedFriction(f"wedge_{sf}{tag}", bolster, BodyPoint(sf, x), mu,
                                           mu * kinetic_ratio, kw * delta * cot,
                                           (Load(spring, -kw * cot, of="deflection"),))
                else:
                    wedge = LoadedFriction(f"wedge_{sf}{tag}", bolster, BodyPoint(sf, x), mu,
                                           mu * kinetic_ratio,
                                           d["wedge_preload_ride_control"] * cot)
                elements.append(wedge)
    return System(tuple(bodies), tuple(elements), input_delays=tuple(si / speed for si in s))


#: A wagon on two Y25 bogies, vertical plane (representative; SI units). Sources: [D24] Dusza,
#: Golofit-Stawinska, Zboinski, Applied Sciences 14 (2024) 4545, Table A1; [D23] M. Dusza,
#: "Freight car model with Y25 bogies stability analysis", Rail Vehicles 2023 (3-4),
#: doi:10.53502/RAIL-175725; [W1] de.wikipedia "Drehgestell Bauart Y 25"; [I15] Iwnicki,
#: Stichel, Orlova, Hecht, "Dynamics of railway freight vehicles", Vehicle System Dynamics 53
#: (2015). The Lenoir link's geometry and friction are not published with these: ASSUMED.
Y25 = {
    "wagon_laden": 90.0e3,  # kg, 4 axles x 22.5 t (Y25 L) [W1]
    "wagon_empty": 24.0e3,  # kg, ASSUMED (a typical tare)
    "frame_mass": 1600.0,  # kg [D24]
    "frame_pitch": 1000.0,  # kg m^2, ASSUMED (1600 kg over about 2.7 m)
    "wheelset_mass": 1400.0,  # kg [D24]
    "axlebox_mass": 100.0,  # kg each [D24]
    "wheelbase": 1.80,  # m [W1, I15]
    "pivot_spacing": 9.0,  # m, ASSUMED (a two-axle-bogie flat wagon)
    "carbody_pitch_per_kg": 9.0,  # m^2: pitch inertia / mass, ASSUMED (about L^2 / 12, L = 10 m)
    "k_outer": 1.017e6,  # N/m per axlebox, outer coil (empty) [D23]
    "k_laden": 2.28e6,  # N/m per axlebox, outer + inner coil (laden) [D23]
    "pivot_k": 1.0e8,  # N/m, centre pivot and carbody underframe, ASSUMED (frame on it: 40 Hz)
    "link_angle": 37.0,  # deg from the vertical, ASSUMED (35-40)
    "link_share": 0.25,  # share of the spring load through the link, ASSUMED
    "shoe_mu": 0.3,  # ASSUMED
}


def y25_wagon(
    *,
    speed: Annotated[float, Quantity("m/s", "running speed")] = 20.0,
    load: Annotated[str, Quantity("", "laden or empty")] = "laden",
    mu: Annotated[float, Quantity("", "Lenoir shoe friction coefficient")] = 0.3,
    kinetic_ratio: Annotated[float, Quantity("", "kinetic / static friction")] = 1.0,
) -> System:
    """A wagon on two Y25 bogies with Lenoir-link primary friction (representative data: `Y25`,
    with its sources; what is assumed is marked there).

    Bodies: the carbody (bounce ``y1``, pitch ``theta1``) on the two bogie frames (``bogie1``,
    ``bogie2``: bounce and pitch) through their centre pivots (stiff springs: the Y25 has no
    secondary suspension); each frame on two wheelsets (on the track, s/V apart) through the
    primary coil springs -- the outer coils only when empty, outer and inner when laden (the
    Y25's two-stage spring, taken at its working stage) -- and a Lenoir-link friction damper per
    wheelset (both axleboxes lumped: 4 `LoadedFriction` elements). The link carries a share
    ``phi`` of the spring load Q at an angle beta from the vertical and presses its shoe on the
    axlebox guide with ``N = phi Q tan(beta)``, so the friction follows the load: ``n0`` is that
    at the static load, and a `Load` on the spring's force (``-phi tan(beta)``: compression adds
    load) makes it follow it. Natural frequencies (``modes(locked="none" | "all")``): springs
    only, laden carbody bounce 2.26 Hz and pitch 3.32 Hz, empty 3.38 / 4.59 Hz; Lenoir dampers
    locked, the carbody on the pivots at 7.9 / 11.9 Hz laden (docs: ``docs/vehicles.md``).
    """
    d = Y25
    check_positive("speed", speed, "the running speed in m/s")
    if load not in ("laden", "empty"):
        raise ModelError(f"`load` ({load!r}) must be 'laden' or 'empty'.")
    check_positive("mu", mu, "the Lenoir shoe friction coefficient")
    _check_ratio(kinetic_ratio)
    wagon = d["wagon_laden"] if load == "laden" else d["wagon_empty"]
    unsprung = 4 * (d["wheelset_mass"] + 2 * d["axlebox_mass"])
    mc = wagon - unsprung - 2 * d["frame_mass"]
    k = 2.0 * (d["k_laden"] if load == "laden" else d["k_outer"])  # per wheelset (2 axleboxes)
    q_static = 0.25 * (wagon - unsprung) * 9.81  # spring load per wheelset, N
    factor = d["link_share"] * math.tan(math.radians(d["link_angle"]))
    L2, b = d["pivot_spacing"] / 2.0, d["wheelbase"] / 2.0
    bodies = [Body("carbody", mc, mc * d["carbody_pitch_per_kg"]),
              Body("bogie1", d["frame_mass"], d["frame_pitch"]),
              Body("bogie2", d["frame_mass"], d["frame_pitch"])]
    elements: list = []
    s = (0.0, 2.0 * b, 2.0 * L2, 2.0 * L2 + 2.0 * b)
    for i, (bogie, arm) in enumerate((("bogie1", L2), ("bogie2", -L2))):
        elements.append(Spring(f"pivot{i + 1}", BodyPoint("carbody", arm), BodyPoint(bogie),
                               d["pivot_k"]))
        for w, warm in enumerate((b, -b)):
            j = 2 * i + w
            spring = f"primary_spring{j + 1}"
            elements.append(Spring(spring, BodyPoint(bogie, warm), TrackPoint(j), k))
            elements.append(LoadedFriction(
                f"lenoir{j + 1}", BodyPoint(bogie, warm), TrackPoint(j), mu, mu * kinetic_ratio,
                factor * q_static, (Load(spring, -factor),)))
    return System(tuple(bodies), tuple(elements), input_delays=tuple(si / speed for si in s))


def _check_ratio(kinetic_ratio) -> None:
    check_positive("kinetic_ratio", kinetic_ratio, "the kinetic/static friction ratio")
    if kinetic_ratio > 1.0:
        raise ModelError(f"`kinetic_ratio` ({kinetic_ratio!r}) must be <= 1: the kinetic force "
                         "cannot exceed the static limit.")


#: the vehicle presets by name (``--vehicle NAME``)
VEHICLES = MappingProxyType({"manchester": manchester_benchmark,
                             "three-piece": three_piece_wagon, "y25": y25_wagon})
VEHICLE_NAMES = tuple(VEHICLES)


def vehicle_system(name: str, speed: float | None = None, params=None) -> System:
    """The preset ``name`` of `VEHICLES` at ``speed`` (m/s; None: the preset's default) with
    the keyword parameters ``params`` -- what ``--vehicle NAME --speed V --param K=V`` build.
    Unknown names and parameters are errors that list the known ones."""
    if name not in VEHICLES:
        raise ModelError(f"unknown vehicle {name!r}: the presets are {', '.join(VEHICLES)}.")
    factory = VEHICLES[name]
    sig = inspect.signature(factory)
    kwargs = dict(params or {})
    if speed is not None:
        kwargs["speed"] = speed
    for key, value in kwargs.items():
        if key not in sig.parameters:
            raise ModelError(f"vehicle {name!r} has no parameter {key!r}: its parameters are "
                             f"{', '.join(sig.parameters)}.")
        default = sig.parameters[key].default
        if isinstance(default, str) and not isinstance(value, str):
            kwargs[key] = str(value)
        elif isinstance(default, float) and isinstance(value, str):
            raise ModelError(f"`{key}` of vehicle {name!r} must be a number, got {value!r}.")
    return factory(**kwargs)
