"""TOML input files (model files, track files): reading them, and errors that name the file,
the key and the fix."""

from __future__ import annotations

import hashlib
import tomllib
from pathlib import Path

from .errors import ModelError


class Where:
    """Error messages that name the file and the key, and the checks every table needs."""

    def __init__(self, path):
        self.path = str(path)

    def error(self, key: str, what: str) -> ModelError:
        return ModelError(f"{self.path}: `{key}` {what}")

    def build(self, key, f, *args, **kw):
        """``f(*args, **kw)``, its `ModelError` or `TypeError` prefixed with the file and
        the key."""
        try:
            return f(*args, **kw)
        except (ModelError, TypeError) as exc:
            raise self.error(key, f"({f.__name__}): {exc}") from None

    def need(self, table, k, key):
        if k not in table:
            raise self.error(f"{key}.{k}", "is missing.")
        return table[k]

    def only(self, table, allowed, key) -> None:
        for k in table:
            if k not in allowed:
                raise self.error(f"{key}.{k}",
                                 f"is not a key here (keys: {', '.join(sorted(allowed))}).")

    def table(self, t, key, allowed, required=()) -> dict:
        """``t`` checked as a table of the ``allowed`` keys with the ``required`` ones."""
        if not isinstance(t, dict):
            raise self.error(key, "must be a table.")
        self.only(t, allowed, key)
        for k in required:
            self.need(t, k, key)
        return dict(t)

    def header(self, doc, fmt: str, units: dict, known, kind: str) -> None:
        """The document's ``format``, its ``[units]`` (SI only) and its top-level keys."""
        if doc.get("format", fmt) != fmt:
            raise self.error("format", f"is {doc.get('format')!r}: this stickslip reads {fmt!r}.")
        u = doc.get("units", units)
        if not isinstance(u, dict):
            raise self.error("units", f"must be a table ({', '.join(units)}).")
        for k, v in u.items():
            if k not in units:
                raise self.error(f"units.{k}",
                                 f"is not a unit this file format has ({', '.join(units)}).")
            if v != units[k]:
                raise self.error(f"units.{k}", f"is {v!r}: {kind}s are SI, {k} in "
                                               f"{units[k]!r} (convert the values).")
        for k in doc:
            if k not in known:
                raise self.error(k, f"is not a key of a {kind} (keys: "
                                    f"{', '.join(sorted(known))}).")


def read(path, kind: str) -> tuple[dict, Where]:
    """The TOML document of the ``kind`` ("model file", "track file") at ``path``."""
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ModelError(f"cannot read the {kind} {str(p)!r}: {exc.strerror}.") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{p}: not valid TOML ({exc}).") from None
    return doc, Where(p)


def sha256(path, kind: str, hint: str = "") -> str:
    """The SHA-256 of the file's bytes (a read failure is a `ModelError`)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise ModelError(f"cannot read the {kind} {str(path)!r}: {exc.strerror}{hint}.") \
            from None
