"""Faster ``inline="always"`` in numba: a callee's scope copied once per inlining, not per block.

numba inlines a callee by deep-copying its IR block by block
(``numba.core.inline_closurecall.InlineWorker.inline_ir``, twice per call site). Every block's
variables point at the function's one scope, which holds all of its variables, and each
``copy.deepcopy(block)`` starts from an empty memo: so each block copies the whole scope
again, and a copy of B blocks costs B times the function's variables (numba issue #8989 is about
the same copies). The kernels inline deep trees of small functions into large ones, and these
copies were the largest single cost of their compile.

`install` lets the blocks of one copy share one memo -- what ``copy.deepcopy`` of the whole
block dictionary would do. Each block, statement and variable is still copied once, afresh for
every copy; the scope is copied once per copy instead of once per block. The inlined IR, and so
the compiled code, is the same (``tests/test_inline_copies.py`` compiles nested inlined kernels
with and without it: the same LLVM IR; 19 of the tanh family's 20 cached object codes were
byte-identical with and without it, the 20th differs between two compiles without it too);
only the compile is faster (the RK families: 173 s -> 117 s in the parallel precompile). The
memo lives for one ``inline_ir`` call only, and starts afresh when a block of another scope
comes (the second copy, of the first), or a block -- or a shallow copy of one -- it has
already copied.

It is installed only over the numba code it was written for (the copy loop is checked in
``inline_ir``'s source); any other numba keeps its own behaviour. ``STICKSLIP_INLINE_COPIES=0``
turns it off.
"""

from __future__ import annotations

import copy
import functools
import inspect
import os

#: the statement of numba's ``inline_ir`` this module changes the meaning of
COPY_LOOP = "new_block = copy.deepcopy(the_ir.blocks[block_label])"


class _BlockCopies:
    """The ``copy`` module as ``inline_closurecall`` sees it: while an ``inline_ir`` runs,
    the blocks of one scope share a memo; everything else is `copy`'s own."""

    def __init__(self, block_type):
        self.block_type = block_type
        self.scope = None
        self.memo: dict | None = None  # None: no inlining runs

    def start(self):
        self.scope, self.memo = None, {}

    def stop(self):
        self.scope, self.memo = None, None

    def deepcopy(self, x, memo=None):
        if self.memo is not None and memo is None and isinstance(x, self.block_type):
            # afresh for another scope, or for a block (or a shallow copy of one, sharing its
            # statements) this memo has already copied
            if x.scope is not self.scope or id(x.body[0] if x.body else x) in self.memo:
                self.scope, self.memo = x.scope, {}
            return copy.deepcopy(x, self.memo)
        return copy.deepcopy(x, memo)

    def __getattr__(self, name):
        return getattr(copy, name)


def install(environ=os.environ) -> bool:
    """Install the shared-memo block copies into numba's inliner; whether they are in place."""
    from numba.core import inline_closurecall as icc
    from numba.core import ir

    worker = icc.InlineWorker
    if getattr(worker.inline_ir, "_stickslip_copies", False):
        return True
    if environ.get("STICKSLIP_INLINE_COPIES", "1") == "0" or icc.copy is not copy:
        return False
    try:
        if COPY_LOOP not in inspect.getsource(worker.inline_ir):
            return False
    except (OSError, TypeError):
        return False
    copies = _BlockCopies(ir.Block)
    original = worker.inline_ir

    @functools.wraps(original)  # (sets ``__wrapped__``: numba's own, to undo it)
    def inline_ir(self, *args, **kwargs):
        copies.start()
        try:
            return original(self, *args, **kwargs)
        finally:
            copies.stop()

    inline_ir._stickslip_copies = True
    icc.copy = copies
    worker.inline_ir = inline_ir
    return True


def installed() -> bool:
    """Whether numba's inliner copies blocks with a shared memo in this process."""
    from numba.core import inline_closurecall as icc

    return bool(getattr(icc.InlineWorker.inline_ir, "_stickslip_copies", False))
