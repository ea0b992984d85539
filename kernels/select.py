"""A branch-free conditional for the lane loops.

``select(condition, if_true, if_false)`` is ``if_true if condition else if_false`` with
both values computed: one LLVM ``select`` instruction. A conditional expression is three
basic blocks in Numba's IR, and an inlined function's IR is copied block by block with
its whole variable scope each time (``numba.core.inline_closurecall.InlineWorker``), so
the lane loops' 150-odd conditionals made most of the compile time; LLVM turns
those blocks into the same ``select`` anyway.

Both values are computed, so where LLVM does not vectorize a loop (the hull's loop over
its corners runs a lane at a time) and one value is expensive and seldom wanted, a
branch that skips it is faster: there ``hull.hull_forces`` keeps a branch.
"""

from llvmlite import ir
from numba import types
from numba.extending import intrinsic


@intrinsic
def select(typingctx, condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false`` (numbers or booleans)."""
    result = typingctx.unify_types(types.unliteral(if_true), types.unliteral(if_false))
    if result is None or not isinstance(result, (types.Number, types.Boolean)):
        return None
    signature = result(condition, if_true, if_false)

    def codegen(context, builder, sig, args):
        condition_value, true_value, false_value = args
        condition_bit = context.cast(builder, condition_value, sig.args[0], types.boolean)
        true_value = context.cast(builder, true_value, sig.args[1], result)
        false_value = context.cast(builder, false_value, sig.args[2], result)
        return builder.select(condition_bit, true_value, false_value)
    return signature, codegen


@intrinsic
def kept(typingctx, value):
    """``value + 0.0``: the same value for any float but -0.0 (which becomes +0.0), as a
    result the backend cannot see as the value just read from where it is stored.

    ``W[i] = select(c, new, W[i])`` in a vectorized lane loop can compile to a masked
    store (LLVM's DAG combiner folds a store of a select of a load from the same place
    into one): vmaskmovpd on AVX2, which AMD's cores run microcoded, several times slower
    than a blend and a plain store. ``select(c, new, kept(W[i]))`` compiles to those;
    for a row that never holds -0.0 (times, counters, distances, codes) it stores the
    same bits.
    """
    if not isinstance(value, types.Float):
        return None

    def codegen(context, builder, sig, args):
        # an fadd without fast-math flags: LLVM may not fold x + 0.0 to x (no nsz)
        return builder.fadd(args[0], context.get_constant(sig.args[0], 0.0))
    return value(value), codegen


@intrinsic
def masked(typingctx, value, mask):
    """``value`` (float64) where ``mask`` (int64) has every bit set, +0.0 where it has
    none: the bits of both and-ed. With the mask read from memory LLVM does not know it
    is all or nothing, so it keeps the and (a vector and, in a loop that vectorizes)
    where it turns a selection into a branch."""
    if not (isinstance(value, types.Float) and value.bitwidth == 64 and isinstance(mask, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        i64 = ir.IntType(64)
        bits = builder.and_(builder.bitcast(args[0], i64), context.cast(builder, args[1], sig.args[1], types.int64))
        return builder.bitcast(bits, ir.DoubleType())
    return types.float64(value, mask), codegen


@intrinsic
def bits_of(typingctx, value):
    """The bits of a float64 as an int64 (a bitcast: no conversion)."""
    if not (isinstance(value, types.Float) and value.bitwidth == 64):
        return None

    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(value), codegen
