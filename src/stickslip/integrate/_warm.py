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


def readonly(*arrays):
    """Read-only views of ``arrays``: numba compiles a kernel per array writability, and a
    `Result` freezes its arrays -- some of them the very arrays a run passes later to its
    works kernel, others copies -- so a lazily evaluated kernel would otherwise see either
    (a second 35 s compile of `Exact`'s works kernel, met after `stickslip precompile`)."""
    views = []
    for a in arrays:
        v = a.view()
        v.setflags(write=False)
        views.append(v)
    return tuple(views)
