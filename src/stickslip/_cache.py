"""Where numba keeps the compiled kernels.

numba caches each ``cache=True`` kernel beside its source (``__pycache__``) or, failing that,
under the user's home; on a read-only install with no writable home its cache locator fails at
import. Before numba is imported, `configure` points ``NUMBA_CACHE_DIR`` at a writable
per-user directory under the system's temporary directory when the package's own directory is
not writable (unless the user set ``NUMBA_CACHE_DIR``), with a one-line note.

numba checks a cached kernel against its own source file only, not against the files whose
functions it inlined: after a ``git checkout`` that changes ``_closed_data.py`` alone, the
event loop in ``_exact_loop.py`` would load stale code (or fail to find a module). So
`drop_stale` keeps a hash of all the kernels' sources beside their cache -- the in-tree
``__pycache__``, or numba's directory for them under ``NUMBA_CACHE_DIR`` when that is set
(`numba_cache_path`) -- and deletes the cached kernels when it changes.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import tempfile

STAMP = "stickslip-sources.sha256"


def cache_dir(package_dir: str, environ=os.environ, writable=None) -> str | None:
    """The cache directory to set (None: leave numba's default)."""
    writable = writable or (lambda p: os.access(p, os.W_OK))
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    here = os.path.join(package_dir, "integrate")
    pyc = os.path.join(here, "__pycache__")
    if writable(pyc if os.path.isdir(pyc) else here):
        return None
    uid = getattr(os, "getuid", lambda: 0)()
    return os.path.join(tempfile.gettempdir(), f"stickslip-numba-cache-{uid}")


def sources_hash(here: str) -> str:
    """SHA-256 over the names and contents of the kernels' sources (``integrate/*.py``)."""
    h = hashlib.sha256()
    for name in sorted(os.listdir(here)):
        if name.endswith(".py"):
            h.update(name.encode() + b"\0")
            with open(os.path.join(here, name), "rb") as fh:
                h.update(fh.read())
    return h.hexdigest()


def numba_cache_path(here: str, root: str) -> str:
    """Where numba caches the kernels of the source directory ``here`` under
    ``NUMBA_CACHE_DIR = root``: ``<root>/<dir name>_<sha1 of its absolute path>`` (numba's
    ``_CacheLocator.get_suitable_cache_subpath``)."""
    path = os.path.abspath(here)
    digest = hashlib.sha1(path.encode()).hexdigest()
    return os.path.join(root, f"{os.path.basename(path)}_{digest}")


def kernel_cache_path(package_dir: str, environ=os.environ) -> str:
    """The directory numba caches the kernels in: the in-tree ``integrate/__pycache__``, or
    numba's directory for them under ``NUMBA_CACHE_DIR`` when that is set."""
    here = os.path.join(package_dir, "integrate")
    root = environ.get("NUMBA_CACHE_DIR")
    return numba_cache_path(here, root) if root else os.path.join(here, "__pycache__")


def drop_stale(package_dir: str, cache_root: str | None = None) -> int:
    """Delete the cached kernels -- in-tree, or under ``cache_root`` (``NUMBA_CACHE_DIR``) --
    if the sources changed since they were cached (the module docstring); returns how many
    files were deleted. Quiet: nothing to report but the recompilation, which is what a
    changed source means anyway."""
    here = os.path.join(package_dir, "integrate")
    pyc = kernel_cache_path(package_dir, {"NUMBA_CACHE_DIR": cache_root} if cache_root else {})
    stamp = os.path.join(pyc, STAMP)
    try:
        want = sources_hash(here)
    except OSError:  # no sources to read: nothing to judge
        return 0
    try:
        with open(stamp) as fh:
            if fh.read().strip() == want:
                return 0
    except OSError:
        pass
    dropped = 0
    try:
        os.makedirs(pyc, exist_ok=True)  # a fresh install: stamp it before the first compile
        for name in os.listdir(pyc):
            if name.endswith((".nbi", ".nbc")):
                os.unlink(os.path.join(pyc, name))
                dropped += 1
        tmp = f"{stamp}.{os.getpid()}.part"
        with open(tmp, "w") as fh:
            fh.write(want + "\n")
        os.replace(tmp, stamp)
    except OSError:  # no cache yet, or another process got there first: numba decides
        pass
    return dropped


def lock_saves() -> bool:
    """Make numba's cache saves atomic across processes; whether they are.

    numba saves a kernel's compiled signature by reading the kernel's index, choosing a data
    file name, writing the index, then the data -- with no lock
    (``numba.core.caching.IndexDataCacheFile.save``). Two processes saving two signatures of
    one kernel at once (`stickslip.precompile`'s parallel families, sweep workers on a cold
    cache) can lose one of them or point one signature at the other's code. Here each save
    holds an exclusive lock on one file in its cache directory (``numba-saves.lock``), so that
    the read, the choice and the writes are one step; loads need none (numba replaces each
    file whole). Where there are no POSIX locks (Windows) or the lock file cannot be opened,
    numba's own save runs."""
    try:
        import fcntl
    except ImportError:
        return False
    from numba.core import caching

    files = caching.IndexDataCacheFile
    if getattr(files.save, "_stickslip_locked", False):
        return True
    original = files.save

    @functools.wraps(original)
    def save(self, key, data):
        try:
            fh = open(os.path.join(self._cache_path, "numba-saves.lock"), "a")
        except OSError:
            return original(self, key, data)
        with fh:
            fcntl.flock(fh, fcntl.LOCK_EX)  # released when the file closes
            return original(self, key, data)

    save._stickslip_locked = True
    files.save = save
    return True


def configure() -> None:
    package_dir = os.path.dirname(os.path.abspath(__file__))
    d = cache_dir(package_dir)
    if d is not None:
        try:
            os.makedirs(d, mode=0o700, exist_ok=True)
        except OSError:
            return  # nothing writable: numba reports it
        os.environ["NUMBA_CACHE_DIR"] = d
        print(f"stickslip: note: the package directory is not writable; compiled kernels "
              f"are cached in {d}", file=sys.stderr)
    drop_stale(package_dir, os.environ.get("NUMBA_CACHE_DIR") or None)
