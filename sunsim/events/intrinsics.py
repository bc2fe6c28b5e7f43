"""LLVM intrinsics for the numba kernels: a cache-line prefetch and a bit scan.

:func:`prefetch` is a hint only: it starts loading the cache line holding an array element and
changes no value, so a kernel computes the same results with or without it.
:func:`sunsim.events.fast.process_step` uses it to fetch the state records of the next segment's
candidates while it updates the current segment's pixels (each record read is otherwise a miss to
main memory). :func:`lowest_bit` lets the kernel visit a segment's candidates from a 64-bit mask
(one instruction per candidate) instead of testing each of its 64 pixels with a branch that the
processor mispredicts about twice per candidate.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["lowest_bit", "prefetch"]


@intrinsic
def prefetch(typingctx, arr, idx):
    """prefetch(arr, i): start loading the cache line of ``arr[i]`` (1-D array, i in range; read
    access, kept in all cache levels). Compiles to one prefetch instruction; returns nothing."""
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and isinstance(idx, types.Integer)):
        return None
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        i = context.cast(builder, args[1], signature.args[1], types.intp)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [i], wraparound=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])  # read, high locality, data
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def lowest_bit(typingctx, mask):
    """lowest_bit(m): the index (int64, 0–63) of the lowest set bit of the uint64 ``m``, which must
    not be 0 (the result is then undefined). Compiles to one ``tzcnt``/``bsf``."""
    if not (isinstance(mask, types.Integer) and mask.bitwidth == 64 and not mask.signed):
        return None
    sig = types.int64(mask)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i64, [i64, ir.IntType(1)]), "llvm.cttz.i64")
        return builder.call(fn, [args[0], ir.IntType(1)(1)])  # zero input: poison (never passed)

    return sig, codegen
