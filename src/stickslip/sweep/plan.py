"""Planning a sweep: named axes routed to their consumers, one canonical key per point.

Every axis (and every fixed value) is a parameter of exactly one kind of consumer:

* a treatment parameter (the registry's: ``C``, ``stick_level``, ``eta``, ``dt_out``, ...),
* a solver setting (`SOLVER_SETTINGS`: ``t_end``, ``rtol``, ``atol``, ``integrator``,
  ``max_steps``),
* a keyword of the system factory and/or of the excitation factory (a name both accept, such
  as a running speed, goes to both).

A prefix (``system.``, ``excitation.``, ``treatment.``, ``solver.``) routes a name explicitly.
A point is identified by *every* setting that affects it (canonical JSON), so points that do not
depend on a swept parameter (``eta`` for tanh) are computed once and one journal can serve
overlapping sweeps.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._quantity import keywords, quantity_of, required_keywords
from ..errors import ModelError, check_count, check_positive
from ..integrate.tableau import TABLEAUS
from ..treatments import (
    all_parameter_names, make_treatment, parameters, treatment_class, treatment_values,
)

#: settings of every point, with their units and meanings
SOLVER_SETTINGS: dict[str, tuple[str, str]] = {
    "t_end": ("s", "end time"),
    "rtol": ("1", "relative tolerance"),
    "atol": ("1 (m, m/s)", "absolute tolerance"),
    "integrator": ("", "Runge-Kutta pair"),
    "max_steps": ("1", "step limit"),
}
PREFIXES = ("system", "excitation", "treatment", "solver")
RESERVED = ("treatment", "element", "dof")


@dataclass(frozen=True)
class Axis:
    """One swept dimension: its name, values, consumers, unit and meaning."""

    name: str
    values: np.ndarray
    route: tuple[str, ...]
    unit: str
    long_name: str


@dataclass(frozen=True)
class Plan:
    """Every point of a sweep: its configuration and canonical key, in computation order."""

    treatments: tuple[str, ...]
    axes: tuple[Axis, ...]
    system: Callable
    excitation: Callable
    fixed: dict             # name -> value (routed like the axes)
    routes: dict            # name -> consumers, for every fixed or swept name
    configs: dict           # key -> config (every setting of the point)
    order: tuple            # unique keys in computation order
    grid_keys: np.ndarray   # object array of keys, shape of the grid
    record: bool
    repeat: int
    min_time_s: float

    @property
    def shape(self) -> tuple[int, ...]:
        return self.grid_keys.shape

    @property
    def dims(self) -> tuple[str, ...]:
        return ("treatment",) + tuple(a.name for a in self.axes)


def omega_grid(omega_min: float, omega_max: float, n: int, grid: str = "log") -> np.ndarray:
    """``n`` angular frequencies (rad/s) from ``omega_min`` to ``omega_max``, both included.

    ``grid="log"`` (the seed's 500 log-spaced frequencies in 1-100 rad/s) or ``"linear"``.

    Examples
    --------
    >>> omega_grid(1.0, 100.0, 3).tolist()
    [1.0, 10.0, 100.0]
    """
    lo = check_positive("omega_min", omega_min, "the lowest angular frequency in rad/s")
    hi = check_positive("omega_max", omega_max, "the highest angular frequency in rad/s")
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ModelError(f"`n_omega` ({n!r}) must be a positive integer.")
    if hi < lo or (n > 1 and hi == lo):
        raise ModelError(
            f"`omega_max` ({hi!r}) must be > `omega_min` ({lo!r}) for a grid of {n} points."
        )
    if grid == "log":
        return np.geomspace(lo, hi, int(n))
    if grid == "linear":
        return np.linspace(lo, hi, int(n))
    raise ModelError(f"`grid` ({grid!r}) must be 'log' or 'linear'.")


def make_plan(*, axes, treatments, system, excitation, fixed, record, repeat,
              min_time_s) -> Plan:
    """Check every input, route every name and enumerate the points (no computation)."""
    treatments = _treatments(treatments)
    for label, f in (("system", system), ("excitation", excitation)):
        if not callable(f):
            raise ModelError(f"`{label}` ({f!r}) must be a callable (a factory) returning a "
                             f"{'System' if label == 'system' else 'excitation'}.")
    if not isinstance(axes, Mapping) or not axes:
        raise ModelError(f"`axes` ({axes!r}) must be a non-empty mapping of parameter name to "
                         "values, e.g. {'amplitude': [0.02], 'omega': omega_grid(1, 100, 50)}.")
    fixed = dict(fixed or {})
    consumers = {"system": set(keywords(system)), "excitation": set(keywords(excitation)),
                 "treatment": set(all_parameter_names()), "solver": set(SOLVER_SETTINGS)}
    routes: dict[str, tuple[str, ...]] = {}
    clean_fixed: dict[str, Any] = {}
    for name, value in fixed.items():
        key, route = _route(name, consumers, "fixed")
        if key in routes:
            raise ModelError(f"`fixed` names {key!r} twice.")
        routes[key] = route
        clean_fixed[key] = _canonical(key, value)
    axis_list = []
    for name, values in axes.items():
        if name in RESERVED:
            raise ModelError(f"`axes` key {name!r} is a built-in dimension name; rename it.")
        key, route = _route(name, consumers, "axes")
        if key in routes:
            raise ModelError(f"{key!r} is both swept (`axes`) and fixed (`fixed`): choose one.")
        routes[key] = route
        arr = _axis_values(key, values)
        q = None
        for c, f in (("system", system), ("excitation", excitation)):
            if c in route:
                q = q or quantity_of(f, key)
        unit, long_name = _describe(key, route, q)
        axis_list.append(Axis(key, arr, route, unit, long_name))
    for label, f in (("system", system), ("excitation", excitation)):
        for req in required_keywords(f):
            if label not in routes.get(req, ()):
                raise ModelError(f"`{label}` ({_qualname(f)}) needs `{req}`: give its values "
                                 "in `axes` or its value in `fixed`.")
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ModelError(f"`repeat` ({repeat!r}) must be a positive integer.")
    min_time_s = check_positive("min_time_s", min_time_s, "the least total timed solve per "
                                "point in s", allow_zero=True)

    # Every point: its full configuration and canonical key; the treatments of one grid
    # point innermost, so that they run back to back (timed under the same conditions).
    shape = (len(treatments),) + tuple(a.values.size for a in axis_list)
    grid_keys = np.empty(shape, dtype=object)
    configs: dict[str, dict] = {}
    order: list[str] = []
    for rest in itertools.product(*(range(a.values.size) for a in axis_list)):
        values = dict(clean_fixed)
        values.update({a.name: _py(a.values[i]) for a, i in zip(axis_list, rest)})
        for it, tname in enumerate(treatments):
            cfg = _config(tname, values, routes, system, excitation, record, repeat,
                          min_time_s)
            key = point_key(cfg)
            grid_keys[(it,) + rest] = key
            if key not in configs:
                configs[key] = cfg
                order.append(key)
    _validate(configs)
    return Plan(treatments=treatments, axes=tuple(axis_list), system=system,
                excitation=excitation, fixed=clean_fixed, routes=routes, configs=configs,
                order=tuple(order), grid_keys=grid_keys, record=bool(record), repeat=repeat,
                min_time_s=min_time_s)


def _config(tname, values, routes, system, excitation, record, repeat, min_time_s) -> dict:
    pick = lambda consumer: {k: v for k, v in values.items()  # noqa: E731
                             if consumer in routes[k]}
    solver = {"t_end": None, "rtol": 1e-8, "atol": None, "integrator": "rk23",
              "max_steps": 10_000_000}
    solver.update(pick("solver"))
    tr = make_treatment(tname, pick("treatment"))
    return {
        "treatment": tname,
        "treatment_params": {k: _py(v) for k, v in treatment_values(tr).items()},
        "system": _qualname(system), "system_params": pick("system"),
        "excitation": _qualname(excitation), "excitation_params": pick("excitation"),
        "solver": solver,
        "record": bool(record), "repeat": repeat, "min_time_s": min_time_s,
    }


def _validate(configs) -> None:
    """Every distinct treatment and solver setting is checked before any computation."""
    seen = set()
    for c in configs.values():
        k = json.dumps([c["treatment"], c["treatment_params"], c["solver"]], sort_keys=True)
        if k in seen:
            continue
        seen.add(k)
        treatment_class(c["treatment"])(**c["treatment_params"])
        sv = c["solver"]
        if sv["t_end"] is None:
            raise ModelError("`t_end` is not set: give the end time of every run (s).")
        check_positive("t_end", sv["t_end"], "the end time in s")
        check_positive("rtol", sv["rtol"], "the relative tolerance")
        if sv["atol"] is not None:  # None: scaled to each run's motion (see `simulate`)
            check_positive("atol", sv["atol"], "the absolute tolerance")
        if sv["integrator"] not in TABLEAUS:
            raise ModelError(f"`integrator` ({sv['integrator']!r}) must be one of "
                             f"{sorted(TABLEAUS)}.")
        check_count("max_steps", sv["max_steps"])


def _route(name, consumers, where) -> tuple[str, tuple[str, ...]]:
    if not isinstance(name, str) or not name:
        raise ModelError(f"`{where}` keys must be parameter names, got {name!r}.")
    prefix, dot, rest = name.partition(".")
    if dot and prefix in PREFIXES:
        if rest not in consumers[prefix]:
            raise ModelError(f"`{where}` key {name!r}: {prefix} has no parameter {rest!r}.")
        return rest, (prefix,)
    if name in consumers["treatment"]:
        return name, ("treatment",)
    if name in consumers["solver"]:
        return name, ("solver",)
    route = tuple(c for c in ("system", "excitation") if name in consumers[c])
    if not route:
        raise ModelError(
            f"`{where}` key {name!r} is not a parameter: choose from the system's "
            f"{sorted(consumers['system'])}, the excitation's {sorted(consumers['excitation'])},"
            f" treatment parameters {sorted(consumers['treatment'])} or solver settings "
            f"{list(SOLVER_SETTINGS)}.")
    return name, route


def _describe(name, route, q) -> tuple[str, str]:
    if route == ("solver",):
        return SOLVER_SETTINGS[name]
    if route == ("treatment",):
        for cls in (treatment_class(t) for t in ("tanh", "karnopp", "exact")):
            for p in parameters(cls):
                if p.name == name:
                    return p.unit, p.doc
    if q is not None:
        return q.unit, q.doc or name
    return "", name


def _axis_values(name, values) -> np.ndarray:
    if name == "integrator" or (isinstance(values, Sequence) and values
                                and all(isinstance(v, str) for v in values)):
        arr = np.array([str(v) for v in np.atleast_1d(np.asarray(values, dtype=object))],
                       dtype=object)
    else:
        try:
            arr = np.atleast_1d(np.asarray(values, dtype=float))
        except (TypeError, ValueError):
            raise ModelError(f"`axes[{name!r}]` ({values!r}) must be numbers.") from None
        if arr.ndim != 1 or arr.size == 0:
            raise ModelError(f"`axes[{name!r}]` ({values!r}) must be a non-empty 1-D sequence.")
        if not np.all(np.isfinite(arr)):
            raise ModelError(f"`axes[{name!r}]` ({values!r}) must be finite.")
        if name == "max_steps":
            if np.any(arr != np.round(arr)) or np.any(arr < 1):
                raise ModelError(f"`axes['max_steps']` ({values!r}) must be integers >= 1.")
            arr = arr.astype(np.int64)
    if arr.size == 0:
        raise ModelError(f"`axes[{name!r}]` is empty.")
    if len(set(arr.tolist())) != arr.size:
        raise ModelError(f"`axes[{name!r}]` ({list(arr)!r}) has repeated values: a grid axis "
                         "must be unique.")
    return arr


def _canonical(name, v):
    """Canonical JSON-exact types (so that ``t_end=10`` and ``t_end=10.0`` are one point)."""
    if name == "max_steps":
        return check_count("max_steps", v)
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, int | np.integer | float | np.floating):
        return float(v)
    return _py(v)


def _treatments(treatments) -> tuple[str, ...]:
    if isinstance(treatments, str):
        treatments = [t.strip() for t in treatments.split(",") if t.strip()]
    names = tuple(treatment_class(t, "treatments").name for t in treatments)
    if not names or len(set(names)) != len(names):
        raise ModelError(f"`treatments` ({list(treatments)!r}) must be non-empty and unique.")
    return names


def _py(x):
    """A JSON-exact Python scalar (floats round-trip through ``repr``)."""
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.str_):
        return str(x)
    return x


def point_key(cfg: dict) -> str:
    return json.dumps(cfg, sort_keys=True, separators=(",", ":"))


def _qualname(f) -> str:
    base = getattr(f, "func", f)  # functools.partial
    name = f"{getattr(base, '__module__', '?')}:{getattr(base, '__qualname__', repr(base))}"
    kw = getattr(f, "keywords", None)
    if kw:
        name += "(" + ", ".join(f"{k}={v!r}" for k, v in sorted(kw.items())) + ")"
    return name
