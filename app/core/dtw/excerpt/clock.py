"""A cycle counter for numba kernels: where the time of an excerpt search goes, split inside the scan.

:func:`cycles` reads the processor's time-stamp counter (``llvm.readcyclecounter``:
``rdtsc`` on x86-64, a constant rate on every CPU with ``constant_tsc``) from
nopython code, about 20 ns a read; :func:`cycle_rate` converts counts to seconds.
The pruned scan reads it only when asked for a profile
(:func:`app.core.dtw.excerpt.scan.pruned_scan` with a :data:`PROFILE_SLOTS` stats
array), so an ordinary search pays one predictable branch per block.
"""

from __future__ import annotations

import time
from functools import cache

from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic

#: Entries of a scan's ``stats`` array that asks for a profile: cells, blocks visited, blocks skipped, then the
#: cycles of the coarse bound (:func:`app.core.dtw.excerpt.bound.tails`), the fine one's segments
#: (:func:`app.core.dtw.excerpt.tail.fine_segment`), the rows' tails, the block kernel, the rows' state, the
#: ends' emission and the tau updates (:data:`PHASES`).
PROFILE_SLOTS = 10
PHASES = ("bound", "fine", "tails", "kernel", "state", "emit", "tau")


@intrinsic
def cycles(typingctx):
    """The time-stamp counter (int64 cycles; :func:`cycle_rate` per second)."""
    def codegen(context, builder, signature, args):
        read = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(64), []),
                                              "llvm.readcyclecounter")
        return builder.call(read, [])

    return types.int64(), codegen


@njit(cache=True)
def _now():
    return cycles()


@cache
def cycle_rate() -> float:
    """Counter cycles per second, measured once against ``time.perf_counter`` over 50 ms."""
    _now()
    c0, t0 = _now(), time.perf_counter()
    time.sleep(0.05)
    return (_now() - c0) / (time.perf_counter() - t0)
