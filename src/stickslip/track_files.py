"""Track description files: a track profile (random irregularity, defects, a measured CSV
profile, their sum) and its running speed in TOML, beside the model files
(``docs/model-files.md``). A file::

    format = "stickslip-track/1"
    speed = 30.0                  # m/s, optional: the default running speed

    [units]
    length = "m"
    speed = "m/s"

    [random]                      # optional: a realization of a PSD
    psd = "fra:4"                 # fra:1 ... fra:6, erri:low, erri:high
    wavelengths = [2.0, 100.0]    # m, shortest and longest
    harmonics = 200               # log-spaced bins
    seed = 1

    [[defect]]                    # optional, any number
    type = "cosine"               # cosine | joint
    position = 300.0              # m, where it starts (a joint: its centre)
    length = 12.0                 # m (cosine)
    depth = 0.005                 # m, positive: a dip (cosine: negative is a bump)

    [measured]                    # optional
    csv = "profile.csv"           # columns position, elevation (m); relative to this file
    spacing = 0.25                # m, resampling step
    shortest_wavelength = 1.0     # m, low-pass cut-off (omit or 0: no filter)

The profile is the sum of the parts given (`stickslip.track.ProfileSum`); at least one is
needed. Errors name the file, the key and the fix.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ._toml import read

FORMAT = "stickslip-track/1"
UNITS = {"length": "m", "speed": "m/s"}
_RANDOM = {"psd", "wavelengths", "harmonics", "seed"}
#: defect type -> (required keys, optional keys)
_DEFECT = {"cosine": ({"position", "length", "depth"}, set()),
           "joint": ({"position", "depth"}, {"half_length"})}
_MEASURED = {"csv", "spacing", "shortest_wavelength"}


@dataclass(frozen=True)
class TrackFile:
    """A track file read: its ``profile`` (a `stickslip.track.ProfileSum`), its ``speed`` (m/s,
    or None) and a one-line ``description``."""

    profile: object
    speed: float | None
    description: str


def is_track_file(spec) -> bool:
    """Whether a ``--track`` value names a track file (``*.toml``) rather than a PSD."""
    return str(spec).lower().endswith(".toml")


def read_track(path) -> TrackFile:
    """Read a track file (module docstring)."""
    from .track import ProfileSum, RandomProfile, cosine_defect, joint_dip, parse_track
    from .track import read_profile_csv

    doc, w = read(path, "track file")
    w.header(doc, FORMAT, UNITS, {"format", "units", "speed", "random", "defect", "measured"},
             "track file")
    speed = doc.get("speed")
    if speed is not None and (isinstance(speed, bool) or not isinstance(speed, (int, float))
                              or not speed > 0):
        raise w.error("speed", f"is {speed!r}: give the running speed in m/s (> 0), or omit "
                               "it.")
    parts, what = [], []
    if "random" in doc:
        r = w.table(doc["random"], "random", _RANDOM, ("psd",))
        psd = w.build("random.psd", parse_track, r["psd"])
        wl = tuple(r.get("wavelengths", (2.0, 100.0)))
        n, seed = r.get("harmonics", 200), r.get("seed", 0)
        parts.append(w.build("random", RandomProfile, psd, wl, n, seed))
        what.append(f"{r['psd']} (wavelengths {wl[0]:g}-{wl[1]:g} m, {n} harmonics, "
                    f"seed {seed})")
    defects = doc.get("defect", [])
    if not isinstance(defects, list):
        raise w.error("defect", "must be an array of tables ([[defect]]).")
    for i, d in enumerate(defects):
        key = f"defect[{i}]"
        if not isinstance(d, dict):
            raise w.error(key, "must be a table.")
        kind = d.get("type")
        if kind not in _DEFECT:
            raise w.error(f"{key}.type", f"is {kind!r}: choose from {', '.join(_DEFECT)}.")
        req, opt = _DEFECT[kind]
        d = w.table({k: v for k, v in d.items() if k != "type"}, key, req | opt, req)
        parts.append(w.build(key, cosine_defect if kind == "cosine" else joint_dip, **d))
        what.append(f"{kind} {'dip' if d['depth'] > 0 else 'bump'} at {d['position']:g} m")
    if "measured" in doc:
        mt = w.table(doc["measured"], "measured", _MEASURED, ("csv",))
        csv = Path(mt.pop("csv"))
        csv = csv if csv.is_absolute() else Path(path).parent / csv
        if mt.get("shortest_wavelength", 1.0) == 0:
            mt["shortest_wavelength"] = None
        parts.append(w.build("measured", read_profile_csv, csv, **mt))
        what.append(f"measured {csv.name}")
    if not parts:
        raise w.error("random", "is missing, and so are [[defect]] and [measured]: a track "
                                "needs at least one of them.")
    return TrackFile(ProfileSum(tuple(parts)), None if speed is None else float(speed),
                     " + ".join(what))
