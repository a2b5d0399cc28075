"""One block of eight document frames of slope-limited subsequence DTW, as explicit SIMD code.

The recurrence (:func:`app.core.dtw.pair.reference.slope_accumulated`) has no
chain along a row: ``G(i, j) = c + [c +] E(i-1, j-1)`` and ``V_k`` read only the
row above, ``H_k(i, j)`` reads ``G`` of the row itself k columns left (a shift
within the vector, and the column left of the block), and ``E`` is the least of
them.  So eight neighbouring columns of one row are one ``<8 x double>`` step,
and the recurrence runs down the rows of a block of eight columns with the
block's document frames held in registers (for the paper's d = 10 and 15, one
vector per dimension, loaded once per block).

:func:`block_rows_p1` (P = 1) and :func:`block_rows_p2` (P = 1/2) are numba
intrinsics built by one generator (inlined, so numba's cache works); the cost's
weights are a runtime ``mode`` of selects.  Intrinsics because LLVM would not
vectorise this from numba loops (it cannot prove the state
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


def _make_block_rows(runs: int):
    """The intrinsic for slope constraint P = 1 / ``runs`` (the state it carries depends on it)."""

    def block_rows(typingctx, ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start,
                   mode):
        """Rows ``[r0, r1)`` of the block of columns ``[j0, j0 + 8)``; returns the row after the last one computed.

        Parameters (numba types)
        ----------
        ct : float64[:, ::1] (d, stride)
            The document transposed and padded (``stride >= j0 + 8``); frames ``>= m`` cost ``inf``.
        q : float64[:, ::1] (n, d)
        thr : float64
        tail : float64[::1] (n,)
            A cell of row ``i`` whose value exceeds ``thr - tail[i]`` is set to ``inf`` (pruned).
        last : float64[:, ::1] (runs + 1, n)
            ``E``, ``G = H_0``, ``H_1 .. H_{runs-1}`` of the column left of the block per row, replaced by
            the block's last column.
        starts : int64[:, ::1] (runs + 1, n)
            The matching starts, replaced likewise.
        out_cost, out_start : float64[::1] (8,), int64[::1] (8,)
            ``E`` and its starts of row ``n - 1`` when it is computed.
        alive_below : int64
            Rows ``>= alive_below`` have nothing alive on the left: the loop stops at the first row
            at or past it where the whole block is ``inf``.
        mode : int64
            The cost's weights (:attr:`app.core.dtw.excerpt.rule.ExcerptRule.mode`): 0 every cell once,
            1 symmetric (a diagonal step and the first row count twice), 2 horizontal steps free.
        """
        sig = types.int64(ct, j0, m, q, r0, r1, alive_below, thr, tail, last, starts, out_cost, out_start, mode)
        return sig, _codegen(runs)

    block_rows.__name__ = block_rows.__qualname__ = f"block_rows_{runs}"
    return intrinsic(block_rows)


def _codegen(runs: int):
    def codegen(context, builder, signature, args):
        j0_v, m_v, r0_v, r1_v, below_v, thr_v = (args[k] for k in (1, 2, 4, 5, 6, 7))
        tys = signature.args
        arrays = {name: context.make_array(tys[k])(context, builder, args[k])
                  for name, k in (("ct", 0), ("q", 3), ("tail", 8), ("last", 9), ("starts", 10), ("oc", 11),
                                  ("os", 12))}
        f64, i64, i32 = ir.DoubleType(), ir.IntType(64), ir.IntType(32)
        vf, vi = ir.VectorType(f64, WIDTH), ir.VectorType(i64, WIDTH)
        weighted = builder.icmp_signed("==", args[13], ir.Constant(i64, 1))
        free = builder.icmp_signed("==", args[13], ir.Constant(i64, 2))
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

        def state_row(base, r, i):  # element (r, i) of a (runs + 1, n) state array
            return scalar(base, builder.add(builder.mul(ir.Constant(i64, r), n), i))

        valid = builder.icmp_signed("<", builder.add(splat(j0_v, vi), iota), splat(m_v, vi))
        columns = builder.add(splat(j0_v, vi), iota)
        # loop state, promoted to registers by LLVM: E and V_0 = G .. V_{runs-1} of the row above, their starts
        names = [("E", vf), ("SE", vi)] + [(f"V{k}", vf) for k in range(runs)] + [(f"SV{k}", vi) for k in range(runs)]
        state = {name: cgutils.alloca_once(builder, ty) for name, ty in
                 names + [("oldE", f64), ("oldSE", i64), ("i", i64), ("stop", i64)]}
        for name, ty in names:
            builder.store(inf_v if ty is vf else ir.Constant(vi, [0] * WIDTH), state[name])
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
            diag = builder.select(weighted, builder.fadd(diag, cost), diag)
            g_new = builder.fadd(cost, diag)
            # candidates in the order of the ties: diagonal, vertical runs, horizontal runs
            cands = [(builder.load(state[f"V{k}"]), builder.load(state[f"SV{k}"])) for k in range(runs)]
            best, s_best = diag, s_diag
            for value, s_value in cands:
                take = builder.fcmp_ordered("<", value, best)
                best, s_best = builder.select(take, value, best), builder.select(take, s_value, s_best)
            total, s_total = builder.fadd(cost, best), s_best  # free horizontal steps: compared with the total
            h_vec, s_h = g_new, s_diag
            h_new = []  # H_1 .. H_{runs-1} of this row
            for k in range(runs):
                left = shift_in(h_vec, builder.load(state_row(last_ptr, 1 + k, i)))
                s_left = shift_in(s_h, builder.load(state_row(starts_ptr, 1 + k, i)))
                take = builder.fcmp_ordered("<", left, best)
                best, s_best = builder.select(take, left, best), builder.select(take, s_left, s_best)
                take = builder.fcmp_ordered("<", left, total)
                total, s_total = builder.select(take, left, total), builder.select(take, s_left, s_total)
                if k + 1 < runs:
                    h_vec, s_h = builder.select(free, left, builder.fadd(cost, left)), s_left
                    h_new.append((h_vec, s_h))
            e_new = builder.select(free, total, builder.fadd(cost, best))
            s_best = builder.select(free, s_total, s_best)
            first = builder.select(weighted, builder.fadd(cost, cost), cost)
            v_new = [(builder.fadd(cost, cands[k - 1][0]), cands[k - 1][1]) for k in range(1, runs)]
            limit = splat(builder.fsub(thr_v, builder.load(scalar(tail_ptr, i))), vf)

            def kept(value, first_row):
                value = builder.select(is_first, first_row, value)
                return builder.select(builder.fcmp_ordered("<=", value, limit), value, inf_v)

            def started(s_value):
                return builder.select(is_first, columns, s_value)

            e_new, s_e = kept(e_new, first), started(s_best)
            g_new, s_g = kept(g_new, first), started(s_diag)
            v_new = [(kept(v, inf_v), started(s)) for v, s in v_new]
            h_new = [(kept(h, inf_v), started(s)) for h, s in h_new]
            # the left column of row i is read by row i + 1 (diagonal): keep it before it is replaced
            builder.store(builder.load(scalar(last_ptr, i)), state["oldE"])
            builder.store(builder.load(scalar(starts_ptr, i)), state["oldSE"])
            last_lane = ir.Constant(i32, WIDTH - 1)
            for r, (value, s_value) in enumerate([(e_new, s_e), (g_new, s_g)] + h_new):
                builder.store(builder.extract_element(value, last_lane), state_row(last_ptr, r, i))
                builder.store(builder.extract_element(s_value, last_lane), state_row(starts_ptr, r, i))
            for k, (value, s_value) in enumerate([(g_new, s_g)] + v_new):
                builder.store(value, state[f"V{k}"])
                builder.store(s_value, state[f"SV{k}"])
            builder.store(e_new, state["E"])
            builder.store(s_e, state["SE"])
            with builder.if_then(builder.icmp_signed("==", i, builder.sub(n, one))):
                store_vec(e_new, arrays["oc"].data, ir.Constant(i64, 0))
                store_vec(s_e, arrays["os"].data, ir.Constant(i64, 0))
            next_i = builder.add(i, one)
            builder.store(next_i, state["i"])
            alive = builder.fcmp_ordered("<", e_new, inf_v)  # E is the least state: finite wherever any is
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

    return codegen


#: P = 1 (1/2x to 2x) and P = 1/2 (1/3x to 3x).
block_rows_p1 = _make_block_rows(1)
block_rows_p2 = _make_block_rows(2)
