"""Waiting for a condition in tests that drive other processes."""

from __future__ import annotations

import time


def wait_for(cond, timeout=120.0, poll=0.02) -> bool:
    """True once ``cond()`` holds, False after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(poll)
    return False
