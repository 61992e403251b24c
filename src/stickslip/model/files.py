"""Model files: a `System` written as TOML and read back exactly (``docs/model-files.md``).

Every quantity is SI (kg, kg m^2, m, N/m, N s/m, N, m/s, s); the file's ``[units]`` table
says so and is checked. A file::

    format = "stickslip-system/1"
    input_delays = [0.0, 2.56]            # s, one per track input

    [units]
    mass = "kg"
    length = "m"
    force = "N"
    time = "s"

    [[body]]
    name = "bogie"
    mass = 2615.0                         # kg
    pitch_inertia = 1476.0                # kg m^2 (omit: no pitch)

    [[element]]
    type = "spring"                       # spring | damper | friction | loaded_friction
    name = "primary"
    p = { body = "bogie", x = 1.28 }      # a point on a body, x m ahead of its centre
    q = { input = 0 }                     # or a track input
    k = 1.2e6                             # N/m

Friction elements: ``fs_max``, ``f_kinetic`` (N), optionally ``v_stribeck`` (m/s), ``delta``,
``viscous`` (N s/m); load-dependent ones (``loaded_friction``): ``mu_static``,
``mu_kinetic``, ``n0`` (N) and ``load = [{ element = "...", coef = ..., of = "force" }]``.
Floats are written with every digit (``repr``), so that a round trip gives the same matrices
and the same results bit for bit. A learned slip law is not written (it lives in its own
file, `stickslip.learned.LearnedLaw.to_file`).

Errors name the file, the key (``element[3].k``) and the fix.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from ..errors import ModelError
from .components import (
    Body, BodyPoint, Damper, FrictionElement, Load, LoadedFriction, Spring, TrackPoint,
)
from .system import System

FORMAT = "stickslip-system/1"
UNITS = {"mass": "kg", "length": "m", "force": "N", "time": "s"}
#: element type -> (class, required keys, optional keys with their defaults)
TYPES = {
    "spring": (Spring, ("k",), {}),
    "damper": (Damper, ("c",), {}),
    "friction": (FrictionElement, ("fs_max",), {"f_kinetic": None, "v_stribeck": None,
                                                 "delta": 2.0, "viscous": 0.0}),
    "loaded_friction": (LoadedFriction, ("mu_static",),
                        {"mu_kinetic": None, "n0": 0.0, "v_stribeck": None, "delta": 2.0,
                         "viscous": 0.0}),
}
_TYPE_OF = {cls: name for name, (cls, _, _) in TYPES.items()}


class _Where:
    """Error messages that name the file and the key."""

    def __init__(self, path):
        self.path = str(path)

    def error(self, key: str, what: str) -> ModelError:
        return ModelError(f"{self.path}: `{key}` {what}")


def system_to_dict(system: System) -> dict:
    """The TOML document of ``system`` (a plain dict)."""
    out = {"format": FORMAT, "input_delays": [float(d) for d in system.input_delays],
           "units": dict(UNITS), "body": [], "element": []}
    for b in system.bodies:
        d = {"name": b.name, "mass": float(b.mass)}
        if b.pitch_inertia is not None:
            d["pitch_inertia"] = float(b.pitch_inertia)
        if b.coordinate is not None:
            d["coordinate"] = b.coordinate
        out["body"].append(d)
    for e in system.elements:
        kind = _TYPE_OF[type(e)]
        if getattr(e, "slip_law", None) is not None:
            raise ModelError(f"element {e.name!r} has a learned slip law, which a model file "
                             "does not hold: write the law with LearnedLaw.to_file and attach "
                             "it after reading.")
        _, req, opt = TYPES[kind]
        d = {"type": kind, "name": e.name, "p": _point(e.p), "q": _point(e.q)}
        for k in req:
            d[k] = float(getattr(e, k))
        for k, default in opt.items():
            v = getattr(e, k)
            if v is not None and v != default:
                d[k] = float(v)
        if kind == "loaded_friction":
            d["load"] = [{"element": t.element, "coef": float(t.coef), "of": t.of}
                         for t in e.load]
        out["element"].append(d)
    return out


def _point(p) -> dict:
    if isinstance(p, TrackPoint):
        return {"input": int(p.input)}
    return {"body": p.body, "x": float(p.x)}


def write_system(system: System, path) -> None:
    """Write ``system`` as a TOML model file (atomically)."""
    import tomli_w

    from ..io import atomic_write

    text = ("# stickslip model file: SI units (kg, kg m^2, m, N/m, N s/m, N, m/s, s)\n"
            + tomli_w.dumps(system_to_dict(system)))
    with atomic_write(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def read_system(path) -> System:
    """Read a TOML model file (module docstring); errors name the file and the key."""
    p = Path(path)
    w = _Where(p)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelError(f"cannot read the model file {str(p)!r}: {exc.strerror}.") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{p}: not valid TOML ({exc}).") from None
    return system_from_dict(doc, w)


def system_from_dict(doc: dict, where=None) -> System:
    """A `System` from a model file's document (``where``: for the messages)."""
    w = where or _Where("<model>")
    if doc.get("format", FORMAT) != FORMAT:
        raise w.error("format", f"is {doc.get('format')!r}: this stickslip reads {FORMAT!r}.")
    units = doc.get("units", UNITS)
    if not isinstance(units, dict):
        raise w.error("units", "must be a table (mass, length, force, time).")
    for k, v in units.items():
        if k not in UNITS:
            raise w.error(f"units.{k}", f"is not a unit this file format has ({', '.join(UNITS)}).")
        if v != UNITS[k]:
            raise w.error(f"units.{k}", f"is {v!r}: model files are SI, {k} in {UNITS[k]!r} "
                                        "(convert the values).")
    known = {"format", "units", "input_delays", "body", "element"}
    for k in doc:
        if k not in known:
            raise w.error(k, f"is not a key of a model file (keys: {', '.join(sorted(known))}).")
    bodies = []
    for i, b in enumerate(_tables(doc, "body", w)):
        key = f"body[{i}]"
        _only(b, {"name", "mass", "pitch_inertia", "coordinate"}, key, w)
        bodies.append(_build(Body, key, w, name=_need(b, "name", key, w),
                             mass=_need(b, "mass", key, w),
                             pitch_inertia=b.get("pitch_inertia"),
                             coordinate=b.get("coordinate")))
    names = {b.name for b in bodies}
    elements = []
    for i, e in enumerate(_tables(doc, "element", w)):
        key = f"element[{i}]"
        kind = _need(e, "type", key, w)
        if kind not in TYPES:
            raise w.error(f"{key}.type", f"is {kind!r}: choose from {', '.join(TYPES)}.")
        cls, req, opt = TYPES[kind]
        allowed = {"type", "name", "p", "q", *req, *opt} | ({"load"} if kind ==
                                                           "loaded_friction" else set())
        _only(e, allowed, key, w)
        kw = {k: _need(e, k, key, w) for k in ("name", *req)}
        kw.update({k: e[k] for k in opt if k in e})
        kw["p"] = _read_point(e.get("p"), f"{key}.p", names, w)
        kw["q"] = _read_point(e.get("q"), f"{key}.q", names, w)
        if kind == "loaded_friction":
            terms = e.get("load", [])
            if not isinstance(terms, list):
                raise w.error(f"{key}.load", "must be a list of {element, coef, of} tables.")
            kw["load"] = tuple(_build(Load, f"{key}.load[{k}]", w, **t) if isinstance(t, dict)
                               else _bad(w, f"{key}.load[{k}]")
                               for k, t in enumerate(terms))
        elements.append(_build(cls, key, w, **kw))
    delays = doc.get("input_delays")
    return _build(System, "element", w, bodies=tuple(bodies), elements=tuple(elements),
                  input_delays=None if delays is None else tuple(delays))


def _bad(w, key):
    raise w.error(key, "must be a table {element = \"...\", coef = ..., of = \"force\"}.")


def _tables(doc, name, w) -> list:
    t = doc.get(name, [])
    if not isinstance(t, list) or not all(isinstance(x, dict) for x in t):
        raise w.error(name, f"must be an array of tables ([[{name}]]).")
    if not t:
        raise w.error(name, f"is missing: a model needs at least one [[{name}]].")
    return t


def _need(table, k, key, w):
    if k not in table:
        raise w.error(f"{key}.{k}", "is missing.")
    return table[k]


def _only(table, allowed, key, w) -> None:
    for k in table:
        if k not in allowed:
            raise w.error(f"{key}.{k}", f"is not a key here (keys: {', '.join(sorted(allowed))}).")


def _read_point(p, key, names, w):
    if not isinstance(p, dict):
        raise w.error(key, "must be a table: { body = \"NAME\", x = 0.0 } or { input = 0 }.")
    if "input" in p:
        _only(p, {"input"}, key, w)
        return _build(TrackPoint, key, w, input=p["input"])
    _only(p, {"body", "x"}, key, w)
    body = _need(p, "body", key, w)
    if body not in names:
        raise w.error(f"{key}.body", f"is {body!r}, not a body of the file "
                                     f"({', '.join(sorted(names))}): a dangling point.")
    return _build(BodyPoint, key, w, body=body, x=p.get("x", 0.0))


def _build(cls, key, w, **kw):
    """``cls(**kw)``, its `ModelError` prefixed with the file and the key."""
    try:
        return cls(**kw)
    except ModelError as exc:
        raise w.error(key, f"({cls.__name__}): {exc}") from None
    except TypeError as exc:
        raise w.error(key, f"({cls.__name__}): {exc}") from None


__all__ = ["read_system", "system_from_dict", "system_to_dict", "write_system"]
