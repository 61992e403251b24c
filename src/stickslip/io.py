"""Atomic output: write to a temporary file beside the target, rename into place on success."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from .errors import ModelError


def check_writable(path, argument: str = "out") -> Path:
    """Fail early (before any computation) if ``path`` cannot be written."""
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if p.is_dir():
        raise ModelError(f"`{argument}` ({str(path)!r}) is a directory: give a file path.")
    if not parent.is_dir():
        raise ModelError(
            f"`{argument}` ({str(path)!r}): the directory {str(parent)!r} does not exist; create it first."
        )
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ModelError(f"`{argument}` ({str(path)!r}) is not writable: choose another path.")
    return p


@contextlib.contextmanager
def atomic_write(path):
    """Yield a temporary path; on success rename it to ``path``, on failure remove it.

    The file gets the permissions a plain ``open(path, "w")`` would give (0666 less the
    umask), not mkstemp's private 0600."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent or ".")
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
