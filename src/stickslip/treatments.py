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


Treatment = Regularized | Karnopp | Exact

#: name -> treatment class: the one registry (read by simulate, the sweep, the study, the CLI)
TREATMENTS = MappingProxyType({cls.name: cls for cls in (Regularized, Karnopp, Exact)})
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
