"""Components of a linear mechanical structure with friction (``docs/design.md``, "Model").

A structure is made of rigid `Body` objects (vertical displacement, and a pitch angle when the body
has a pitch inertia) joined by two-point elements: `Spring`, `Damper`, `FrictionElement` and `LoadedFriction`
(friction whose normal force follows the load).
Each element joins a point P to a point Q; a point is either on a body (`BodyPoint`, at a lever
arm along the body) or on the track (`TrackPoint`, one of the prescribed input channels).

Sign conventions (SI units throughout: m, s, kg, N, rad):

* A point's vertical displacement is ``z = y + x_arm * theta`` on a body (upwards positive,
  ``theta`` positive when the point at positive ``x_arm`` rises) and ``z = u_i(t)`` on the track.
* An element's relative displacement is ``z_P - z_Q`` and its relative velocity ``vrel`` the time
  derivative of that.
* An element's force is positive when it resists positive relative motion: a spring carries
  ``k (z_P - z_Q)``, a damper ``c vrel``, a friction element a force in ``fs_max * Sign(vrel)``.
  It pushes body P down and body Q up.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ModelError, check_finite, check_positive


def _check_name(kind: str, name: object) -> str:
    if not isinstance(name, str) or not name.strip():
        raise ModelError(f"`name` ({name!r}) of a {kind} must be a non-empty string.")
    return name


@dataclass(frozen=True, slots=True)
class Body:
    """A rigid body moving vertically, optionally pitching.

    Parameters
    ----------
    name : str
        Unique name, e.g. ``"bogie"``.
    mass : float
        Mass in kg (> 0).
    pitch_inertia : float or None
        Pitch moment of inertia in kg m^2 (> 0); ``None`` (default) for a body without a pitch DOF.
    coordinate : str or None
        Name of the vertical displacement DOF (default ``y<k>`` with k its 1-based position).

    Examples
    --------
    >>> Body("bogie", mass=3000.0)
    Body(name='bogie', mass=3000.0, pitch_inertia=None, coordinate=None)
    """

    name: str
    mass: float
    pitch_inertia: float | None = None
    coordinate: str | None = None

    def __post_init__(self) -> None:
        _check_name("Body", self.name)
        if self.coordinate is not None and (not isinstance(self.coordinate, str)
                                            or not self.coordinate.strip()):
            raise ModelError(f"`coordinate` ({self.coordinate!r}) of body {self.name!r} must be "
                             "a non-empty name for its vertical DOF (or None for y<k>).")
        object.__setattr__(
            self, "mass", check_positive("mass", self.mass, f"the mass of body {self.name!r} in kg")
        )
        if self.pitch_inertia is not None:
            object.__setattr__(
                self,
                "pitch_inertia",
                check_positive(
                    "pitch_inertia",
                    self.pitch_inertia,
                    f"the pitch inertia of body {self.name!r} in kg m^2 (use None for no pitch DOF)",
                ),
            )


@dataclass(frozen=True, slots=True)
class BodyPoint:
    """A point on a body, at lever arm ``x`` (m) from its centre along the body."""

    body: str
    x: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", check_finite("x", self.x, "the lever arm of the point in m"))


@dataclass(frozen=True, slots=True)
class TrackPoint:
    """A point on the track: its displacement is the prescribed input channel ``input`` (0-based)."""

    input: int = 0

    def __post_init__(self) -> None:
        import numbers

        if (isinstance(self.input, bool) or not isinstance(self.input, numbers.Integral)
                or self.input < 0):
            raise ModelError(
                f"`input` ({self.input!r}) of a TrackPoint must be an integer >= 0: "
                "it is the index of the track input channel (wheelset)."
            )
        object.__setattr__(self, "input", int(self.input))


Point = BodyPoint | TrackPoint


def _check_points(kind: str, name: str, p: object, q: object) -> None:
    for label, pt in (("p", p), ("q", q)):
        if not isinstance(pt, BodyPoint | TrackPoint):
            raise ModelError(
                f"`{label}` ({pt!r}) of {kind} {name!r} must be a BodyPoint or a TrackPoint."
            )
    if isinstance(p, TrackPoint) and isinstance(q, TrackPoint):
        raise ModelError(f"{kind} {name!r} joins two track points: at least one end must be on a body.")


@dataclass(frozen=True, slots=True)
class Spring:
    """A linear spring of stiffness ``k`` (N/m) between points ``p`` and ``q``."""

    name: str
    p: Point
    q: Point
    k: float

    def __post_init__(self) -> None:
        _check_name("Spring", self.name)
        _check_points("Spring", self.name, self.p, self.q)
        object.__setattr__(
            self, "k", check_positive("k", self.k, f"the stiffness of spring {self.name!r} in N/m")
        )


@dataclass(frozen=True, slots=True)
class Damper:
    """A linear viscous damper of coefficient ``c`` (N s/m) between points ``p`` and ``q``."""

    name: str
    p: Point
    q: Point
    c: float

    def __post_init__(self) -> None:
        _check_name("Damper", self.name)
        _check_points("Damper", self.name, self.p, self.q)
        object.__setattr__(
            self, "c", check_positive("c", self.c, f"the damping of damper {self.name!r} in N s/m")
        )


@dataclass(frozen=True, slots=True)
class FrictionElement:
    """A dry-friction element between points ``p`` and ``q``.

    Parameters
    ----------
    fs_max : float
        Static friction limit in N (> 0): while stuck, ``|Ff| <= fs_max``.
    f_kinetic : float or None
        Kinetic (slip) force magnitude in N, ``0 < f_kinetic <= fs_max``; ``None`` (default) means
        equal to ``fs_max``, as in the seed paper (Table 1: FsMax = FslipMax = 5000 N).
    v_stribeck, delta, viscous : float
        A Stribeck slip law (``docs/friction.md``; default None: Coulomb): while slipping
        ``Ff = sign(v) (f_kinetic + (fs_max - f_kinetic) exp(-|v / v_stribeck|^delta))
        + viscous v`` -- the breakaway force ``fs_max`` at creeping speed falling to the
        Coulomb level ``f_kinetic`` over ``v_stribeck`` (m/s), plus viscous friction
        (N s/m, default 0). Under every treatment (`Exact` propagates such slip modes
        numerically).
    slip_law : LearnedLaw, optional
        A slip law learned from loops (`stickslip.learned`): ``Ff = law(v)`` while slipping,
        stuck within ``fs_max`` (instead of the Coulomb or Stribeck law).
    """

    name: str
    p: Point
    q: Point
    fs_max: float
    f_kinetic: float | None = None
    v_stribeck: float | None = None
    delta: float = 2.0
    viscous: float = 0.0
    slip_law: object = None

    def __post_init__(self) -> None:
        _check_name("FrictionElement", self.name)
        _check_points("FrictionElement", self.name, self.p, self.q)
        fs = check_positive(
            "fs_max", self.fs_max, f"the static friction limit of {self.name!r} in N"
        )
        object.__setattr__(self, "fs_max", fs)
        if self.f_kinetic is None:
            object.__setattr__(self, "f_kinetic", fs)
        else:
            fk = check_positive(
                "f_kinetic", self.f_kinetic, f"the kinetic friction force of {self.name!r} in N"
            )
            if fk > fs:
                raise ModelError(
                    f"`f_kinetic` ({fk!r}) of {self.name!r} must be <= `fs_max` ({fs!r}): "
                    "the kinetic force cannot exceed the static limit."
                )
            object.__setattr__(self, "f_kinetic", fk)
        _check_slip_law(self)


LOAD_QUANTITIES = ("force", "deflection")


@dataclass(frozen=True, slots=True)
class Load:
    """One term of a load-dependent normal force: ``coef`` times the force (N, ``of="force"``)
    or the deflection ``z_P - z_Q`` (m, ``of="deflection"``) of the element named ``element``
    (a `Spring`, a `Damper` -- force ``c vrel`` -- or, for a deflection, any element). Forces
    follow the library's sign: positive in extension (a spring's ``k (z_P - z_Q)``), so a
    spring that carries more load when compressed gives a *negative* coefficient."""

    element: str
    coef: float
    of: str = "force"

    def __post_init__(self) -> None:
        if not isinstance(self.element, str) or not self.element.strip():
            raise ModelError(f"`element` ({self.element!r}) of a Load must be an element's name.")
        object.__setattr__(self, "coef", check_finite(
            "coef", self.coef, f"the coefficient of the load term of {self.element!r}"))
        if self.of not in LOAD_QUANTITIES:
            raise ModelError(f"`of` ({self.of!r}) of the load term of {self.element!r} must be "
                             "'force' (N per N) or 'deflection' (N per m).")


@dataclass(frozen=True, slots=True)
class LoadedFriction:
    """A dry-friction element whose normal force follows the load (``docs/design.md``,
    "Load-dependent friction").

    The normal force is ``N = max(0, n0 + sum_k coef_k * (force or deflection of element k))``,
    linear in the state and the track; ``n0`` is its value at the static equilibrium (every
    displacement is measured from there). Stuck: ``|Ff| <= mu_static N``; slipping:
    ``Ff = mu_kinetic N sign(vrel)``; N = 0 is lift-off (no friction until N > 0 again).

    * A Lenoir link (Y25 bogie) presses its friction shoe with the link's horizontal thrust, a
      fixed share ``tan(beta)`` of the vertical load the link carries: ``n0`` = that share of
      the static load, one `Load` on the spring whose force is the link's load change.
    * A three-piece bogie's friction wedge presses on the column with the wedge-spring force
      times ``cot(alpha)``: constant (``n0`` only) in a Ride-Control design, growing with the
      spring travel in a Barber design (a `Load` on the bolster spring's deflection).

    Parameters
    ----------
    mu_static, mu_kinetic : float
        Friction coefficients (``0 < mu_kinetic <= mu_static``; ``None``: equal).
    n0 : float
        Normal force at the static equilibrium in N (>= 0).
    load : tuple of Load
        The terms that make it follow the load.
    v_stribeck, delta, viscous : float
        A Stribeck slip law, as for `FrictionElement`: the coefficient falls from
        ``mu_static`` to ``mu_kinetic`` over ``v_stribeck`` (m/s), ``Ff = sign(v) N (mu_k +
        (mu_s - mu_k) exp(-|v / v_stribeck|^delta)) + viscous v``.
    slip_law : LearnedLaw, optional
        A learned slip law per unit normal force: ``Ff = N law(v)`` while slipping.
    """

    name: str
    p: Point
    q: Point
    mu_static: float
    mu_kinetic: float | None = None
    n0: float = 0.0
    load: tuple[Load, ...] = ()
    v_stribeck: float | None = None
    delta: float = 2.0
    viscous: float = 0.0
    slip_law: object = None

    def __post_init__(self) -> None:
        _check_name("LoadedFriction", self.name)
        _check_points("LoadedFriction", self.name, self.p, self.q)
        mus = check_positive("mu_static", self.mu_static,
                             f"the static friction coefficient of {self.name!r}")
        object.__setattr__(self, "mu_static", mus)
        if self.mu_kinetic is None:
            object.__setattr__(self, "mu_kinetic", mus)
        else:
            muk = check_positive("mu_kinetic", self.mu_kinetic,
                                 f"the kinetic friction coefficient of {self.name!r}")
            if muk > mus:
                raise ModelError(f"`mu_kinetic` ({muk!r}) of {self.name!r} must be <= "
                                 f"`mu_static` ({mus!r}).")
            object.__setattr__(self, "mu_kinetic", muk)
        n0 = check_finite("n0", self.n0, f"the normal force of {self.name!r} at equilibrium in N")
        if n0 < 0.0:
            raise ModelError(f"`n0` ({n0!r}) of {self.name!r} must be >= 0: it is the normal "
                             "force at the static equilibrium in N.")
        object.__setattr__(self, "n0", n0)
        load = tuple(self.load) if isinstance(self.load, tuple | list) else None
        if load is None or not all(isinstance(t, Load) for t in load):
            raise ModelError(f"`load` of {self.name!r} must be a tuple of Load terms, got "
                             f"{self.load!r}.")
        object.__setattr__(self, "load", load)
        if n0 == 0.0 and not load:
            raise ModelError(f"{self.name!r} has no normal force: give `n0` > 0 or `load` terms.")
        _check_slip_law(self)


def _check_slip_law(e) -> None:
    """The slip law's parameters of friction element ``e`` (Stribeck, or learned), checked."""
    if e.slip_law is not None:
        from ..learned import LearnedLaw

        if not isinstance(e.slip_law, LearnedLaw):
            raise ModelError(f"`slip_law` of {e.name!r} must be a stickslip.learned.LearnedLaw "
                             f"(e.g. from fit_learned), got {type(e.slip_law).__name__}.")
        if e.v_stribeck is not None or e.viscous != 0.0:
            raise ModelError(f"{e.name!r}: a learned `slip_law` replaces the Stribeck law; "
                             "leave `v_stribeck` None and `viscous` 0.")
    if e.v_stribeck is not None:
        object.__setattr__(e, "v_stribeck", check_positive(
            "v_stribeck", e.v_stribeck, f"the Stribeck velocity of {e.name!r} in m/s"))
    object.__setattr__(e, "delta", check_positive(
        "delta", e.delta, f"the Stribeck exponent of {e.name!r}"))
    vis = check_finite("viscous", e.viscous,
                       f"the viscous friction coefficient of {e.name!r} in N s/m")
    if vis < 0.0:
        raise ModelError(f"`viscous` ({vis!r}) of {e.name!r} must be >= 0: it is the viscous "
                         "friction coefficient in N s/m.")
    object.__setattr__(e, "viscous", vis)


Friction = FrictionElement | LoadedFriction
Element = Spring | Damper | FrictionElement | LoadedFriction
