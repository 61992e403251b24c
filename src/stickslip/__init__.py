"""stickslip: fast, exact stick-slip simulation of linear structures with dry friction.

One verb, `simulate`, on a `System` (e.g. the seed paper's `seed_2dof()`), an excitation
(`Harmonic`, ...) and a friction treatment (`Regularized`, `Karnopp`, `Exact`, `LuGreModel`, `DahlModel`).
"""

from . import _cache

_cache.configure()  # before numba is imported: a read-only install needs a writable cache

from . import _inline_copies  # noqa: E402

_inline_copies.install()  # before any kernel compiles: numba inlines them faster
_cache.lock_saves()  # processes compiling at once keep every signature they cache

from .errors import ModelError, SolverError  # noqa: E402
from .excitation import Harmonic, HarmonicSum, SampledTrack
from .model import (
    SEED_TABLE1, Body, BodyPoint, Damper, FrictionElement, Load, LoadedFriction, Spring, System,
    TrackPoint, MANCHESTER, base_excited_1dof, manchester_benchmark, seed_2dof,
)
from .result import Result, Stats
from .simulate import simulate
from .treatments import TREATMENTS, DahlModel, Exact, Karnopp, LuGreModel, Regularized
from .seed import compare, reproduce
from .sweep import Dask, Processes, omega_grid, sweep

__version__ = "0.1.0"

__all__ = [
    "simulate", "Result", "Stats",
    "System", "Body", "BodyPoint", "TrackPoint", "Spring", "Damper", "FrictionElement",
    "LoadedFriction", "Load",
    "seed_2dof", "base_excited_1dof", "SEED_TABLE1", "manchester_benchmark", "MANCHESTER",
    "Harmonic", "HarmonicSum", "SampledTrack",
    "Regularized", "Karnopp", "Exact", "LuGreModel", "DahlModel", "TREATMENTS",
    "ModelError", "SolverError",
    "sweep", "omega_grid", "Processes", "Dask", "compare", "reproduce",
]
