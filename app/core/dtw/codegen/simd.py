"""Explicit SIMD code for the lanes kernel, written as LLVM IR through numba intrinsics.

Plain numba loops leave the lane-wise DTW scan and the per-dimension
accumulation of the cell costs scalar or memory-bound, because LLVM cannot
prove that the cost, row and query arrays do not alias.  These intrinsics emit
``<LANES x float>`` vector code directly, one loop per query row (or pair of
rows) that computes each cell's cost and its recurrence in the same step: the
cost never goes to memory, and the square roots of later steps (the bound of
the loop: ~7.4 ns per ``<8 x double>`` on the Ice Lake VM) overlap the
``min``/``add`` chain of earlier ones.  An earlier version computed a chunk's
costs into a buffer and then scanned it, ~1.5x slower.  They are inlined into
the jitted callers, so numba's cache keeps working.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from app.core.dtw.codegen.target import emit_mul_add, vector_bytes

#: Documents per batch, chosen for the CPU numba compiles for (:mod:`app.core.dtw.codegen.target`):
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


def _splat(builder, value, vec_t):
    undef = ir.Constant(vec_t, ir.Undefined)
    first = builder.insert_element(undef, value, ir.Constant(ir.IntType(32), 0))
    return builder.shuffle_vector(first, undef, ir.Constant(ir.VectorType(ir.IntType(32), vec_t.count),
                                                             [0] * vec_t.count))


def _rows_codegen(rows):
    """Code generator of :func:`row_scan` (``rows = 1``) and :func:`row_pair_scan` (``rows = 2``)."""

    def codegen(context, builder, signature, args):
        tys = signature.args
        n_arrays = 3 * rows + 4  # block, rows x (query, lo, hi), prev, cur, left
        arrays = [context.make_array(tys[k])(context, builder, args[k]) for k in range(n_arrays)]
        block_ptr = arrays[0].data
        q_ptrs = [arrays[1 + 3 * r].data for r in range(rows)]
        prev_ptr, cur_ptr, left_ptr = (arr.data for arr in arrays[-3:])
        c0_v, s0_v, f0_v, f1_v, s1_v = args[n_arrays:]
        idx_t = s0_v.type
        elt = context.get_data_type(tys[0].dtype)
        width = elt.get_abi_size(context.target_data)
        vec_t = ir.VectorType(elt, LANES)
        vec_ptr = vec_t.as_pointer()
        ivec_t = ir.VectorType(ir.IntType(64), LANES)
        inf_vec = ir.Constant(vec_t, [float("inf")] * LANES)
        zero_vec = ir.Constant(vec_t, [0.0] * LANES)
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec_t, [vec_t]),
                                              f"llvm.sqrt.v{LANES}f{width * 8}")
        dims = cgutils.unpack_tuple(builder, arrays[1].shape)[0]
        step = ir.Constant(idx_t, LANES)

        def const(value):
            return ir.Constant(idx_t, value)

        def vload(ptr, index, ty=vec_ptr, align=width):
            return builder.load(builder.bitcast(builder.gep(ptr, [index]), ty), align=align)

        def vstore(value, ptr, index):
            builder.store(value, builder.bitcast(builder.gep(ptr, [index]), vec_ptr), align=width)

        def vmin(x, y):
            return builder.select(builder.fcmp_ordered("<", x, y), x, y)

        windows = [(vload(arrays[2 + 3 * r].data, const(0), ivec_t.as_pointer(), 8),
                    vload(arrays[3 + 3 * r].data, const(0), ivec_t.as_pointer(), 8)) for r in range(rows)]
        lefts = [cgutils.alloca_once_value(builder, vload(left_ptr, const(r * LANES))) for r in range(rows)]
        diag = cgutils.alloca_once_value(builder, vload(prev_ptr, builder.mul(builder.sub(s0_v, c0_v), step)))

        def column_costs(query_values, j):
            """Cell costs of column ``j``, one per row: each document vector loaded once for all rows."""
            frame = builder.mul(j, builder.mul(dims, step) if callable(query_values[0]) else
                                const(len(query_values[0]) * LANES))
            if not callable(query_values[0]):
                accs = [zero_vec] * rows
                for k in range(len(query_values[0])):
                    x = vload(block_ptr, builder.add(frame, const(k * LANES)))
                    diffs = [builder.fsub(query_values[r][k], x) for r in range(rows)]
                    accs = [emit_mul_add(builder, dk, dk, acc) for dk, acc in zip(diffs, accs)]
            else:
                slots = [cgutils.alloca_once_value(builder, zero_vec) for _ in range(rows)]
                with cgutils.for_range(builder, dims, intp=idx_t) as loop:
                    x = vload(block_ptr, builder.add(builder.mul(loop.index, step), frame))
                    for r in range(rows):
                        dk = builder.fsub(query_values[r](loop.index), x)
                        builder.store(emit_mul_add(builder, dk, dk, builder.load(slots[r])), slots[r])
                accs = [builder.load(slot) for slot in slots]
            return [builder.call(sqrt, [acc]) for acc in accs]

        def scan(j, costs, masked):
            """The recurrence at column ``j`` for every row, from the rows' cell costs."""
            if masked:
                jv = _splat(builder, j, ivec_t)
                for r, (lo_v, hi_v) in enumerate(windows):
                    inside = builder.and_(builder.icmp_signed(">=", jv, lo_v), builder.icmp_signed("<=", jv, hi_v))
                    costs[r] = builder.select(inside, costs[r], inf_vec)
            slot_j = builder.mul(builder.add(builder.sub(j, c0_v), const(1)), step)
            up = vload(prev_ptr, slot_j)
            value = builder.fadd(costs[0], vmin(vmin(builder.load(diag), up), builder.load(lefts[0])))
            builder.store(up, diag)
            for r in range(1, rows):  # the row below: diagonal and up are the row above's last two values
                above_left = builder.load(lefts[r - 1])
                builder.store(value, lefts[r - 1])
                value = builder.fadd(costs[r], vmin(vmin(above_left, value), builder.load(lefts[r])))
            builder.store(value, lefts[rows - 1])
            vstore(value, cur_ptr, slot_j)  # only the last row goes to memory

        def steps(query_values, lo_j, hi_j, masked):
            with cgutils.for_range_slice(builder, lo_j, hi_j, const(1), intp=idx_t) as (j, _):
                scan(j, column_costs(query_values, j), masked)

        def loaded(q_ptr):
            return lambda k: _splat(builder, builder.load(builder.gep(q_ptr, [k])), vec_t)

        def all_steps(query_values):
            steps(query_values, s0_v, f0_v, True)
            steps(query_values, f0_v, f1_v, False)
            steps(query_values, f1_v, s1_v, True)

        # d = 10 and 15: the loop on d unrolled and the query values splatted once, before the loop
        # (LLVM cannot hoist the loads itself: the row stores might alias the query)
        emit_per_dims(builder, dims, lambda: all_steps([loaded(q_ptr) for q_ptr in q_ptrs]),
                      lambda size: all_steps([[loaded(q_ptr)(const(k)) for k in range(size)] for q_ptr in q_ptrs]))
        for r in range(rows):
            vstore(builder.load(lefts[r]), left_ptr, const(r * LANES))
        return context.get_dummy_value()

    return codegen


@intrinsic
def row_scan(typingctx, block, q, lo, hi, prev, cur, left, c0, s0, f0, f1, s1):
    """One query row ``q`` against columns ``[s0, s1)`` of a chunk that starts at column ``c0``.

    Row buffers hold column ``j`` of the chunk at ``(j - c0 + 1) * LANES + lane``
    (slot 0: column ``c0 - 1``); ``prev`` is the row above, ``cur`` receives the
    row.  ``left`` (LANES,) holds the row's value at column ``s0 - 1`` on entry
    and at column ``s1 - 1`` on return.  For each column, in one loop step::

        cost = ||q - block[j, :, :]||        (LANES documents at once)
        cur[j] = cost + min(min(prev[j - 1], prev[j]), cur[j - 1])

    ``block`` is the flattened ``(frames, d, LANES)`` batch; ``lo``, ``hi``
    (LANES,) int64 are each lane's window: outside it a cell costs ``inf``.
    Only steps outside ``[f0, f1)`` (where some lane is outside its window;
    ``s0 <= f0 <= f1 <= s1``) test it.  The cost is summed from zero in
    dimension order under the one multiply-add rule, as in every kernel, so the
    values are bit for bit theirs.  Fusing cost and scan keeps the cost in a
    register (no store and reload) and lets the out-of-order core overlap one
    step's ``min``/``add`` chain with the next steps' square roots, which bound
    the loop.
    """
    return types.void(block, q, lo, hi, prev, cur, left, c0, s0, f0, f1, s1), _rows_codegen(1)


@intrinsic
def row_pair_scan(typingctx, block, qa, lo_a, hi_a, qb, lo_b, hi_b, prev, cur, left, c0, s0, f0, f1, s1):
    """:func:`row_scan` for two consecutive query rows ``qa``, ``qb`` in one loop.

    Row ``qb``'s diagonal and up neighbours are row ``qa``'s last two values,
    kept in registers; only row ``qb`` is stored to ``cur``.  ``left``
    (2 * LANES,) holds both rows' left values.  Each document vector is loaded
    once for both rows, and the per-call overhead (loop entry and exit, the
    driver's bookkeeping) is paid once per two rows.  ``[s0, s1)`` is the union
    of the rows' windows, ``[f0, f1)`` where every lane of both is inside.
    """
    sig = types.void(block, qa, lo_a, hi_a, qb, lo_b, hi_b, prev, cur, left, c0, s0, f0, f1, s1)
    return sig, _rows_codegen(2)
