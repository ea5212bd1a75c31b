"""A spin barrier for nogil numba kernels that split one state's rows between threads (`fused`).

numba has no CPU atomics, so three LLVM operations are emitted directly: an atomic fetch-add
(acq_rel), an atomic acquire load and a CPU spin hint (`pause` on x86, nothing elsewhere). The
barrier is a monotonic arrival counter: the n-th barrier of a team of T threads is passed once
the counter reaches n * T, so it never needs resetting. A waiting thread spins with the hint
for `SPIN_BEFORE_YIELD` rounds, then calls `sched_yield` on every round, so that a team that
shares cores with other work (oversubscription) still makes progress; on Windows, where there is
no `sched_yield`, no yield is emitted and callers use one thread per state (`backends`).

sync layout: int64 array, sync[0] the arrival counter, sync[ABORT] nonzero tells every waiting
thread to give up (a team member failed to start); the barrier then returns False.
"""

from __future__ import annotations

import platform
import sys

import llvmlite.ir as ir
import numba as nb
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["ABORT", "SYNC_SIZE", "SPIN_BEFORE_YIELD", "CAN_YIELD", "barrier"]

ABORT = 8  # a separate cache line from the counter
SYNC_SIZE = 16
SPIN_BEFORE_YIELD = 2000
CAN_YIELD = not sys.platform.startswith("win")
_X86 = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686")


@intrinsic
def _fetch_add_one(typingctx, ary):
    """sync[0] += 1 atomically (acq_rel); returns the old value."""
    sig = types.int64(ary)

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        return builder.atomic_rmw("add", data, context.get_constant(types.int64, 1), "acq_rel")

    return sig, codegen


@intrinsic
def _load_acquire(typingctx, ary, index):
    """sync[index] with acquire ordering: the writes before the matching release are visible."""
    sig = types.int64(ary, types.intp)

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        return builder.load_atomic(builder.gep(data, [args[1]]), "acquire", 8)

    return sig, codegen


@intrinsic
def _relax(typingctx, yield_now):
    """A spin-wait hint; with yield_now true also sched_yield (where there is one)."""
    sig = types.void(types.boolean)

    def codegen(context, builder, signature, args):
        if _X86:
            pause = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), []),
                                                   "llvm.x86.sse2.pause")
            builder.call(pause, [])
        if CAN_YIELD:
            with builder.if_then(args[0]):
                sched_yield = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.IntType(32), []),
                                                             "sched_yield")
                builder.call(sched_yield, [])
        return context.get_dummy_value()

    return sig, codegen


@nb.njit(nogil=True, cache=True)
def barrier(sync, target):
    """Arrive, then wait until sync[0] >= target (the n-th barrier of T threads: n * T).
    Returns False when sync[ABORT] was set while waiting."""
    _fetch_add_one(sync)
    rounds = 0
    while _load_acquire(sync, 0) < target:
        if _load_acquire(sync, ABORT) != 0:
            return False
        rounds += 1
        _relax(rounds > SPIN_BEFORE_YIELD)
    return True
