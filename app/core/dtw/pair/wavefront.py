"""One pair of sequences in SIMD lanes: eight query rows at once, along a wavefront.

The row-by-row pair kernel is bound by its dependent ``min``/``add`` chain
(~5 cycles per cell).  Here lane ``s`` of an ``<8 x float>`` vector holds
query row ``i0 + top - s`` of a block of up to eight rows, and at step ``t``
it computes column ``j = t - 7 + s``: the rows are skewed by one column per
lane, so every cell a lane needs was computed one or two steps earlier by
itself (left) or by the lane above (up: previous step, diagonal: the step
before).  One step of the block is then

    up_t = (V_{t-1} shifted by one lane, the row above the block entering the top lane)
    V_t  = cost_t + min(min(up_{t-1}, V_{t-1}), up_t)

eight independent cells per vector operation; the chain per step (a lane
shift, a ``min``, an ``add``) is shorter than the throughput cost of the eight
cells (dominated by ``vsqrtpd``).  The cell costs are the same operations in
the same order as :func:`app.core.dtw.pair.kernels._two_row_costs` (``fsub``,
multiply-add over the dimensions from zero under the one rule of
:mod:`app.core.dtw.codegen.target`, ``sqrt``), so results are bit-for-bit
those of the row kernels.  Cells outside a lane's band (and the lanes of a
partial last block) cost ``inf``, exactly the recurrence's boundary.

Written as LLVM IR through a numba intrinsic, as :mod:`app.core.dtw.codegen.simd`
explains; the dimension loop is unrolled for the paper's d = 10 and 15.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from app.core.dtw.codegen.simd import emit_per_dims
from app.core.dtw.codegen.target import emit_mul_add

#: Rows per block (one per SIMD lane).
WAVE = 8

#: Leading padding of the row buffers: column ``j`` of a row lives at ``OFFSET + j``.
OFFSET = 8


@intrinsic
def wave_block(typingctx, doc, stride, qblock, prev, nxt, t0, t1, full0, full1, first, last, top, row_min):
    """Steps ``[t0, t1)`` of one block of rows.

    ``doc``: the document padded, ``doc[k * stride + 8 + j]`` = dimension ``k``
    of frame ``j`` (zeros around).  ``qblock[k * 8 + s]``: dimension ``k`` of
    lane ``s``'s query row.  ``prev``/``nxt``: the row above the block (read)
    and the block's last row (lane 0, written), column ``j`` at ``OFFSET + j``.
    Lane ``s`` is inside its band for steps ``first[s] <= t <= last[s]`` (int64);
    ``top`` is the lane of the block's first row.  ``row_min[s]`` receives the
    minimum of lane ``s``'s cells.  Steps ``[full0, full1)`` (``t0 <= full0 <=
    full1 <= t1``) must have every lane inside its band and ``top = 7``: they
    run without the masking (about a fifth of the work of a step).
    """
    sig = types.void(doc, stride, qblock, prev, nxt, t0, t1, full0, full1, first, last, top, row_min)

    def codegen(context, builder, signature, args):
        tys = signature.args
        arrays = {k: context.make_array(tys[k])(context, builder, args[k]) for k in (0, 2, 3, 4, 9, 10, 12)}
        doc_ptr, q_ptr, prev_ptr, nxt_ptr, first_ptr, last_ptr, min_ptr = (
            arrays[k].data for k in (0, 2, 3, 4, 9, 10, 12))
        stride_v, start, stop, full0, full1, top_v = args[1], args[5], args[6], args[7], args[8], args[11]
        idx_t = start.type
        elt = context.get_data_type(tys[0].dtype)
        width = elt.get_abi_size(context.target_data)
        vec_t = ir.VectorType(elt, WAVE)
        vec_ptr = vec_t.as_pointer()
        i64 = ir.IntType(64)
        ivec_t = ir.VectorType(i64, WAVE)
        i32 = ir.IntType(32)
        inf_vec = ir.Constant(vec_t, [float("inf")] * WAVE)
        zero_vec = ir.Constant(vec_t, [0.0] * WAVE)
        suffix = f"v{WAVE}f{width * 8}"
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec_t, [vec_t]), f"llvm.sqrt.{suffix}")
        dims = builder.udiv(cgutils.unpack_tuple(builder, arrays[2].shape)[0], ir.Constant(idx_t, WAVE))

        def const(value):
            return ir.Constant(idx_t, value)

        def vload(ptr, index, ty=vec_ptr, align=width):
            return builder.load(builder.bitcast(builder.gep(ptr, [index]), ty), align=align)

        def splat(value, ty):
            undef = ir.Constant(ty, ir.Undefined)
            first_el = builder.insert_element(undef, value, ir.Constant(i32, 0))
            return builder.shuffle_vector(first_el, undef, ir.Constant(ir.VectorType(i32, WAVE), [0] * WAVE))

        def vmin(x, y):
            return builder.select(builder.fcmp_ordered("<", x, y), x, y)

        first_v = vload(first_ptr, const(0), ivec_t.as_pointer(), 8)
        last_v = vload(last_ptr, const(0), ivec_t.as_pointer(), 8)
        lanes = ir.Constant(ivec_t, list(range(WAVE)))
        is_top = builder.icmp_signed("==", lanes, splat(top_v, ivec_t))
        # the top lane at step t reads the row above at column t - 7 + top
        above_base = builder.gep(prev_ptr, [builder.add(const(OFFSET - (WAVE - 1)), top_v)])
        shift = ir.Constant(ir.VectorType(i32, WAVE), list(range(1, WAVE)) + [WAVE])

        state_v = cgutils.alloca_once_value(builder, inf_vec)
        above0 = splat(builder.load(builder.gep(above_base, [builder.sub(start, const(1))])), vec_t)
        state_up = cgutils.alloca_once_value(builder, builder.select(is_top, above0, inf_vec))
        state_min = cgutils.alloca_once_value(builder, inf_vec)

        def steps(query_values, lo, hi, masked):
            with cgutils.for_range_slice(builder, lo, hi, const(1), intp=idx_t) as (t, _):
                frame = builder.add(t, const(1))  # doc offset of column t - 7

                def diff(k, acc):
                    x = vload(doc_ptr, builder.add(builder.mul(k, stride_v), frame))
                    qk = query_values[k.constant] if isinstance(query_values, list) else query_values(k)
                    dk = builder.fsub(qk, x)
                    return emit_mul_add(builder, dk, dk, acc)

                if isinstance(query_values, list):
                    acc = zero_vec
                    for k in range(len(query_values)):
                        acc = diff(const(k), acc)
                else:
                    acc_slot = cgutils.alloca_once_value(builder, zero_vec)
                    with cgutils.for_range(builder, dims, intp=idx_t) as loop:
                        builder.store(diff(loop.index, builder.load(acc_slot)), acc_slot)
                    acc = builder.load(acc_slot)
                cost = builder.call(sqrt, [acc])
                if masked:
                    tv = splat(t, ivec_t)
                    inside = builder.and_(builder.icmp_signed(">=", tv, first_v),
                                          builder.icmp_signed("<=", tv, last_v))
                    cost = builder.select(inside, cost, inf_vec)
                v_prev = builder.load(state_v)
                diag = builder.load(state_up)
                above = splat(builder.load(builder.gep(above_base, [t])), vec_t)
                up = builder.shuffle_vector(v_prev, above, shift)
                if masked:  # else top = 7, where the shuffle already put ``above``
                    up = builder.select(is_top, above, up)
                value = builder.fadd(cost, vmin(vmin(diag, v_prev), up))
                builder.store(value, state_v)
                builder.store(up, state_up)
                builder.store(vmin(builder.load(state_min), value), state_min)
                out = builder.gep(nxt_ptr, [builder.sub(t, const(WAVE - 1 - OFFSET))])
                builder.store(builder.extract_element(value, ir.Constant(i32, 0)), out)

        def loaded(k):
            return vload(q_ptr, builder.mul(k, const(WAVE)))

        def all_steps(query_values):
            steps(query_values, start, full0, True)
            steps(query_values, full0, full1, False)
            steps(query_values, full1, stop, True)

        emit_per_dims(builder, dims, lambda: all_steps(loaded),
                      lambda size: all_steps([loaded(const(k)) for k in range(size)]))
        builder.store(builder.load(state_min), builder.bitcast(min_ptr, vec_ptr), align=width)
        return context.get_dummy_value()

    return sig, codegen
