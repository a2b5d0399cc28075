"""Explicit SIMD code for the lanes kernel, written as LLVM IR through numba intrinsics.

Plain numba loops leave two things scalar or memory-bound here, because LLVM
cannot prove that the cost, row and query arrays do not alias: the lane-wise
DTW scan, and the per-dimension accumulation of the cell costs.  These
intrinsics emit ``<LANES x float>`` vector code directly.  They are inlined
into the jitted callers, so numba's cache keeps working.
"""

from __future__ import annotations

from dataclasses import dataclass

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from app.core.dtw.target import emit_mul_add, vector_bytes

#: Documents per batch, chosen for the CPU numba compiles for (:mod:`app.core.dtw.target`):
#: 8 float64 fill one AVX-512 register; LANES_BY_WIDTH gives the choice per register width.
LANES_BY_WIDTH = {64: 8, 32: 8, 16: 8}
LANES = LANES_BY_WIDTH[vector_bytes()]

#: Feature dimensions with fully unrolled cost code (the paper's features).
UNROLLED_DIMS = (10, 15)


def emit_per_dims(builder, dims, generic, unrolled, sizes=UNROLLED_DIMS):
    """Emit ``unrolled(size)`` under ``if dims == size`` for each of ``sizes``, else ``generic()``.

    Code generation helper for the intrinsics: ``dims`` is the LLVM integer
    value of the feature dimension; ``unrolled`` emits the code for one known
    size (loops on d unrolled, query values splatted once), ``generic`` the
    loop on any d.
    """
    if not sizes:
        generic()
        return
    is_size = builder.icmp_unsigned("==", dims, ir.Constant(dims.type, sizes[0]))
    with builder.if_else(is_size, likely=True) as (then, otherwise):
        with then:
            unrolled(sizes[0])
        with otherwise:
            emit_per_dims(builder, dims, generic, unrolled, sizes[1:])


@intrinsic
def scan_lanes(typingctx, cost, prev, cur, t0, t1):
    """``cur[t + LANES] = cost[t] + min(prev[t], prev[t + LANES], cur[t])`` for t in [t0, t1), step LANES.

    Written as explicit ``<LANES x float>`` vector code: LLVM will not vectorise
    this loop from plain numba code (it cannot rule out that ``cur`` aliases
    ``prev``), and the scalar loop is ~3x slower.  The running left neighbour
    stays in a register.
    """
    sig = types.void(cost, prev, cur, t0, t1)

    def codegen(context, builder, signature, args):
        cost_arr, prev_arr, cur_arr, start, stop = args
        elt = context.get_data_type(signature.args[0].dtype)
        vec_ptr = ir.VectorType(elt, LANES).as_pointer()
        align = elt.get_abi_size(context.target_data)
        data = [context.make_array(ty)(context, builder, arr).data
                for ty, arr in zip(signature.args[:3], (cost_arr, prev_arr, cur_arr))]
        cost_ptr, prev_ptr, cur_ptr = data
        step = ir.Constant(start.type, LANES)

        def load(ptr, index):
            return builder.load(builder.bitcast(builder.gep(ptr, [index]), vec_ptr), align=align)

        left = cgutils.alloca_once(builder, vec_ptr.pointee)
        builder.store(load(cur_ptr, start), left)
        with cgutils.for_range_slice(builder, start, stop, step, intp=start.type) as (t, _):
            above = builder.add(t, step)
            diag, up, here = load(prev_ptr, t), load(prev_ptr, above), builder.load(left)
            best = builder.select(builder.fcmp_ordered("<", diag, up), diag, up)
            best = builder.select(builder.fcmp_ordered("<", best, here), best, here)
            value = builder.fadd(load(cost_ptr, t), best)
            builder.store(value, builder.bitcast(builder.gep(cur_ptr, [above]), vec_ptr), align=align)
            builder.store(value, left)
        return context.get_dummy_value()

    return sig, codegen


@dataclass(frozen=True)
class Hoisted:
    """Query values splatted before the frame loop, callable like the per-frame loader."""

    values: list

    def __call__(self, k):
        return self.values[k.constant]


@intrinsic
def chunk_costs(typingctx, block, per_dim, qa, qb, c0, c1, cost_a, cost_b):
    """Costs of two query rows ``qa``, ``qb`` (d,) against frames ``[c0, c1)`` of a batch.

    ``cost_x[(j - c0) * LANES + lane] = ||q_x - block[:, j, lane]||``, with
    ``block`` the flattened ``(d, per_dim)`` batch.  Explicit vector code keeps
    the two accumulators in registers over the loop on d (numba's loops would
    read and write the cost arrays once per dimension), and each document
    vector is loaded once for both rows.
    """
    sig = types.void(block, per_dim, qa, qb, c0, c1, cost_a, cost_b)

    def codegen(context, builder, signature, args):
        block_arr, per_dim_v, qa_arr, qb_arr, start, stop, ca_arr, cb_arr = args
        tys = signature.args
        elt = context.get_data_type(tys[0].dtype)
        vec_t = ir.VectorType(elt, LANES)
        vec_ptr = vec_t.as_pointer()
        align = elt.get_abi_size(context.target_data)
        arrays = [context.make_array(tys[k])(context, builder, args[k]) for k in (0, 2, 3, 6, 7)]
        block_ptr, qa_ptr, qb_ptr, ca_ptr, cb_ptr = (arr.data for arr in arrays)
        dims = cgutils.unpack_tuple(builder, arrays[1].shape)[0]
        step = ir.Constant(start.type, LANES)
        zero_vec = ir.Constant(vec_t, [0.0] * LANES)
        suffix = f"v{LANES}f{elt.get_abi_size(context.target_data) * 8}"
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec_t, [vec_t]),
                                              f"llvm.sqrt.{suffix}")
        acc_a = cgutils.alloca_once(builder, vec_t)
        acc_b = cgutils.alloca_once(builder, vec_t)

        def splat(value):
            undef = ir.Constant(vec_t, ir.Undefined)
            first = builder.insert_element(undef, value, ir.Constant(ir.IntType(32), 0))
            return builder.shuffle_vector(first, undef, ir.Constant(ir.VectorType(ir.IntType(32), LANES),
                                                                     [0] * LANES))

        def frames(query_values):
            """The loop over frames; ``query_values(k)`` gives the splatted ``qa[k]``, ``qb[k]``."""
            one = ir.Constant(start.type, 1)
            with cgutils.for_range_slice(builder, start, stop, one, intp=start.type) as (j, _):
                builder.store(zero_vec, acc_a)
                builder.store(zero_vec, acc_b)
                frame = builder.mul(j, step)

                def accumulate(k):
                    offset = builder.add(builder.mul(k, per_dim_v), frame)
                    x = builder.load(builder.bitcast(builder.gep(block_ptr, [offset]), vec_ptr), align=align)
                    qa_k, qb_k = query_values(k)
                    da = builder.fsub(qa_k, x)
                    db = builder.fsub(qb_k, x)
                    builder.store(emit_mul_add(builder, da, da, builder.load(acc_a)), acc_a)
                    builder.store(emit_mul_add(builder, db, db, builder.load(acc_b)), acc_b)

                if isinstance(query_values, Hoisted):
                    for k in range(len(query_values.values)):
                        accumulate(ir.Constant(start.type, k))
                else:
                    with cgutils.for_range(builder, dims, intp=start.type) as loop:
                        accumulate(loop.index)
                out = builder.mul(builder.sub(j, start), step)
                for ptr, acc in ((ca_ptr, acc_a), (cb_ptr, acc_b)):
                    value = builder.call(sqrt, [builder.load(acc)])
                    builder.store(value, builder.bitcast(builder.gep(ptr, [out]), vec_ptr), align=align)

        def loaded(k):
            return (splat(builder.load(builder.gep(qa_ptr, [k]))), splat(builder.load(builder.gep(qb_ptr, [k]))))

        # For the paper's d = 10 and 15 the loop on d is unrolled and the query
        # values are splatted once, outside the frame loop (LLVM cannot hoist
        # the loads itself: the cost stores might alias the query).
        emit_per_dims(builder, dims, lambda: frames(loaded),
                      lambda size: frames(Hoisted([loaded(ir.Constant(start.type, k)) for k in range(size)])))
        return context.get_dummy_value()

    return sig, codegen
