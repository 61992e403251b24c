"""Load (or compile) a kernel once per process before it is timed.

``Stats.wall_time_s`` measures the compiled solve only, never numba's compilation or the
loading of its on-disk cache: each driver calls `once` with a key naming the kernel (and the
specialization) and a tiny run of it.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

_DONE: set = set()


def once(key: Hashable, run: Callable[[], object]) -> None:
    """Call ``run()`` the first time ``key`` is seen in this process."""
    if key not in _DONE:
        run()
        _DONE.add(key)
