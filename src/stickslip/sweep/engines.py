"""Where a sweep runs: local processes (`Processes`) or a Dask cluster (`Dask`).

Points go in small batches (amortizing the per-task overhead), the treatments of one grid point
kept together in one batch so that they are timed under the same machine conditions. Worker
processes die with their parent; SIGTERM stops a pool cleanly (workers killed, the journal
intact) and then takes its usual effect.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from ..errors import ModelError
from .point import build_excitation, build_system, run_batch


@dataclass(frozen=True, slots=True)
class Processes:
    """Run the sweep in local worker processes.

    Parameters
    ----------
    workers : int or None
        Number of worker processes; ``None`` (default): one per core (``os.cpu_count()``);
        ``1``: in this process, no pool (the lowest overhead, and the most faithful timings on a
        busy machine).
    """

    workers: int | None = None

    def __post_init__(self) -> None:
        if self.workers is not None and (
            isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1
        ):
            raise ModelError(
                f"`workers` ({self.workers!r}) must be a positive integer or None (all cores)."
            )

    @property
    def n_workers(self) -> int:
        return self.workers or os.cpu_count() or 1

    def describe(self) -> str:
        n = self.n_workers
        return "in-process" if n == 1 else f"{n} local processes"


@dataclass(frozen=True, slots=True)
class Dask:
    """Run the sweep on a Dask distributed cluster.

    Parameters
    ----------
    address : str or distributed.Client or None
        Scheduler address (``"tcp://host:8786"``) of an existing cluster, or a connected
        ``Client``. ``None``: start a ``LocalCluster`` with ``n_workers`` workers.
    n_workers : int or None
        Workers of the `LocalCluster` started when ``address`` is None (default: one per core).
    processes : bool
        `LocalCluster` workers are processes (default) or threads of this process (quick to
        start; the compiled kernels hold the GIL, so threads run one at a time).
    """

    address: Any = None
    n_workers: int | None = None
    processes: bool = True

    def __post_init__(self) -> None:
        if self.n_workers is not None and (
            isinstance(self.n_workers, bool) or not isinstance(self.n_workers, int)
            or self.n_workers < 1
        ):
            raise ModelError(f"`n_workers` ({self.n_workers!r}) must be a positive integer.")
        if self.address is not None and self.n_workers is not None:
            raise ModelError(
                "`address` and `n_workers` of Dask exclude each other: connect to an existing "
                "cluster, or start a LocalCluster with n_workers workers."
            )

    def describe(self) -> str:
        if self.address is None:
            kind = "processes" if self.processes else "threads"
            return f"Dask LocalCluster ({self.n_workers or os.cpu_count()} {kind})"
        return f"Dask cluster at {getattr(self.address, 'scheduler', self.address)}"


Engine = Processes | Dask




def warm_up(plan) -> None:
    """Load the compiled kernels once (numba's on-disk cache) before timing anything, and
    before forking workers, so that they inherit them: a tiny run of the first point of every
    treatment."""
    from ..simulate import simulate
    from ..treatments import make_treatment

    done = set()
    for key in plan.order:
        cfg = plan.configs[key]
        if cfg["treatment"] in done:
            continue
        done.add(cfg["treatment"])
        with contextlib.suppress(Exception):
            system = build_system(plan.system, cfg["system_params"], cfg["system"])
            exc = build_excitation(plan.excitation, cfg["excitation_params"],
                                   cfg["excitation"])
            tr = make_treatment(cfg["treatment"], cfg["treatment_params"])
            simulate(system, exc, tr, t_span=1e-3, raise_on_failure=False, record=False,
                     integrator=cfg["solver"]["integrator"])


def _worker_init() -> None:
    """Worker processes die with their parent (Linux), so that a killed sweep leaves no
    orphans computing points nobody will collect."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler (inherited by fork)


def batch_size_for(batch_size, n_todo, engine, n_treatments) -> int:
    if batch_size is not None:
        if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
            raise ModelError(f"`batch_size` ({batch_size!r}) must be a positive integer.")
        return batch_size
    workers = engine.n_workers if isinstance(engine, Processes) else (engine.n_workers or 8)
    # ~16 tasks per worker for load balance, at most 16 points (a fraction of a second) each,
    # so that a killed run loses little; whole groups of treatments stay together
    bs = max(1, min(16, math.ceil(n_todo / (16 * max(workers, 1)))))
    return max(n_treatments, (bs // n_treatments) * n_treatments)


def execute(engine, plan, batches) -> Iterator[list]:
    """Run ``batches`` of sweep points ``(key, config)`` on ``engine``; yield each batch's
    results as it finishes (in completion order)."""
    yield from run_tasks(engine, run_batch, (plan.system, plan.excitation), batches,
                         warm=lambda: warm_up(plan))


def run_tasks(engine, task, args, batches, warm=None) -> Iterator[list]:
    """``task(*args, batch)`` for every batch on ``engine`` (local processes or Dask), each
    batch's ``[(key, result), ...]`` yielded as it finishes; ``warm()`` loads the kernels
    first (before the local workers fork, so that they inherit them). A task never raises for
    one point (it records the failure). SIGINT/SIGTERM stop it cleanly: workers killed,
    nothing half-yielded."""
    if isinstance(engine, Dask):
        yield from _execute_dask(engine, task, args, batches)
        return
    if engine.n_workers == 1 or len(batches) == 1:
        if warm is not None:
            warm()
        for b in batches:
            yield task(*args, b)
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    method = "fork" if sys.platform.startswith("linux") else "spawn"
    if method == "fork" and warm is not None:
        warm()  # the forked workers inherit the loaded kernels
    ex = ProcessPoolExecutor(max_workers=min(engine.n_workers, len(batches)),
                             mp_context=mp.get_context(method), initializer=_worker_init)
    with _terminate_on_signal(ex):
        try:
            pending = {ex.submit(task, *args, b) for b in batches}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in finished:
                    yield f.result()
        except BaseException:  # interrupted (Ctrl-C, SIGTERM, closed early): stop at once
            _shutdown_now(ex)
            raise
        ex.shutdown(wait=True)


def _shutdown_now(ex) -> None:
    """Stop a pool at once: cancel what has not started and kill running workers."""
    # private, but the only handle; None once the pool has shut down
    procs = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)


@contextlib.contextmanager
def _terminate_on_signal(ex):
    """Turn SIGTERM into a clean stop (workers killed, journal intact), then let the signal
    take its usual effect."""
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None)):
        yield  # not ours to handle: someone else owns SIGTERM
        return
    received = []

    def handler(signum, frame):
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if received:
            _shutdown_now(ex)
            os.kill(os.getpid(), signal.SIGTERM)


def _execute_dask(engine: Dask, task, args, batches) -> Iterator[list]:
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if isinstance(engine.address, Client):
        client, own = engine.address, False
    elif engine.address is not None:
        client, own = Client(engine.address), True
    else:
        # (CRITICAL: a cluster shut down by a stop logs its workers' lost heartbeats as
        # errors; a task's own failure still reaches us through its future.) No dashboard;
        # the scheduler's HTTP server (health routes) still starts, and on its default port
        # 8787 a second cluster on the machine -- another sweep -- made it warn on stderr
        # ("Port 8787 is already in use"): on a free port it does not
        cluster = LocalCluster(n_workers=engine.n_workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=engine.processes,
                               dashboard_address=None, silence_logs=logging.CRITICAL,
                               scheduler_kwargs={"dashboard_address": ":0"})
        client, own = Client(cluster), True
    try:
        n = len(batches)
        futures = client.map(task, *([a] * n for a in args), batches, pure=False)
        with _signals_deferred() as received:
            ac = as_completed(futures)
            while True:
                if received:  # the signal's usual effect, here, between results (also after
                    received.pop()()  # the last: it is not lost with its handler)
                if ac.is_empty():
                    break
                batch = ac.next_batch(block=False)
                if not batch:
                    time.sleep(0.02)
                    continue
                for fut in batch:
                    yield fut.result()
                    fut.release()
    finally:
        if own:
            client.close()
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM while waiting on a Dask cluster: noted by the handler and acted on
    between results (a KeyboardInterrupt raised inside distributed's event-loop callbacks
    left tornado tracebacks on stderr). Yields the list the caller pops the pending action
    from: raise KeyboardInterrupt for SIGINT, the previous handler for SIGTERM."""
    received: list = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(sig) not in (signal.SIG_IGN, None)}

    def later(signum, frame):
        prev = previous[signum]

        def act():
            if prev is signal.default_int_handler:
                raise KeyboardInterrupt
            if callable(prev):
                prev(signum, frame)  # e.g. the CLI's: it raises, and every finally runs
                return
            signal.signal(signum, signal.SIG_DFL)  # the default action, now
            os.kill(os.getpid(), signum)

        received.append(act)

    for sig in previous:
        signal.signal(sig, later)
    try:
        yield received
    finally:
        for sig, h in previous.items():
            signal.signal(sig, h)
