"""A read-only install: the numba cache falls back to a writable per-user directory."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

from stickslip._cache import cache_dir


def test_cache_dir_falls_back_when_the_package_is_read_only(tmp_path):
    (tmp_path / "integrate").mkdir()
    ro = cache_dir(str(tmp_path), environ={}, writable=lambda p: False)
    assert ro is not None and ro.startswith(tempfile.gettempdir())
    assert cache_dir(str(tmp_path), environ={}, writable=lambda p: True) is None
    assert cache_dir(str(tmp_path), environ={"NUMBA_CACHE_DIR": "/x"},
                     writable=lambda p: False) is None


def test_import_with_a_chosen_cache_dir_and_no_home(tmp_path):
    """With HOME unset and NUMBA_CACHE_DIR pointing to a fresh directory, the package imports,
    runs a kernel, and caches it there (what the fallback arranges on a read-only install).
    A small kernel: numba's cache locator is the same for every kernel, and a solver would
    compile for a minute here (a fresh cache)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env.pop("HOME", None)
    code = ("import math, numpy as np, stickslip; "
            "from stickslip.integrate._trig import harmonics_at; "
            "s = np.empty(2); harmonics_at(np.array([2.0]), 0.25, s); "
            "print('success' if abs(s[0] - math.sin(0.5)) < 1e-15 else s)")
    p = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "success"
    assert any((tmp_path / "cache").rglob("*.nbi"))


def test_cached_kernels_are_dropped_when_any_kernel_source_changes(tmp_path):
    """numba checks a cached kernel against its own file only: a change to a file whose
    functions it inlined must drop the cache too (`drop_stale`)."""
    from stickslip._cache import drop_stale

    here = tmp_path / "integrate"
    (here / "__pycache__").mkdir(parents=True)
    (here / "a.py").write_text("x = 1\n")
    (here / "b.py").write_text("y = 2\n")
    cached = [here / "__pycache__" / f"a.f-{i}.py311.{ext}" for i, ext in ((1, "nbi"), (1, "nbc"))]
    for f in cached:
        f.write_bytes(b"kernel")
    assert drop_stale(str(tmp_path)) == 2  # no stamp yet: they may be stale, dropped
    for f in cached:
        f.write_bytes(b"kernel")
    assert drop_stale(str(tmp_path)) == 0 and all(f.exists() for f in cached)  # unchanged
    (here / "b.py").write_text("y = 3\n")  # another file than the kernel's own
    assert drop_stale(str(tmp_path)) == 2 and not any(f.exists() for f in cached)
    assert drop_stale(str(tmp_path / "missing")) == 0  # no sources there: nothing to do


def test_kernels_cached_under_numba_cache_dir_are_dropped_too(tmp_path):
    """With ``NUMBA_CACHE_DIR`` set, the stale check runs on numba's directory for the kernels'
    sources there -- the one numba itself writes (its locator's naming, checked on a real
    kernel in a fresh process)."""
    from stickslip._cache import drop_stale, numba_cache_path

    pkg = tmp_path / "pkg"
    here = pkg / "integrate"
    here.mkdir(parents=True)
    (here / "k.py").write_text(
        "from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    root = tmp_path / "numba-cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root))
    subprocess.run([sys.executable, "-c", "import k; assert k.f(1) == 2"], cwd=here, env=env,
                   check=True, timeout=600)
    where = numba_cache_path(str(here), str(root))
    cached = sorted(os.listdir(where))
    assert any(n.endswith(".nbi") for n in cached) and any(n.endswith(".nbc") for n in cached)
    n = len([c for c in cached if c.endswith((".nbi", ".nbc"))])
    assert drop_stale(str(pkg), str(root)) == n  # no stamp yet: dropped
    subprocess.run([sys.executable, "-c", "import k; assert k.f(1) == 2"], cwd=here, env=env,
                   check=True, timeout=600)
    assert drop_stale(str(pkg), str(root)) == 0  # stamped, unchanged: kept
    (here / "other.py").write_text("y = 2\n")  # another source than the kernel's own
    assert drop_stale(str(pkg), str(root)) == n
    assert not any(c.endswith((".nbi", ".nbc")) for c in os.listdir(where))


def test_precompile_records_a_complete_run_and_checks_its_arguments(tmp_path, monkeypatch):
    """`precompile` returns at once when a stamp for these sources, Python and numba is
    beside the cache (and only then); a bad ``jobs`` is a clear error."""
    import pytest

    from stickslip import precompile as P

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    with pytest.raises(ValueError, match="jobs must be a positive integer, got 0"):
        P.precompile(jobs=0)
    assert not P.is_precompiled()
    path = P._stamp_path()
    assert path.startswith(str(tmp_path))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        fh.write(P._fingerprint() + "\n")
    assert P.is_precompiled() and P.precompile() == {}  # nothing compiled, no process started
    with open(path, "w") as fh:
        fh.write("0" * 64 + " python 3.11.0 numba 0.0\n")  # other sources
    assert not P.is_precompiled()


SAVER = """
import sys, time
import stickslip  # locks numba's cache saves
from numba.core import caching
f = caching.IndexDataCacheFile(sys.argv[1], "kernel", "stamp")
while time.time() < float(sys.argv[3]):  # both processes start saving at the same instant
    pass
for i in range(250):
    f.save((sys.argv[2], i), (sys.argv[2], i, b"x" * 2000))
"""


def test_two_processes_saving_signatures_of_one_kernel_at_once_keep_every_one(tmp_path):
    # numba's save reads the index, picks a data file, writes both, unlocked: without the
    # lock (`stickslip._cache.lock_saves`), a run like this one with 300 keys per process
    # got 311 of its 600 keys back right (the others lost, or pointing at another's data)
    import time

    from numba.core import caching

    assert getattr(caching.IndexDataCacheFile.save, "_stickslip_locked", False)
    start = str(time.time() + 5.0)
    procs = [subprocess.Popen([sys.executable, "-c", SAVER, str(tmp_path), who, start])
             for who in "ab"]
    assert [p.wait(timeout=300) for p in procs] == [0, 0]
    f = caching.IndexDataCacheFile(str(tmp_path), "kernel", "stamp")
    loaded = [f.load((who, i)) for who in "ab" for i in range(250)]
    assert all(d is not None and d[:2] == (who, i)
               for d, (who, i) in zip(loaded, [(w, i) for w in "ab" for i in range(250)]))
