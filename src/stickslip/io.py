"""Atomic output: write to a temporary file beside the target, rename into place on success.

* A path through a symbolic link writes the link's target (the link stays a link).
* A path that names something other than a regular file -- a device such as ``/dev/null`` or
  ``/dev/stdout``, a FIFO -- is written directly (nothing is renamed over it).
* A directory, a path ending in ``/``, or a missing parent directory is an error naming the
  path, before anything is written.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

from .errors import ModelError


def _special(p: Path) -> bool:
    """Whether ``p`` exists and is not a regular file or a directory (a device, a FIFO)."""
    try:
        mode = os.stat(p).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def check_writable(path, argument: str = "out") -> Path:
    """Fail early (before any computation) if ``path`` cannot be written as a file."""
    text = os.fspath(path)
    if text.endswith(("/", os.sep)):
        raise ModelError(f"`{argument}` ({text!r}) ends with a path separator, so it names a "
                         "directory: give a file path.")
    p = Path(os.path.realpath(text))  # through symbolic links: the file that is written
    if p.is_dir():
        raise ModelError(f"`{argument}` ({text!r}) is a directory: give a file path.")
    if _special(p):
        if not os.access(p, os.W_OK):
            raise ModelError(f"`{argument}` ({text!r}) is not writable: choose another path.")
        return p
    parent = p.parent
    if not parent.is_dir():
        raise ModelError(f"`{argument}` ({text!r}): the directory {str(parent)!r} does not "
                         "exist; create it first.")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ModelError(f"`{argument}` ({text!r}) is not writable: choose another path.")
    return p


def check_distinct(**paths) -> None:
    """Two outputs of one command must not be the same file (one would be lost)."""
    seen = {}
    for flag, path in paths.items():
        if path is None:
            continue
        real = os.path.realpath(os.fspath(path))
        if real in seen and not _special(Path(real)):
            raise ModelError(f"`{seen[real]}` and `{flag}` name the same file ({os.fspath(path)!r}):"
                             " one would overwrite the other; give two paths.")
        seen[real] = flag


@contextlib.contextmanager
def atomic_write(path):
    """Yield a temporary path; on success rename it to ``path``, on failure remove it.

    The file gets the permissions a plain ``open(path, "w")`` would give (0666 less the
    umask), not mkstemp's private 0600. See the module docstring for links and devices."""
    p = Path(os.path.realpath(os.fspath(path)))
    if _special(p):
        yield str(p)  # a device or FIFO: written in place, never replaced
        return
    if not p.parent.is_dir():
        raise FileNotFoundError(2, f"the directory {str(p.parent)!r} does not exist", str(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (`atomic_write`)."""
    with atomic_write(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def write_json(path, obj) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    import json

    write_text(path, json.dumps(obj, indent=2))


def output_dir(out, argument: str = "out") -> Path:
    """The output directory ``out``, created if missing; a file there or a directory that
    cannot be written is a `ModelError` naming ``argument``."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ModelError(f"`{argument}` ({str(out)!r}) is a file: give a directory.")
    p.mkdir(parents=True, exist_ok=True)
    if not os.access(p, os.W_OK):
        raise ModelError(f"`{argument}` ({str(out)!r}) is not writable: choose another "
                         "directory.")
    return p
