"""The lower bound of excerpt search: slope-limited subsequence DTW backwards on a coarse grid.

A tile is a group of :data:`GROUP` query frames against a block of 8 document
frames; the distance between their min/max boxes (the streaming envelopes of
query and document, as in the UCR suite's LB_Keogh) bounds every cell of the
tile.  :func:`tails` runs the slope-limited recurrence backwards over those
distances: what the rest of any path from a cell must still pay
(:mod:`app.core.dtw.excerpt.scan` prunes with it).  Boxes and sums are float32
(half the work of float64), rounded so that they stay lower bounds
(:func:`outward32`, :func:`shrink`); the box distances of a group against a
run of blocks are one explicit ``<16 x float>`` loop (:func:`box_distances`),
the accumulator in a register over the dimensions, which numba's loops would
not give.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import cgutils, types
from numba.extending import intrinsic

from app.core.dtw.codegen.target import emit_mul_add

#: Query frames per group of the coarse bound.
GROUP = 4
#: Blocks per vector of :func:`box_distances`; box arrays are padded by this many columns.
SPAN = 16
BOUND_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}  # bounds are compared with a slack; sqrt stays exact


@intrinsic
def box_distances(typingctx, lo, hi, J0, width, q_lo, q_hi, g, scale, out):
    """``out[J] = scale * ||gap(query box g, block J0 + J)||`` for ``J in [0, width)`` (rounded up to 16).

    ``lo``, ``hi``: float32[:, ::1] (d, blocks + 16); ``q_lo``, ``q_hi``:
    float32[:, ::1] (groups, d); ``out``: float32[::1] of at least ``width``
    rounded up to a multiple of 16.
    """
    sig = types.void(lo, hi, J0, width, q_lo, q_hi, g, scale, out)

    def codegen(context, builder, signature, args):
        tys = signature.args
        lo_a, hi_a, ql_a, qh_a, out_a = (context.make_array(tys[k])(context, builder, args[k]) for k in (0, 1, 4, 5, 8))
        j0, width_v, g_v, scale_v = args[2], args[3], args[6], args[7]
        f32, i64 = ir.FloatType(), ir.IntType(64)
        vec = ir.VectorType(f32, SPAN)
        dims, stride = cgutils.unpack_tuple(builder, lo_a.shape)
        zero = ir.Constant(vec, [0.0] * SPAN)
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(vec, [vec]), "llvm.sqrt.v16f32")

        def splat(value):
            first = builder.insert_element(ir.Constant(vec, ir.Undefined), value, ir.Constant(ir.IntType(32), 0))
            return builder.shuffle_vector(first, ir.Constant(vec, ir.Undefined),
                                          ir.Constant(ir.VectorType(ir.IntType(32), SPAN), [0] * SPAN))

        def load(array, index):
            return builder.load(builder.bitcast(builder.gep(array.data, [index]), vec.as_pointer()), align=4)

        def larger(x, y):
            return builder.select(builder.fcmp_ordered(">", x, y), x, y)

        factor = splat(builder.fptrunc(scale_v, f32))
        acc = cgutils.alloca_once(builder, vec)
        row = builder.mul(g_v, dims)
        step = ir.Constant(i64, SPAN)
        with cgutils.for_range_slice(builder, ir.Constant(i64, 0), width_v, step, intp=i64) as (J, _):
            builder.store(zero, acc)
            with cgutils.for_range(builder, dims, intp=i64) as loop:
                k = loop.index
                a = splat(builder.load(builder.gep(ql_a.data, [builder.add(row, k)])))
                b = splat(builder.load(builder.gep(qh_a.data, [builder.add(row, k)])))
                column = builder.add(builder.mul(k, stride), builder.add(j0, J))
                gap = larger(zero, larger(builder.fsub(a, load(hi_a, column)), builder.fsub(load(lo_a, column), b)))
                builder.store(emit_mul_add(builder, gap, gap, builder.load(acc)), acc)
            value = builder.fmul(builder.call(sqrt, [builder.load(acc)]), factor)
            builder.store(value, builder.bitcast(builder.gep(out_a.data, [J]), vec.as_pointer()), align=4)
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True)
def shrink(n, d):
    """Factor that keeps a float32 bound below the exact one.

    A box distance is at most ``d + 3`` roundings of ``2**-24`` above the exact
    distance of its boxes (rounded outwards, :func:`outward32`), and a sum of
    ``n`` of them ``n`` roundings more; scaled by this, every term of the
    float32 sum stays below its exact value.
    """
    return 1.0 - (n + d + 8) * 2.0 ** -23


def outward32(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boxes as float32 rounded outwards, so each float32 box holds its float64 box."""
    lo32, hi32 = lo.astype(np.float32), hi.astype(np.float32)
    lo32 = np.where(lo32 > lo, np.nextafter(lo32, np.float32(-np.inf)), lo32)
    hi32 = np.where(hi32 < hi, np.nextafter(hi32, np.float32(np.inf)), hi32)
    return np.ascontiguousarray(lo32), np.ascontiguousarray(hi32)


def block_boxes(ct: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension min and max (d, n_blocks + 16) float32 of each block of 8 frames of a padded document.

    The documents' streaming envelope, rounded outwards (:func:`outward32`):
    float32 halves the bound's work, and the bound has a slack anyway.
    """
    d = ct.shape[0]
    nb = -(-m // 8)
    frames = np.ascontiguousarray(ct[:, :nb * 8]).reshape(d, nb, 8)
    lo, hi = frames.min(axis=2), frames.max(axis=2)
    if m % 8:  # the last block holds padding: its box from its frames only
        tail = ct[:, (nb - 1) * 8:m]
        lo[:, -1], hi[:, -1] = tail.min(axis=1), tail.max(axis=1)
    pad = np.zeros((d, SPAN))  # read past the last block by the vector loop, never used
    return outward32(np.concatenate([lo, pad], axis=1), np.concatenate([hi, pad], axis=1))


def query_boxes(q: np.ndarray, group: int = GROUP) -> tuple[np.ndarray, np.ndarray]:
    """Per-dimension min and max (groups, d) float32, rounded outwards, of each group of ``group`` query frames."""
    groups = [q[g:g + group] for g in range(0, len(q), group)]
    return outward32(np.array([x.min(axis=0) for x in groups]), np.array([x.max(axis=0) for x in groups]))


@njit(nogil=True, cache=True, fastmath=BOUND_FASTMATH)
def tails(n, q_lo, q_hi, lo, hi, J0, J1, rev, scale, group=GROUP):
    """Lower bounds of the rest of a path, for blocks ``[J0, J1)``: fills ``rev`` (n + 1, J1 - J0 + 1) float32.

    ``low(g, J)``: the distance between the box of query frames
    ``[g * group, (g + 1) * group)`` and block J's box (blocks of any width >= 3
    frames), a lower bound of every cell of the tile.
    With each row represented by its first cell, which moves 0-3 columns per
    row (so at most one block), ``R(i, J) = low(g(i), J) + min(R(i+1, J),
    R(i+1, J+1))`` (``R(n, .) = 0``) bounds rows ``i..n-1`` of any path whose row i
    starts in J; a cell of row i in J is followed by at least
    ``min(R(i+1, J), R(i+1, J+1))``.  ``rev[i, J - J0] = R(i, J)``; exact for
    ``J < J1 - n`` or when ``J1`` is the last block (the caller overlaps chunks).
    Each ``low`` is multiplied by ``scale`` (:func:`shrink`) so the float32 sums stay lower bounds.
    """
    groups = q_lo.shape[0]
    width = J1 - J0
    low = np.empty((groups, width + SPAN), dtype=np.float32)
    for g in range(groups):
        box_distances(lo, hi, J0, width, q_lo, q_hi, g, scale, low[g])
    rev[n, :] = 0.0
    rev[:, width] = np.inf  # past the chunk: no range tests in the loop
    for i in range(n - 1, -1, -1):
        below = rev[i + 1]
        here = rev[i]
        cost = low[i // group]
        for J in range(width):
            here[J] = cost[J] + min(below[J], below[J + 1])


