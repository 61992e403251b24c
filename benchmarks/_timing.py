"""Timing helper shared by the benchmarks."""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from builders import track_harmonics  # noqa: E402,F401  (the tests' tracks too)


def median_time(fn, repeat):
    """Median wall time (s) of ``repeat`` calls of ``fn()``, and the last call's result."""
    times, out = [], None
    for _ in range(repeat):
        tic = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - tic)
    return statistics.median(times), out


def solve_time(fn, repeat):
    """Median ``stats.wall_time_s`` of ``repeat`` runs (after one warm run) and the last."""
    res = fn()
    walls = []
    for _ in range(repeat):
        res = fn()
        walls.append(res.stats.wall_time_s)
    return statistics.median(walls), res


def table(rows, head, ref_col=None):
    w = max(len(r[0]) for r in rows)
    print(f"| {'':<{w}} | " + " | ".join(head))
    print(f"|{'-' * (w + 2)}|" + "|".join("-" * (len(h) + 2) for h in head))
    for r in rows:
        print(f"| {r[0]:<{w}} | " + " | ".join(f"{c:>{len(h)}}" for c, h in zip(r[1:], head)))
