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

Instead of ``input_delays`` (s) a file may give ``input_positions`` (m, each input's distance
behind the leading one, e.g. a vehicle's wheelsets): it is then read at a running speed V
(``System.from_file(path, speed=V)``, ``--speed``), its delays ``positions / V``
(``System.to_file(path, speed=V)`` writes such a file).

Errors name the file, the key (``element[3].k``) and the fix.
"""

from __future__ import annotations

from pathlib import Path

from .._toml import Where, read, sha256 as file_sha256
from ..errors import ModelError, check_positive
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


def system_to_dict(system: System, speed=None) -> dict:
    """The TOML document of ``system`` (a plain dict); with ``speed`` (m/s) its inputs as
    positions (m), ``delay * speed``, instead of delays."""
    out = {"format": FORMAT}
    if speed is None:
        out["input_delays"] = [float(d) for d in system.input_delays]
    else:
        v = _speed(speed)
        out["input_positions"] = [float(d) * v for d in system.input_delays]
    out.update({"units": dict(UNITS), "body": [], "element": []})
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


def _speed(speed) -> float:
    return check_positive("speed", speed, "the running speed in m/s (inputs at positions "
                          "in m are delayed by position / speed)")


def write_system(system: System, path, speed=None) -> None:
    """Write ``system`` as a TOML model file (atomically); with ``speed``, its inputs as
    positions in m (`system_to_dict`)."""
    import tomli_w

    from ..io import write_text

    text = ("# stickslip model file: SI units (kg, kg m^2, m, N/m, N s/m, N, m/s, s)\n"
            + tomli_w.dumps(system_to_dict(system, speed)))
    write_text(path, text)


def read_system(path, speed=None) -> System:
    """Read a TOML model file (module docstring; ``speed`` in m/s for a file with
    ``input_positions``); errors name the file and the key."""
    doc, w = read(path, "model file")
    return system_from_dict(doc, w, speed)


def system_from_dict(doc: dict, where=None, speed=None) -> System:
    """A `System` from a model file's document (``where``: for the messages; ``speed``: for
    ``input_positions``)."""
    w = where or Where("<model>")
    w.header(doc, FORMAT, UNITS, {"format", "units", "input_delays", "input_positions", "body",
                                  "element"}, "model file")
    bodies = []
    for i, b in enumerate(_tables(doc, "body", w)):
        key = f"body[{i}]"
        w.only(b, {"name", "mass", "pitch_inertia", "coordinate"}, key)
        bodies.append(w.build(key, Body, name=w.need(b, "name", key),
                              mass=w.need(b, "mass", key),
                              pitch_inertia=b.get("pitch_inertia"),
                              coordinate=b.get("coordinate")))
    names = {b.name for b in bodies}
    elements = []
    for i, e in enumerate(_tables(doc, "element", w)):
        key = f"element[{i}]"
        kind = w.need(e, "type", key)
        if kind not in TYPES:
            raise w.error(f"{key}.type", f"is {kind!r}: choose from {', '.join(TYPES)}.")
        cls, req, opt = TYPES[kind]
        allowed = {"type", "name", "p", "q", *req, *opt} | ({"load"} if kind ==
                                                           "loaded_friction" else set())
        w.only(e, allowed, key)
        kw = {k: w.need(e, k, key) for k in ("name", *req)}
        kw.update({k: e[k] for k in opt if k in e})
        kw["p"] = _read_point(e.get("p"), f"{key}.p", names, w)
        kw["q"] = _read_point(e.get("q"), f"{key}.q", names, w)
        if kind == "loaded_friction":
            terms = e.get("load", [])
            if not isinstance(terms, list):
                raise w.error(f"{key}.load", "must be a list of {element, coef, of} tables.")
            kw["load"] = tuple(w.build(f"{key}.load[{k}]", Load, **t) if isinstance(t, dict)
                               else _bad(w, f"{key}.load[{k}]")
                               for k, t in enumerate(terms))
        elements.append(w.build(key, cls, **kw))
    delays = _delays(doc, w, speed)
    return w.build("element", System, bodies=tuple(bodies), elements=tuple(elements),
                   input_delays=None if delays is None else tuple(delays))


def _delays(doc, w, speed):
    """The input delays (s): given, or the positions (m) at ``speed``."""
    if "input_positions" not in doc:
        if speed is not None:
            raise w.error("input_delays", "gives the inputs' delays in s, so a speed changes "
                          "nothing: drop the speed, or give `input_positions` (m) instead.")
        return doc.get("input_delays")
    if "input_delays" in doc:
        raise w.error("input_positions", "and `input_delays` both place the inputs: keep one.")
    pos = doc["input_positions"]
    if not isinstance(pos, list) or not all(isinstance(x, (int, float)) and
                                            not isinstance(x, bool) for x in pos):
        raise w.error("input_positions", "must be a list of numbers (m behind the leading "
                      "input).")
    if speed is None:
        raise w.error("input_positions", "places the inputs in m: give the running speed "
                      "(`--speed V`, or System.from_file(path, speed=V)) to make them delays.")
    v = _speed(speed)
    return [float(x) / v for x in pos]


def _bad(w, key):
    raise w.error(key, "must be a table {element = \"...\", coef = ..., of = \"force\"}.")


def _tables(doc, name, w) -> list:
    t = doc.get(name, [])
    if not isinstance(t, list) or not all(isinstance(x, dict) for x in t):
        raise w.error(name, f"must be an array of tables ([[{name}]]).")
    if not t:
        raise w.error(name, f"is missing: a model needs at least one [[{name}]].")
    return t


def _read_point(p, key, names, w):
    if not isinstance(p, dict):
        raise w.error(key, "must be a table: { body = \"NAME\", x = 0.0 } or { input = 0 }.")
    if "input" in p:
        w.only(p, {"input"}, key)
        return w.build(key, TrackPoint, input=p["input"])
    w.only(p, {"body", "x"}, key)
    body = w.need(p, "body", key)
    if body not in names:
        raise w.error(f"{key}.body", f"is {body!r}, not a body of the file "
                                     f"({', '.join(sorted(names))}): a dangling point.")
    return w.build(key, BodyPoint, body=body, x=p.get("x", 0.0))


def file_factory(path):
    """A sweep's system factory for the model file at ``path``: ``factory(speed=None)`` reads
    it (at ``speed`` for a file with ``input_positions``). It names the file's absolute path
    and its SHA-256 (a sweep's journal keys hold the name, so an edited file is a new model,
    not a resumed one) and refuses a file that has changed since. Workers read the file, so
    on a remote Dask cluster it must be at that path on every worker."""
    import functools

    p = Path(path).resolve()
    digest = file_sha256(path, "model file")
    return functools.partial(system_file, path=str(p), sha256=digest)


def system_file(*, path: str, sha256: str, speed=None) -> System:
    """The System of the model file at ``path`` if its SHA-256 is ``sha256`` (`file_factory`)."""
    hint = " (on a remote cluster the file must be at this path on every worker)"
    if file_sha256(path, "model file", hint) != sha256:
        raise ModelError(f"the model file {path!r} changed since the sweep was planned: "
                         "rerun the sweep (its points are keyed by the file's content).")
    return read_system(path, speed)


__all__ = ["file_factory", "read_system", "system_file", "system_from_dict", "system_to_dict",
           "write_system"]
