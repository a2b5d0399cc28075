"""Bits of every public DTW entry point on fixed inputs, to compare two builds (two CPUs, or arm64 under qemu).

The exactness tests prove that on ONE target every kernel equals the plain
reference compiled for that same target.  This script checks the other half of
"identical on every CPU": that two targets with the same multiply-add rule
(:mod:`app.core.dtw.codegen.target`) return the very same bits, e.g. the AVX-512 host
and arm64 (NEON, run under qemu by ``.ci/arm64-emulated``).

    python .ci/dtw_fingerprint.py run OUT.npz      # compute and save (prints the target)
    python .ci/dtw_fingerprint.py compare A.npz B.npz   # exit 1 when any value differs
    python .ci/dtw_fingerprint.py asm              # vector FMA / sqrt instructions of the lanes kernel

Inputs are made of integers divided by 7.3 (one correctly rounded division
each), so they are the same bits on every CPU without shipping a data file;
``normal`` variates would go through libm's ``log`` and need not be.  Run from
the repository root.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.getcwd())


def walk(seed: int, n: int, d: int, dtype) -> np.ndarray:
    """A random walk (n, d), the same bits on every CPU."""
    steps = np.random.default_rng(seed).integers(-1000, 1001, size=(n, d))
    return (steps.cumsum(0) / 7.3).astype(dtype)


def fingerprint() -> dict:
    """``{name: array}`` of the results of every public entry point, float64 and float32."""
    from app.core.dtw import distance_matrix, distances_to, dtw_distance, reference, subsequence_dtw, top_k, warping_path
    from app.core.dtw.batch.lanes import WAVE_MIN_FRAMES, WAVE_MIN_ROWS

    out = {}
    for dtype in (np.float64, np.float32):
        tag = np.dtype(dtype).name
        # d = 10 and 15 take the unrolled SIMD code, 1 and 7 the generic loop on d
        for d in (1, 7, 10, 15):
            queries = [walk(10 * d + k, n, d, dtype) for k, n in enumerate((1, 9, 40))]
            docs = [walk(1000 + 10 * d + k, m, d, dtype) for k, m in enumerate((1, 8, 23, 57, 90, 130, 31, 64, 5))]
            for band in (None, 0, 4):
                key = f"{tag}/d{d}/band{band}"
                out[f"matrix/{key}"] = distance_matrix(queries, docs, band=band)
                out[f"to/{key}"] = distances_to(queries[2], docs, band=band)
                out[f"pair/{key}"] = np.array([dtw_distance(q, y, band=band) for q in queries for y in docs[:4]])
                out[f"reference/{key}"] = np.array([reference.dtw_cost(q, y, band) for q in queries for y in docs[:4]])
            path, cost = warping_path(queries[2], docs[5], band=6)
            out[f"path/{tag}/d{d}"] = np.append(path.ravel().astype(np.float64), cost)
            out[f"subsequence/{tag}/d{d}"] = np.array(subsequence_dtw(queries[1], docs[5]), dtype=np.float64)
            idx, dist, _ = top_k(queries[2], docs, 4, band=5)
            out[f"top_k/{tag}/d{d}"] = np.concatenate([idx.astype(np.float64), dist])
        # long pairs: the wavefront kernels (one pair, and lanes handed over to it)
        long_q = [walk(5, WAVE_MIN_ROWS + 3, 10, dtype)]
        long_docs = [walk(6 + k, WAVE_MIN_FRAMES + 17 * k, 10, dtype) for k in range(3)]
        out[f"wave_matrix/{tag}"] = distance_matrix(long_q, long_docs, band=9)
        out[f"wave_pair/{tag}"] = np.array([dtw_distance(long_q[0], y, band=9) for y in long_docs])
    return out


def describe() -> dict:
    """The compile target and the library versions, for the saved file."""
    import platform

    import llvmlite.binding as llvm
    import numba

    from app.core.dtw.codegen import target
    info = {f"target.{k}": str(v) for k, v in target.describe().items()}
    info.update(machine=platform.machine(), triple=llvm.get_process_triple(), numba=numba.__version__,
                numpy=np.__version__)
    return info


def run(path: str) -> None:
    results = fingerprint()
    info = describe()
    np.savez(path, **results, **{f"info/{k}": np.array(v) for k, v in info.items()})
    print(f"{len(results)} result arrays, {sum(a.size for a in results.values())} values -> {path}")
    print("  " + ", ".join(f"{k}={v[:60]}" for k, v in info.items()))


def compare(path_a: str, path_b: str) -> int:
    a, b = np.load(path_a), np.load(path_b)
    for side, f in (("A", a), ("B", b)):
        info = {k[5:]: str(f[k]) for k in f.files if k.startswith("info/")}
        info["target.features"] = info.get("target.features", "")[:40] + "..."  # LLVM's list is ~1500 characters
        print(f"{side}: " + ", ".join(f"{k}={v}" for k, v in info.items()))
    names = sorted(k for k in a.files if not k.startswith("info/"))
    missing = sorted(set(names) ^ {k for k in b.files if not k.startswith("info/")})
    differ = []
    for name in names:
        if name in missing:
            continue
        x, y = a[name], b[name]
        # bit for bit (inf == inf; a NaN, which DTW never returns, would count as a difference)
        if x.shape != y.shape or not np.array_equal(x.view(np.uint8), y.view(np.uint8)):
            differ.append(name)
            if x.shape != y.shape:
                print(f"  DIFFERS {name}: shape {x.shape} vs {y.shape}")
                continue
            bad = x != y
            rel = np.max(np.abs(x[bad] - y[bad]) / np.maximum(np.abs(x[bad]), 1e-300)) if bad.any() else 0.0
            print(f"  DIFFERS {name}: {bad.sum()} of {x.size} values, largest relative difference {rel:.1e}")
    total = sum(a[n].size for n in names)
    print(f"{len(names) - len(differ) - len(missing)} of {len(names)} arrays ({total} values) bit-identical; "
          f"{len(differ)} differ; {len(missing)} missing on one side")
    return 1 if differ or missing else 0


def asm() -> None:
    """Compile the lanes kernel afresh and count its vector instructions (aarch64 or x86-64 names).

    :func:`~app.core.dtw.batch.lanes.lanes_cost` holds both SIMD intrinsics: its own
    ``chunk_costs`` and, linked in through ``wave_lanes_cost``, ``wave_block``.
    """
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="dtw-asm-")  # a cached kernel has no assembly
    import platform

    from app.core.dtw.batch.lanes import LANES, lane_band_offsets, lanes_cost, pack_documents

    docs = [walk(k, 20, 10, np.float64) for k in range(3)]
    packed = pack_documents(docs, np.float64)
    a, b = lane_band_offsets(20, packed.lengths, None)
    lanes_cost(docs[0], packed.flat, packed.lengths[0], a[0], b[0], np.empty(LANES))
    patterns = {  # vector fused multiply-add, vector sqrt, a call to libm's fma (none expected with an FMA unit)
        "aarch64": (r"\bfmla\s+v\d+\.2d", r"\bfsqrt\s+v\d+\.2d", r"\bbl?\s+fma\b"),
        "x86_64": (r"\bvfmadd\w*pd\s", r"\bvsqrtpd\s", r"\b(call|jmp)\s+\w*fma\b"),
    }
    fmla, fsqrt, libm = patterns.get(platform.machine(), patterns["x86_64"])
    for sig in lanes_cost.signatures:
        text = lanes_cost.inspect_asm(sig)
        counts = [len(re.findall(p, text)) for p in (fmla, fsqrt, libm, r"\bz\d+\.[bhsd]\b")]
        print(f"lanes_cost{tuple(str(t) for t in sig)}: {counts[0]} vector FMA, {counts[1]} vector sqrt, "
              f"{counts[2]} calls to fma, {counts[3]} SVE register operands, {text.count(chr(10))} lines of assembly")


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "run":
        run(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    elif len(sys.argv) == 2 and sys.argv[1] == "asm":
        asm()
    else:
        sys.exit(__doc__)
