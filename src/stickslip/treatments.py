"""Friction treatments, and the one registry that says what a treatment is.

A treatment is how a simulation handles the friction elements' set-valued law; it is a choice
made at `simulate`, not a property of the model, so the same `System` runs under each and
comparisons are fair (see ``docs/design.md``, "Treatments").

* `Regularized(C)` (``"tanh"``) -- the seed's continuous model (its §3.2):
  ``Ff = FslipMax tanh(C vrel)``. Smooth but stiff (slope ``FslipMax C``); it never sticks.
* `Karnopp(eta)` (``"karnopp"``) -- the seed's switch model (§2.4.1, §3.3): slip with
  ``Ff = f_kinetic sign(vrel)`` for ``|vrel| >= eta``; inside the band the element sticks, with
  the stick forces that make the stuck elements' relative accelerations zero, decided jointly
  by the box problem (`stickslip.integrate._box`).
* `Exact()` (``"exact"``) -- set-valued Coulomb friction, event-driven: ``vrel == 0`` exactly
  while stuck, events located to rounding, exact propagation between events.
* `LuGreModel(sigma0, sigma1)` (``"lugre"``) and `DahlModel(sigma0, alpha)` (``"dahl"``) --
  dynamic friction models: one internal state per element joins the integrated state
  (``Result.friction_state``); no set-valued stick, pre-sliding instead.

`TREATMENTS` maps each name to its class; every class lists its parameters (name, default,
unit, meaning) in its dataclass fields' metadata, read by `parameters`, and its ``name``
(registry key), ``short`` (table header), ``label`` (legend) and ``solver`` (the driver family
that runs it: ``integrate/rk.py`` or ``integrate/exact.py``). The CLI, the sweep,
the study and the plots read this registry; an unknown name is an error.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from .errors import ModelError, check_count, check_finite, check_positive


def _param(default, unit: str, doc: str, **kw):
    return field(default=default, metadata={"unit": unit, "doc": doc, **kw})


@dataclass(frozen=True, slots=True)
class Parameter:
    """A treatment parameter as the registry describes it."""

    name: str
    default: Any
    unit: str
    doc: str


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

    Examples
    --------
    >>> round(Regularized(C=9000.0).stick_band * 1e6, 1)  # |vrel| read as stick, in um/s
    294.1
    """

    C: float = _param(9000.0, "s/m", "steepness of the tanh friction law")
    stick_level: float = _param(0.99, "1", "fraction of FslipMax below which an element "
                                "counts as stuck")

    name: ClassVar[str] = "tanh"
    short: ClassVar[str] = "tanh"
    label: ClassVar[str] = "regularized (tanh)"
    solver: ClassVar[str] = "rk"

    def __post_init__(self) -> None:
        object.__setattr__(self, "C", check_positive(
            "C", self.C, "the steepness of the tanh friction law in s/m"))
        s = check_finite("stick_level", self.stick_level, "the stick level")
        if not 0.0 < s < 1.0:
            raise ModelError(
                f"`stick_level` ({self.stick_level!r}) must be in (0, 1): it is the fraction of "
                "FslipMax below which a regularized element counts as stuck."
            )
        object.__setattr__(self, "stick_level", s)

    @property
    def stick_band(self) -> float:
        """Half-width (m/s) of the velocity band read as stick: ``atanh(stick_level) / C``."""
        return float(np.arctanh(self.stick_level) / self.C)

    def describe(self) -> str:
        return f"{self.label}, C = {self.C:g} s/m"


@dataclass(frozen=True, slots=True)
class Karnopp:
    """The seed's switch model with a stick band ``|vrel| < eta`` (m/s).

    Outside the band an element slips with its kinetic force. Inside it the stick forces solve
    the box problem, bounded by the static limits, for zero relative acceleration (the seed's
    rule) in the inner half ``|vrel| <= eta / 2``; in the outer half for the relative
    acceleration ``-rate (|vrel| - eta / 2) sign(vrel)``, which draws a velocity that entered at
    the band's edge back to the inner half (``rate``: half the structure's fastest rate, its
    highest natural frequency or input harmonic in rad/s; ``rk.KARNOPP_RELAX``). Held at the
    edge, as the seed's rule holds it, the rounding of every step crosses the discontinuity
    there: 10^7 steps for 0.7 s of a one-mass case were measured. Both converge to Exact in
    proportion to ``eta``.

    Parameters
    ----------
    eta : float
        Half-width of the stick band in m/s (> 0); the seed uses 1e-4 ... 1e-6 (Table 1).
    """

    eta: float = _param(1e-6, "m/s", "half-width of the Karnopp stick band")

    name: ClassVar[str] = "karnopp"
    short: ClassVar[str] = "Karnopp"
    label: ClassVar[str] = "switch (Karnopp)"
    solver: ClassVar[str] = "rk"

    def __post_init__(self) -> None:
        object.__setattr__(self, "eta", check_positive(
            "eta", self.eta, "the half-width of the stick band in m/s"))

    @property
    def stick_band(self) -> float:
        return self.eta

    def describe(self) -> str:
        return f"{self.label}, η = {self.eta:g} m/s"


PROPAGATIONS = ("auto", "expm", "numerical")


@dataclass(frozen=True, slots=True)
class Exact:
    """Set-valued Coulomb friction, integrated event to event.

    Parameters
    ----------
    propagation : {"auto", "expm", "numerical"}
        ``"expm"``: exact propagation between events (closed form); ``"numerical"``: a compiled
        adaptive high-order integrator (DOP853) with root finding on its dense output, the
        cross-check; ``"auto"`` (default) picks ``"expm"`` whenever the input allows.
    dt_out : float
        Output grid (s); every event adds two rows (before and after the switch).
    max_events : int
        Event limit: a run reaching it stops with status ``"max_events"``.
    max_chatter : int
        Zeno guard: this many consecutive mode selections, each within ``chatter_window``
        (times ``max(1, |t|)``) of the previous, stop the run with status ``"chattering"``.
    chatter_window : float
        See ``max_chatter`` (s).
    """

    propagation: str = _param("auto", "", "exact propagation (expm), DOP853 (numerical) or "
                              "auto", choices=PROPAGATIONS)
    dt_out: float = _param(1e-3, "s", "output interval of the exact treatment")
    max_events: int = _param(1_000_000, "1", "event limit")
    max_chatter: int = _param(16, "1", "mode selections in a row that count as Zeno")
    chatter_window: float = _param(1e-10, "s", "Zeno detection window")

    name: ClassVar[str] = "exact"
    short: ClassVar[str] = "Exact"
    label: ClassVar[str] = "exact (event-driven)"
    solver: ClassVar[str] = "exact"

    def __post_init__(self) -> None:
        if self.propagation not in PROPAGATIONS:
            raise ModelError(f"`propagation` ({self.propagation!r}) must be 'auto', 'expm' or "
                             "'numerical'.")
        object.__setattr__(self, "dt_out", check_positive(
            "dt_out", self.dt_out, "the output interval of the exact solver in s"))
        object.__setattr__(self, "max_events", check_count("max_events", self.max_events))
        object.__setattr__(self, "max_chatter", check_count("max_chatter", self.max_chatter))
        object.__setattr__(self, "chatter_window", check_positive(
            "chatter_window", self.chatter_window, "the Zeno detection window in s",
            allow_zero=True))

    @property
    def stick_band(self) -> float:
        return 0.0

    def describe(self) -> str:
        return self.label


@dataclass(frozen=True, slots=True)
class LuGreModel:
    """The LuGre dynamic friction model (Canudas de Wit et al. 1995) in every friction element:
    one bristle deflection ``z`` (m) per element joins the state,
    ``z' = v - sigma0 |v| z / g(v)``, ``Ff = sigma0 z + sigma1 z' + viscous v``, with the
    element's Stribeck curve ``g(v) = f_kinetic + (fs_max - f_kinetic) exp(-|v / vs|^delta)``
    (its ``v_stribeck``, else this treatment's). No set-valued stick: pre-sliding instead
    (``docs/friction.md``).

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness in N/m (> 0): the pre-sliding displacement is about
        ``fs_max / sigma0``.
    sigma1 : float
        Bristle damping in N s/m (>= 0).
    v_stribeck : float
        Stribeck velocity in m/s of the elements that give none.
    stick_velocity : float
        Rows with ``|vrel|`` below it count as stuck (``mode`` 0): a reading, as for tanh.
    """

    sigma0: float = _param(1e8, "N/m", "LuGre bristle stiffness")
    sigma1: float = _param(0.0, "N s/m", "LuGre bristle damping")
    v_stribeck: float = _param(1e-3, "m/s", "LuGre Stribeck velocity of elements without one")
    stick_velocity: float = _param(1e-5, "m/s", "relative speed below which a LuGre element "
                                   "counts as stuck")

    name: ClassVar[str] = "lugre"
    short: ClassVar[str] = "LuGre"
    label: ClassVar[str] = "dynamic (LuGre)"
    solver: ClassVar[str] = "rk"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma0", check_positive(
            "sigma0", self.sigma0, "the LuGre bristle stiffness in N/m"))
        object.__setattr__(self, "sigma1", check_positive(
            "sigma1", self.sigma1, "the LuGre bristle damping in N s/m", allow_zero=True))
        object.__setattr__(self, "v_stribeck", check_positive(
            "v_stribeck", self.v_stribeck, "the LuGre Stribeck velocity in m/s"))
        object.__setattr__(self, "stick_velocity", check_positive(
            "stick_velocity", self.stick_velocity, "the stick reading's speed in m/s"))

    @property
    def stick_band(self) -> float:
        return self.stick_velocity

    def stored_energy(self, state) -> np.ndarray:
        """Energy (J) held by the bristles (N, m): ``sigma0 z^2 / 2``."""
        return 0.5 * self.sigma0 * np.asarray(state) ** 2

    def describe(self) -> str:
        return f"{self.label}, σ0 = {self.sigma0:g} N/m, σ1 = {self.sigma1:g} N s/m"


@dataclass(frozen=True, slots=True)
class DahlModel:
    """Dahl's friction model (1968) in every friction element: its force ``F`` (N) joins the
    state, ``F' = sigma0 v (1 - F sign(v) / f_kinetic)^alpha``, plus the element's viscous
    term -- a force that rises with stiffness ``sigma0`` after each reversal towards
    ``+-f_kinetic`` (``docs/friction.md``).

    Parameters
    ----------
    sigma0 : float
        Stiffness at a reversal in N/m (> 0).
    alpha : float
        Shape exponent (> 0; 1 is the usual choice).
    stick_velocity : float
        Rows with ``|vrel|`` below it count as stuck (``mode`` 0).
    """

    sigma0: float = _param(1e8, "N/m", "Dahl stiffness at a reversal")
    alpha: float = _param(1.0, "1", "Dahl shape exponent")
    stick_velocity: float = _param(1e-5, "m/s", "relative speed below which a Dahl element "
                                   "counts as stuck")

    name: ClassVar[str] = "dahl"
    short: ClassVar[str] = "Dahl"
    label: ClassVar[str] = "dynamic (Dahl)"
    solver: ClassVar[str] = "rk"

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma0", check_positive(
            "sigma0", self.sigma0, "the Dahl stiffness in N/m"))
        object.__setattr__(self, "alpha", check_positive(
            "alpha", self.alpha, "the Dahl shape exponent"))
        object.__setattr__(self, "stick_velocity", check_positive(
            "stick_velocity", self.stick_velocity, "the stick reading's speed in m/s"))

    @property
    def stick_band(self) -> float:
        return self.stick_velocity

    def stored_energy(self, state) -> np.ndarray:
        """Energy (J) held elastically (N, m): ``F^2 / (2 sigma0)``."""
        return 0.5 * np.asarray(state) ** 2 / self.sigma0

    def describe(self) -> str:
        return f"{self.label}, σ0 = {self.sigma0:g} N/m, α = {self.alpha:g}"


Treatment = Regularized | Karnopp | Exact | LuGreModel | DahlModel

#: name -> treatment class: the one registry (read by simulate, the sweep, the study, the CLI)
TREATMENTS = MappingProxyType({cls.name: cls for cls in (Regularized, Karnopp, Exact,
                                                         LuGreModel, DahlModel)})
#: accepted aliases of registry names
ALIASES = MappingProxyType({"regularized": "tanh", "switch": "karnopp"})


def treatment_class(name: str, argument: str = "treatment"):
    """The class registered under ``name`` (or an alias); an unknown name is a `ModelError`
    naming ``argument``."""
    key = ALIASES.get(name, name) if isinstance(name, str) else name
    try:
        return TREATMENTS[key]
    except (KeyError, TypeError):
        raise ModelError(f"`{argument}` holds {name!r}, not a treatment: choose from "
                         f"{', '.join(TREATMENTS)}.") from None


def parameters(name_or_class) -> tuple[Parameter, ...]:
    """The parameters of a treatment (name or class): name, default, unit and meaning."""
    cls = treatment_class(name_or_class) if isinstance(name_or_class, str) else name_or_class
    return tuple(Parameter(f.name, f.default, f.metadata.get("unit", ""),
                           f.metadata.get("doc", ""))
                 for f in dataclasses.fields(cls))


def make_treatment(name: str, values=None):
    """``treatment_class(name)(**relevant)``: the entries of ``values`` (a mapping) that are
    parameters of that treatment; the others are ignored (they belong to other treatments)."""
    cls = treatment_class(name)
    values = values or {}
    return cls(**{p.name: values[p.name] for p in parameters(cls) if p.name in values})


def treatment_values(treatment) -> dict[str, Any]:
    """``{parameter: value}`` of a treatment instance (what its summary and a sweep record)."""
    return {p.name: getattr(treatment, p.name) for p in parameters(type(treatment))}


def is_treatment(obj) -> bool:
    return type(obj) in TREATMENTS.values()


def all_parameter_names() -> tuple[str, ...]:
    """Every parameter name of every registered treatment (for routing sweep axes)."""
    seen: dict[str, None] = {}
    for cls in TREATMENTS.values():
        for p in parameters(cls):
            seen.setdefault(p.name)
    return tuple(seen)
