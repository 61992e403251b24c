"""`stickslip._inline_copies`: numba's inliner copies a callee's blocks with one shared memo --
the same IR, so the same machine code, in less time."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
import textwrap

import pytest
from numba.core import inline_closurecall as icc
from numba.core import ir

from stickslip import _inline_copies

# nested inline="always" callees with loops and branches, each inlined at several sites
KERNEL = textwrap.dedent("""
    import hashlib, numpy as np
    import stickslip
    from stickslip import _inline_copies
    from numba import njit

    @njit(inline="always")
    def leaf(a, i):
        s = 0.0
        for k in range(i):
            s += a[k] * k if k % 2 else -a[k]
        return s

    @njit(inline="always")
    def mid(a, i):
        return leaf(a, i) + 2.0 * leaf(a, i + 1)

    @njit
    def top(a):
        t = 0.0
        for i in range(a.size - 2):
            t += mid(a, i) - mid(a, i // 2)
        return t

    a = np.linspace(0.0, 1.0, 50)
    value = top(a)
    llvm = top.inspect_llvm(top.signatures[0])
    print(_inline_copies.installed(), repr(value), hashlib.sha256(llvm.encode()).hexdigest())
""")


def _run(tmp_path, copies):
    env = dict(os.environ, STICKSLIP_INLINE_COPIES=copies, NUMBA_CACHE_DIR=str(tmp_path))
    p = subprocess.run([sys.executable, "-c", KERNEL], env=env, capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    out = p.stdout.split()
    return out[0] == "True", float(out[1]), out[2]


@pytest.mark.skipif(os.environ.get("STICKSLIP_INLINE_COPIES") == "0",
                    reason="turned off by STICKSLIP_INLINE_COPIES=0")
@pytest.mark.skipif(_inline_copies.COPY_LOOP not in inspect.getsource(icc.InlineWorker.inline_ir)
                    and not _inline_copies.installed(),
                    reason="this numba's inliner copies its blocks differently")
def test_the_same_code_compiles_with_and_without_the_shared_copies(tmp_path):
    assert _inline_copies.installed()  # the package installs them at import
    on = _run(tmp_path / "on", "1")
    off = _run(tmp_path / "off", "0")
    assert on[0] and not off[0]
    # the same value and the same LLVM IR, name for name
    assert on[1] == off[1]
    assert on[2] == off[2]
    # and the value is the loop's (written out in Python)
    a = [i / 49 for i in range(50)]

    def leaf(i):
        return sum(a[k] * k if k % 2 else -a[k] for k in range(i))

    want = sum(leaf(i) + 2.0 * leaf(i + 1) - (leaf(i // 2) + 2.0 * leaf(i // 2 + 1))
               for i in range(48))
    assert on[1] == pytest.approx(want, rel=1e-12)


def test_one_copy_shares_one_scope_and_every_copy_is_fresh():
    scope = ir.Scope(None, ir.Loc("f", 1))
    loc = ir.Loc("f", 2)
    blocks = []
    for k in range(3):
        b = ir.Block(scope, loc)
        b.append(ir.Assign(ir.Const(k, loc), scope.define(f"x{k}", loc), loc))
        blocks.append(b)
    copies = _inline_copies._BlockCopies(ir.Block)
    copies.start()
    first = [copies.deepcopy(b) for b in blocks]
    # the blocks of one copy share one copy of their scope (not one scope copy per block)
    assert len({id(b.scope) for b in first}) == 1 and first[0].scope is not scope
    assert [b.body[0].target.name for b in first] == ["x0", "x1", "x2"]
    # copying the same blocks again gives new objects, never the first copy's
    again = [copies.deepcopy(b) for b in blocks]
    assert all(a is not b and a.body[0] is not b.body[0] for a, b in zip(first, again))
    assert again[0].scope is not first[0].scope
    # so does a shallow copy of a block already copied (same scope, same statements)
    shallow = copies.deepcopy(blocks[0].copy())
    assert shallow.body[0] is not first[0].body[0] and shallow.body[0] is not again[0].body[0]
    # a copy of the copy (another scope) starts afresh too
    second = [copies.deepcopy(b) for b in first]
    assert second[0].scope is not first[0].scope
    copies.stop()
    # outside an inlining, `copy.deepcopy`'s own behaviour: one memo per call
    plain = [copies.deepcopy(b) for b in blocks]
    assert plain[0].scope is not plain[1].scope


def test_off_switch_and_foreign_code_leave_numba_alone(monkeypatch):
    # numba's own inliner, as before the package's import: the switch keeps it, else installed
    own = getattr(icc.InlineWorker.inline_ir, "__wrapped__", icc.InlineWorker.inline_ir)
    monkeypatch.setattr(icc.InlineWorker, "inline_ir", own)
    monkeypatch.setattr(icc, "copy", __import__("copy"))
    assert _inline_copies.install({"STICKSLIP_INLINE_COPIES": "0"}) is False
    assert not _inline_copies.installed() and icc.InlineWorker.inline_ir is own
    assert _inline_copies.install({}) is True and _inline_copies.installed()
    assert _inline_copies.install({}) is True  # once only
    assert icc.InlineWorker.inline_ir.__wrapped__ is own
    # a numba whose inline_ir does not contain the copy loop is not touched
    monkeypatch.setattr(icc.InlineWorker, "inline_ir", lambda self, *a, **k: None)
    monkeypatch.setattr(icc, "copy", __import__("copy"))
    assert _inline_copies.install({}) is False
    assert _inline_copies.install({"STICKSLIP_INLINE_COPIES": "0"}) is False
