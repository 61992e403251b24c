"""Sweeps on a real Dask `LocalCluster` (worker processes) under faults: a worker killed
mid-batch, SIGTERM and SIGINT to the sweep, a journal torn by the kill. Nothing is lost and
nothing is counted twice."""

from __future__ import annotations

import json
import logging
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from stickslip.sweep import Dask, Processes, omega_grid, read_journal, sweep
from stickslip.sweep.plan import point_key
from waiting import wait_for

distributed = pytest.importorskip("distributed")

COUNTERS = ("n_steps", "n_rejected", "nfev", "status", "stick_fraction", "max_abs_y")


def _journal_keys(path):
    """Every point key in the journal, in order (duplicates kept)."""
    lines = path.read_text().splitlines()[1:]
    return [point_key(json.loads(x)["config"]) for x in lines]




def test_a_worker_killed_mid_batch_is_retried_nothing_lost_nothing_twice(tmp_path):
    axes = {"amplitude": [0.002, 0.02], "omega": omega_grid(1.0, 100.0, 30)}
    kw = dict(t_end=3.0, record=False, progress=False)
    out = tmp_path / "s.nc"
    journal = tmp_path / "s.nc.journal.jsonl"
    killed = {}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.CRITICAL,
                                  scheduler_kwargs={"dashboard_address": ":0"}) \
            as cluster, distributed.Client(cluster) as client:  # (port: as the sweep's own)
        pids = client.run(os.getpid)  # worker address -> pid

        def kill_a_busy_worker():
            if not wait_for(lambda: journal.exists() and len(read_journal(journal)) >= 6):
                return
            end = time.monotonic() + 30
            while time.monotonic() < end:
                busy = [w for w, tasks in client.processing().items() if tasks and w in pids]
                if busy:
                    killed["address"], killed["tasks"] = busy[0], client.processing()[busy[0]]
                    os.kill(pids[busy[0]], signal.SIGKILL)
                    return
                time.sleep(0.005)

        killer = threading.Thread(target=kill_a_busy_worker)
        killer.start()
        ds = sweep(axes, ["tanh", "karnopp"], out=out, engine=Dask(address=client),
                   batch_size=2, **kw)
        killer.join()
    assert killed.get("tasks"), "no worker was killed while it held a batch"
    n_total = 2 * 30 * 2
    assert ds.attrs["n_computed"] == n_total and (ds.status == "success").all()
    keys = _journal_keys(journal)
    assert len(keys) == len(set(keys)) == n_total  # each point once: nothing counted twice
    fresh = sweep(axes, ["tanh", "karnopp"], engine=Processes(1), **kw)
    for v in COUNTERS:
        np.testing.assert_array_equal(ds[v].values, fresh[v].values, err_msg=v)


@pytest.mark.parametrize("sig, code, word", [(signal.SIGTERM, 143, "terminated"),
                                             (signal.SIGINT, 130, "interrupted")])
def test_a_signal_stops_a_dask_sweep_cleanly_and_it_resumes(tmp_path, sig, code, word):
    out = tmp_path / "s.nc"
    journal = tmp_path / "s.nc.journal.jsonl"
    argv = [sys.executable, "-m", "stickslip", "sweep", "--n-omega", "150", "--t-end", "4",
            "--treatments", "karnopp", "--out", str(out), "--dask-workers", "2", "--quiet",
            "--batch-size", "2"]
    # SIGINT at its default in the child even when the suite runs in a background job (a
    # shell without job control starts those with SIGINT ignored, which Python keeps)
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert wait_for(lambda: journal.exists() and journal.read_text().count("\n") >= 5)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == code, err
    assert word in err and "Traceback" not in err and "ERROR" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists() and not any(f.name.endswith(".part") for f in tmp_path.iterdir())
    keys = _journal_keys(journal)
    assert len(keys) == len(set(keys)) < 300
    # a kill can tear the last line: cut one in half, the resumed run repairs it once
    text = journal.read_text()
    journal.write_text(text + text.splitlines(keepends=True)[-1][:40])
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "torn line" in done.stderr and "Traceback" not in done.stderr
    n_reused = int(re.search(r"(\d+) from the journal", done.stdout).group(1))
    assert n_reused == len(keys)
    keys = _journal_keys(journal)
    assert len(keys) == len(set(keys)) == 300  # 2 amplitudes x 150 frequencies, each once
