"""One block of eight document frames of slope-limited subsequence DTW, as explicit SIMD code.

The recurrence (:mod:`app.core.dtw.excerpt.scan`) has no chain along a row:
``D(i, j) = c + E(i-1, j-1)`` and ``E(i, j) = c + min(E(i-1, j-1), D(i-1, j),
D(i, j-1))`` read only the row above and ``D`` of the row itself, which needs
only the row above.  So eight neighbouring columns of one row are one
``<8 x double>`` step, and the recurrence runs down the rows of a block of eight
columns with the block's document frames held in registers (for the paper's
d = 10 and 15, one vector per dimension, loaded once per block).

:func:`block_rows` is a numba intrinsic (inlined, so numba's cache works):
LLVM would not vectorise this from numba loops (it cannot prove the state
arrays do not alias).  Cell costs use the operations of every other kernel in
their order (:func:`app.core.dtw.codegen.target.mul_add`, then ``sqrt``), so values are
bit-for-bit those of :func:`app.core.dtw.pair.reference.slope_subsequence`.
Written here because no library has it.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from app.core.dtw.codegen.simd import emit_per_dims
from app.core.dtw.codegen.target import emit_mul_add

#: Document frames per block: one AVX-512 register of doubles (two on AVX2, four on SSE2/NEON).
WIDTH = 8


@intrinsic
def block_rows(typingctx, ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start):
    """Rows ``[r0, r1)`` of the block of columns ``[j0, j0 + 8)``; returns the row after the last one computed.

    Parameters (numba types)
    ----------
    ct : float64[:, ::1] (d, stride)
        The document transposed and padded (``stride >= j0 + 8``); frames ``>= m`` cost ``inf``.
    q : float64[:, ::1] (n, d)
    thr : float64
    tail : float64[::1] (n,)
        A cell of row ``i`` whose value exceeds ``thr - tail[i]`` is set to ``inf`` (pruned).
    last : float64[:, ::1] (2, n)
        ``E`` and ``D`` of the column left of the block per row, replaced by the block's last column.
    starts : int64[:, ::1] (2, n)
        The matching starts, replaced likewise.
    out_cost, out_start : float64[::1] (8,), int64[::1] (8,)
        ``E`` and its starts of row ``n - 1`` when it is computed.
    alive_below : int64
        Rows ``>= alive_below`` have nothing alive on the left: the loop stops at the first row
        at or past it where the whole block is ``inf``.
    """
    sig = types.int64(ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start)

    def codegen(context, builder, signature, args):
        j0_v, m_v, r0_v, r1_v, below_v, thr_v = (args[k] for k in (1, 2, 4, 5, 6, 7))
        tys = signature.args
        arrays = {name: context.make_array(tys[k])(context, builder, args[k])
                  for name, k in (("ct", 0), ("q", 3), ("tail", 8), ("last", 9), ("starts", 10), ("oc", 11),
                                  ("os", 12))}
        f64, i64, i32 = ir.DoubleType(), ir.IntType(64), ir.IntType(32)
        vf, vi = ir.VectorType(f64, WIDTH), ir.VectorType(i64, WIDTH)
        ct_ptr, q_ptr = arrays["ct"].data, arrays["q"].data
        tail_ptr, last_ptr, starts_ptr = arrays["tail"].data, arrays["last"].data, arrays["starts"].data
        dims, stride = cgutils.unpack_tuple(builder, arrays["ct"].shape)
        n = cgutils.unpack_tuple(builder, arrays["q"].shape)[0]
        inf_s = ir.Constant(f64, float("inf"))
        inf_v = ir.Constant(vf, [float("inf")] * WIDTH)
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vf, [vf]), "llvm.sqrt.v8f64")
        iota = ir.Constant(vi, list(range(WIDTH)))
        lane0 = ir.Constant(i32, 0)

        def splat(value, vec_t):
            first = builder.insert_element(ir.Constant(vec_t, ir.Undefined), value, lane0)
            return builder.shuffle_vector(first, ir.Constant(vec_t, ir.Undefined),
                                          ir.Constant(ir.VectorType(i32, WIDTH), [0] * WIDTH))

        def shift_in(vec, scalar):
            """``[scalar, vec[0], ..., vec[6]]``: the column left of each lane."""
            other = builder.insert_element(ir.Constant(vec.type, ir.Undefined), scalar, lane0)
            return builder.shuffle_vector(vec, other, ir.Constant(ir.VectorType(i32, WIDTH),
                                                                  [WIDTH] + list(range(WIDTH - 1))))

        def load_vec(ptr, index, vec_t):
            return builder.load(builder.bitcast(builder.gep(ptr, [index]), vec_t.as_pointer()), align=8)

        def store_vec(value, ptr, index):
            builder.store(value, builder.bitcast(builder.gep(ptr, [index]), value.type.as_pointer()), align=8)

        def scalar(ptr, index):
            return builder.gep(ptr, [index])

        valid = builder.icmp_signed("<", builder.add(splat(j0_v, vi), iota), splat(m_v, vi))
        columns = builder.add(splat(j0_v, vi), iota)
        # loop state, promoted to registers by LLVM
        state = {name: cgutils.alloca_once(builder, ty) for name, ty in
                 (("E", vf), ("D", vf), ("SE", vi), ("SD", vi), ("oldE", f64), ("oldSE", i64), ("i", i64),
                  ("stop", i64))}
        builder.store(inf_v, state["E"])
        builder.store(inf_v, state["D"])
        builder.store(ir.Constant(vi, [0] * WIDTH), state["SE"])
        builder.store(ir.Constant(vi, [0] * WIDTH), state["SD"])
        one = ir.Constant(i64, 1)
        prev_row = builder.sub(r0_v, one)
        has_prev = builder.icmp_signed(">=", prev_row, ir.Constant(i64, 0))
        safe_prev = builder.select(has_prev, prev_row, ir.Constant(i64, 0))
        builder.store(builder.select(has_prev, builder.load(scalar(last_ptr, safe_prev)), inf_s), state["oldE"])
        builder.store(builder.load(scalar(starts_ptr, safe_prev)), state["oldSE"])
        builder.store(r0_v, state["i"])
        builder.store(r1_v, state["stop"])

        def body(squares):
            """The row loop; ``squares(row)`` emits the block's summed squares for query row offset ``row``."""
            loop = builder.append_basic_block("rows")
            work = builder.append_basic_block("row")
            done = builder.append_basic_block("rows_done")
            builder.branch(loop)
            builder.position_at_end(loop)
            i = builder.load(state["i"])
            builder.cbranch(builder.icmp_signed("<", i, r1_v), work, done)
            builder.position_at_end(work)
            cost = builder.select(valid, builder.call(sqrt, [squares(builder.mul(i, dims))]), inf_v)
            is_first = builder.icmp_signed("==", i, ir.Constant(i64, 0))
            # rows > 0: the recurrence; row 0: a match starts here
            old_e, old_se = builder.load(state["oldE"]), builder.load(state["oldSE"])
            diag = shift_in(builder.load(state["E"]), old_e)
            s_diag = shift_in(builder.load(state["SE"]), old_se)
            d_new = builder.fadd(cost, diag)
            left = shift_in(d_new, builder.load(scalar(last_ptr, builder.add(n, i))))
            s_left = shift_in(s_diag, builder.load(scalar(starts_ptr, builder.add(n, i))))
            up, s_up = builder.load(state["D"]), builder.load(state["SD"])
            take_diag = builder.and_(builder.fcmp_ordered("<=", diag, up), builder.fcmp_ordered("<=", diag, left))
            take_up = builder.fcmp_ordered("<=", up, left)
            best = builder.select(take_diag, diag, builder.select(take_up, up, left))
            s_best = builder.select(take_diag, s_diag, builder.select(take_up, s_up, s_left))
            e_new = builder.fadd(cost, best)
            d_new = builder.select(is_first, cost, d_new)
            e_new = builder.select(is_first, cost, e_new)
            s_d = builder.select(is_first, columns, s_diag)
            s_e = builder.select(is_first, columns, s_best)
            limit = splat(builder.fsub(thr_v, builder.load(scalar(tail_ptr, i))), vf)
            e_new = builder.select(builder.fcmp_ordered("<=", e_new, limit), e_new, inf_v)
            d_new = builder.select(builder.fcmp_ordered("<=", d_new, limit), d_new, inf_v)
            # the left column of row i is read by row i + 1 (diagonal): keep it before it is replaced
            builder.store(builder.load(scalar(last_ptr, i)), state["oldE"])
            builder.store(builder.load(scalar(starts_ptr, i)), state["oldSE"])
            last_lane = ir.Constant(i32, WIDTH - 1)
            for base, e_val, d_val in ((last_ptr, e_new, d_new), (starts_ptr, s_e, s_d)):
                builder.store(builder.extract_element(e_val, last_lane), scalar(base, i))
                builder.store(builder.extract_element(d_val, last_lane), scalar(base, builder.add(n, i)))
            for name, value in (("E", e_new), ("D", d_new), ("SE", s_e), ("SD", s_d)):
                builder.store(value, state[name])
            with builder.if_then(builder.icmp_signed("==", i, builder.sub(n, one))):
                store_vec(e_new, arrays["oc"].data, ir.Constant(i64, 0))
                store_vec(s_e, arrays["os"].data, ir.Constant(i64, 0))
            next_i = builder.add(i, one)
            builder.store(next_i, state["i"])
            alive = builder.fcmp_ordered("<", e_new, inf_v)  # D >= E: E is finite wherever D is
            bits = builder.bitcast(alive, ir.IntType(WIDTH))
            dead = builder.icmp_unsigned("==", bits, ir.Constant(ir.IntType(WIDTH), 0))
            stop_now = builder.and_(dead, builder.icmp_signed(">=", i, below_v))
            with builder.if_then(stop_now):
                builder.store(next_i, state["stop"])
            builder.cbranch(stop_now, done, loop)
            builder.position_at_end(done)

        def doc_vector(k):
            return load_vec(ct_ptr, builder.add(builder.mul(k, stride), j0_v), vf)

        def accumulate(acc, qk, y):
            diff = builder.fsub(splat(qk, vf), y)
            return emit_mul_add(builder, diff, diff, acc)

        def unrolled(size):
            vectors = [doc_vector(ir.Constant(i64, k)) for k in range(size)]  # in registers for the whole block

            def squares(row):
                acc = ir.Constant(vf, [0.0] * WIDTH)
                for k, y in enumerate(vectors):
                    acc = accumulate(acc, builder.load(scalar(q_ptr, builder.add(row, ir.Constant(i64, k)))), y)
                return acc

            body(squares)

        def generic():
            acc_slot = cgutils.alloca_once(builder, vf)

            def squares(row):  # any d: the block's frames are reloaded from L1 per row
                builder.store(ir.Constant(vf, [0.0] * WIDTH), acc_slot)
                with cgutils.for_range(builder, dims, intp=i64) as loop:
                    k = loop.index
                    qk = builder.load(scalar(q_ptr, builder.add(row, k)))
                    builder.store(accumulate(builder.load(acc_slot), qk, doc_vector(k)), acc_slot)
                return builder.load(acc_slot)

            body(squares)

        emit_per_dims(builder, dims, generic, unrolled)
        return builder.load(state["stop"])

    return sig, codegen
