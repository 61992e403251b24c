"""The long fuzz profile: ``tests/property_checks.check`` on many random structures.

    .venv/bin/python benchmarks/fuzz.py [--n 10000] [--seed 0] [--jobs 2] [--start K]

Draws structures (1-3 bodies with and without pitch, springs, dampers, 1-4 friction elements
between random points, a delayed second input, static = kinetic or 0.7, a load-dependent
element or not, harmonic or spline track) and runs every check: finite states, force limits,
Exact's energy balance <= 1e-10, Exact against the independent reference (or the DOP853
propagator for a load-dependent element), Karnopp converging (static = kinetic). Prints a
summary (also when stopped with Ctrl-C); every failure with its parameters, so that it can
be replayed: ``check(**parameters)`` from ``tests/property_checks.py``.

The draws are a fixed sequence for a seed, so a long run can be done in parts: ``--start K``
runs draws K..n-1 (a run stopped after K structures continues there). About 1 CPU-second a
structure on a 2-core machine once each worker has compiled its kernels (the first hundred
draws compile them: minutes); most of it in the Python/scipy reference, which steps DOP853 at
most 1/126 of the fastest period so as not to step over an event (where it disagrees with
Exact it runs again with steps 20 times shorter; the summary counts those draws as
``reference_refined``). 10⁴ take about 1.5 hours
with ``--jobs 2`` on two free cores; run it in parts with ``--start``.
"""

from __future__ import annotations

import argparse
import collections
import multiprocessing
import signal
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT / "tests")]

from property_checks import check  # noqa: E402
from stickslip import SolverError  # noqa: E402


def _draw(rng) -> dict:
    nb = int(rng.integers(1, 4))
    pitch = bool(rng.integers(0, 2))
    nf = int(rng.integers(1, min(4, nb * (2 if pitch else 1)) + 1))
    return dict(seed=int(rng.integers(0, 2 ** 30)), n_bodies=nb, n_friction=nf, pitch=pitch,
                damping=bool(rng.integers(0, 2)), kinetic_ratio=float(rng.choice([1.0, 0.7])),
                loaded=bool(rng.integers(0, 2)), kind=str(rng.choice(["harmonic", "spline"])))


def _run(item) -> tuple[int, dict, str, object]:
    """Draw ``i`` of parameters ``kw``: ``(i, kw, outcome, measured or message)``."""
    i, kw = item
    return (i, kw) + _check(kw)


def _check(kw) -> tuple[str, object]:
    try:
        return "passed", check(**kw)
    except SolverError as exc:  # a run that stopped (e.g. chattering): a failure
        status = exc.result.stats.status if exc.result else "?"
        return f"FAILED SolverError ({status})", f"SolverError: {str(exc)[:200]}"
    except RuntimeError as exc:  # the builder found no valid structure for the draw
        return f"skipped: {exc}", None
    except Exception as exc:  # noqa: BLE001  (a failure: record it and go on)
        return f"FAILED {type(exc).__name__}", f"{type(exc).__name__}: {str(exc)[:160]}"


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which prints the summary and stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--start", type=int, default=0, help="first draw to run (resume a run)")
    args = ap.parse_args()
    if not 0 <= args.start < args.n:
        ap.error(f"--start ({args.start}) must be in 0..{args.n - 1}")
    # Ctrl-C (or `kill -INT`) prints the summary, also in a background job, which a shell
    # without job control starts with SIGINT ignored
    signal.signal(signal.SIGINT, signal.default_int_handler)
    rng = np.random.default_rng(args.seed)
    draws = [_draw(rng) for _ in range(args.n)]  # the same sequence for any --jobs
    items = list(enumerate(draws))[args.start:]
    ran = set()
    tally = collections.Counter()
    worst = collections.defaultdict(float)
    failures = []
    tic = time.perf_counter()
    done = 0
    pool = multiprocessing.get_context("fork").Pool(args.jobs, initializer=_ignore_sigint) \
        if args.jobs > 1 else None
    results = pool.imap_unordered(_run, items, chunksize=4) if pool else map(_run, items)
    try:
        for i, kw, outcome, value in results:
            done += 1
            ran.add(i)
            tally[outcome] += 1
            if outcome == "passed":
                for k, v in value.items():
                    if isinstance(v, float):
                        worst[k] = max(worst[k], v)
                    elif v is True:  # a flag such as "reference_refined": draws counted
                        tally[k] += 1
                    elif isinstance(v, str):
                        tally[f"cross-check {k} {v.split(' (')[0]}"] += 1
                        print(f"note: {k} {v} for {kw}", file=sys.stderr, flush=True)
            elif outcome.startswith("FAILED"):
                failures.append((kw, value))
                print(f"failure {kw}: {value}", file=sys.stderr, flush=True)
            if (args.start + done) % 100 == 0:
                print(f"{args.start + done}/{args.n} in {time.perf_counter() - tic:.0f} s: "
                      f"{dict(tally)}", file=sys.stderr, flush=True)
    except KeyboardInterrupt:  # stopped early: the summary of what ran
        print(f"interrupted after {done} structures", file=sys.stderr)
    finally:
        if pool:
            pool.terminate()
    # the workers finish out of order: the first draw not run is where to resume
    first = next((i for i in range(args.start, args.n) if i not in ran), args.n)
    beyond = sum(1 for i in ran if i > first)
    span = f"all of {args.start}..{first - 1}" if first > args.start else "not yet the first"
    print(f"## fuzz: {done} structures of draws {args.start}..{args.n - 1} (seed {args.seed}), "
          f"in {time.perf_counter() - tic:.0f} s: {span}"
          + (f" and {beyond} beyond; resume with --start {first}" if first < args.n else ""))
    for k, v in sorted(tally.items()):
        print(f"- {k}: {v}")
    for k, v in sorted(worst.items()):
        print(f"- worst {k}: {v:.2e}")
    for kw, msg in failures[:50]:
        print(f"- failure {kw}: {msg}")


if __name__ == "__main__":
    main()
