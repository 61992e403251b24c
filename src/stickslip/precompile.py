"""Compile every kernel into numba's on-disk cache up front, on several cores at once.

The first `simulate` of each treatment compiles its kernels (numba, ``cache=True``): about
three minutes for `Exact` (two for ``Exact("numerical")``) and half a minute to a minute for
each Runge-Kutta treatment, once per install and per change of the kernels' sources.
`precompile` pays all of it at once, the kernel families in parallel processes (each a small
run of the public `simulate`, so the cached signatures are exactly the ones a run uses; numba's
saves into the cache are locked, `_cache.lock_saves`): after it, every treatment starts in
about a second.
Run it after installing -- in a container build, before starting Dask workers, before a test
run (the test suite does, when the cache is cold) -- with ``stickslip precompile``.

A stamp beside the cache (the kernels' sources hash, Python and numba versions) records a
complete precompile; a second call returns at once unless the sources changed or ``force``.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context

import numpy as np

from . import (
    Exact, Harmonic, Karnopp, LuGreModel, Regularized, SampledTrack, _cache, seed_2dof, simulate,
)
from .io import atomic_write
from .model.vehicles import y25_wagon

STAMP = "stickslip-precompiled"
_PACKAGE = os.path.dirname(os.path.abspath(__file__))


def _spline() -> SampledTrack:
    ts = np.arange(0.0, 0.21, 1e-2)
    return SampledTrack(ts, 0.02 * np.sin(5.0 * ts))


_SINE = Harmonic(0.02, 5.0)
#: the kernel families, dearest first, each as the (system, excitation, treatment, works) runs
#: that compile it (``works``: its work integrals too, `Result.work`). Exact's two propagators
#: compile apart, in parallel (its event loop compiles only the propagator it is given,
#: `_exact_loop._advance`); the rows kernel both need compiles in each, the works kernel (the
#: same for both) in the closed-form family only. Dahl shares LuGre's kernel; Y25's
#: load-dependent friction runs the general RK specializations
TASKS: dict[str, Callable[[], list]] = {
    "exact": lambda: [(seed_2dof(), _SINE, Exact(), True),
                      (seed_2dof(), _spline(), Exact(), True)],
    "exact-numerical": lambda: [(seed_2dof(), _SINE, Exact("numerical"), False)],
    "karnopp": lambda: [(seed_2dof(), _SINE, Karnopp(), True)],
    "loaded": lambda: [(y25_wagon(), Harmonic(0.01, 5.0), tr, True)
                       for tr in (Karnopp(), Regularized())],
    "tanh": lambda: [(seed_2dof(), _SINE, Regularized(), True)],
    "lugre": lambda: [(seed_2dof(), _SINE, LuGreModel(), True)],
}


def _run(name: str) -> float:
    """Run family ``name``'s cases (in a worker process)."""
    tic = time.perf_counter()
    for system, excitation, treatment, works in TASKS[name]():
        result = simulate(system, excitation, treatment, t_span=0.2)
        if works:
            result.work
    return time.perf_counter() - tic


def _stamp_path() -> str:
    return os.path.join(_cache.kernel_cache_path(_PACKAGE), STAMP)


def _fingerprint() -> str:
    import numba

    return (f"{_cache.sources_hash(os.path.join(_PACKAGE, 'integrate'))} "
            f"python {platform.python_version()} numba {numba.__version__}")


def is_precompiled() -> bool:
    """Whether a complete `precompile` ran for these sources, Python and numba."""
    try:
        with open(_stamp_path()) as fh:
            return fh.read().strip() == _fingerprint()
    except OSError:
        return False


def precompile(jobs: int | None = None, force: bool = False,
               progress: Callable[[str], None] | None = None) -> dict[str, float]:
    """Compile every kernel family into the cache, ``jobs`` processes at once (default: the
    machine's cores); returns ``{family: seconds}`` (empty when already done, see the module
    docstring). ``progress`` gets one line per family as it finishes."""
    if jobs is not None and (not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1):
        raise ValueError(f"jobs must be a positive integer, got {jobs!r}")
    if not force and is_precompiled():
        return {}
    jobs = jobs or os.cpu_count() or 1
    say = progress or (lambda line: None)
    done: dict[str, float] = {}
    tic = time.perf_counter()
    # fresh interpreters: numba compiles in each, and they share only the cache on disk
    with ProcessPoolExecutor(max_workers=min(jobs, len(TASKS)),
                             mp_context=get_context("spawn")) as pool:
        futures = {pool.submit(_run, name): name for name in TASKS}
        for f in as_completed(futures):
            name = futures[f]
            done[name] = f.result()
            say(f"compiled {name} in {done[name]:.0f} s "
                f"({len(done)}/{len(TASKS)}, {time.perf_counter() - tic:.0f} s elapsed)")
    try:
        with atomic_write(_stamp_path()) as tmp, open(tmp, "w") as fh:
            fh.write(_fingerprint() + "\n")
    except OSError:  # an unwritable cache: numba has reported it; nothing to record
        pass
    return done

