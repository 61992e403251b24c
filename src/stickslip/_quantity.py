"""Units and meanings of factory parameters, declared in their signatures.

A system or excitation factory states what a keyword means with ``typing.Annotated``::

    def seed_2dof(*, m1: Annotated[float, Quantity("kg", "bogie mass")] = 3000.0, ...)

and the sweep reads it (`quantity_of`) for its dataset's coordinate attributes; dataclass
excitations state it in their fields' metadata (``unit``, ``doc``).
"""

from __future__ import annotations

import dataclasses
import inspect
import typing
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Quantity:
    """The unit (SI) and the meaning of a parameter."""

    unit: str
    doc: str = ""


def quantity_of(factory, name: str) -> Quantity | None:
    """The `Quantity` a factory declares for keyword ``name`` (or None)."""
    base = getattr(factory, "func", factory)  # functools.partial
    if dataclasses.is_dataclass(base):
        for f in dataclasses.fields(base):
            if f.name == name and "unit" in f.metadata:
                return Quantity(f.metadata["unit"], f.metadata.get("doc", ""))
    try:
        hints = typing.get_type_hints(base, include_extras=True)
    except Exception:  # noqa: BLE001  (a factory without resolvable hints declares nothing)
        hints = {}
    hint = hints.get(name)
    for meta in getattr(hint, "__metadata__", ()):
        if isinstance(meta, Quantity):
            return meta
    return None


def keywords(factory) -> tuple[str, ...]:
    """The keyword parameters ``factory`` accepts (positional-or-keyword and keyword-only)."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return ()
    return tuple(n for n, p in sig.parameters.items()
                 if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD))


def required_keywords(factory) -> tuple[str, ...]:
    """Keywords without a default."""
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return ()
    return tuple(n for n, p in sig.parameters.items()
                 if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
                 and p.default is inspect.Parameter.empty)
