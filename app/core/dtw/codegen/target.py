"""What the compile target offers, and the one arithmetic rule every DTW kernel follows.

Bit-identical results between kernels (the search promises the brute-force
ranking, the tests compare with ``==``) need every kernel to evaluate a cell
cost ``sqrt(sum_k (q_k - y_k)**2)`` with the same roundings.  Left to LLVM,
``x * y + z`` is contracted into a fused multiply-add in some loops and not in
others, and an explicit ``llvm.fma`` becomes a correctly rounded libm call on
a CPU without FMA while the plain code beside it rounds twice.  So the rule is
decided once, here, for the CPU numba compiles for:

* the target has a fused multiply-add instruction (x86-64 with FMA, arm64):
  every kernel multiplies-and-adds with ``llvm.fma`` (one rounding);
* otherwise (``NUMBA_CPU_NAME=generic``, old x86-64): every kernel uses a
  separate ``fmul`` and ``fadd`` (two roundings), never contracted.

Kernels reach the rule through :func:`mul_add` (numba code) and
:func:`emit_mul_add` (LLVM IR of the intrinsics), and compile with
:data:`EXACT_FASTMATH`, which omits ``contract`` (no silent fusing),
``reassoc`` (no reordered sums) and ``afn`` (no approximate ``sqrt``).

The target is probed by compiling two tiny LLVM functions with numba's own
target machine (its CPU name and features honour ``NUMBA_CPU_NAME`` and
``NUMBA_CPU_FEATURES``) and reading the assembly: whether ``llvm.fma.f64``
became an instruction or a call, and the widest vector register an
``<8 x double>`` add used.  numba keys its cache by CPU name and features, so
a cached kernel always matches the rule of the process that loads it.  Note
that ``NUMBA_CPU_NAME=haswell`` alone keeps the host's features (AVX-512 here);
``NUMBA_CPU_FEATURES=""`` beside it gives Haswell's own (AVX2 + FMA).
"""

from __future__ import annotations

import re
from functools import cache

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

#: Fast-math flags of the exact kernels: ``nsz`` lets ``min`` become a vector min; nothing reorders or fuses.
EXACT_FASTMATH = {"nsz", "arcp"}

_PROBE = """
declare double @llvm.fma.f64(double, double, double)
define double @probe_fma(double %a, double %b, double %c) {
  %r = call double @llvm.fma.f64(double %a, double %b, double %c)
  ret double %r
}
define void @probe_width(<8 x double>* %p) {
  %v = load <8 x double>, <8 x double>* %p
  %w = fadd <8 x double> %v, %v
  store <8 x double> %w, <8 x double>* %p
  ret void
}
"""


@cache
def _assembly() -> str:
    import llvmlite.binding as llvm
    from numba.core.registry import cpu_target

    codegen = cpu_target.target_context.codegen()
    module = llvm.parse_assembly(_PROBE)
    return codegen._tm.emit_assembly(module)


@cache
def describe() -> dict:
    """``{"cpu", "features", "fused_multiply_add", "vector_bytes"}`` of numba's compile target."""
    from numba.core.registry import cpu_target

    codegen = cpu_target.target_context.codegen()
    asm = _assembly()
    body = asm.split("probe_width", 1)[0]
    # a call or jump to the libm symbol ``fma`` means no instruction for it
    fused = re.search(r"(\$|\b(call|jmp|bl|b)\s+)_?fma\b", body) is None
    if "zmm" in asm:
        width = 64
    elif "ymm" in asm:
        width = 32
    else:
        width = 16  # SSE2 xmm or NEON q registers: every x86-64 and arm64 CPU has 16 bytes
    return {"cpu": codegen._get_host_cpu_name(), "features": codegen._get_host_cpu_features(),
            "fused_multiply_add": fused, "vector_bytes": width}


def fused_multiply_add() -> bool:
    """Whether the kernels use ``llvm.fma`` (True) or ``fmul`` + ``fadd`` (False) on this target."""
    return describe()["fused_multiply_add"]


def vector_bytes() -> int:
    """Width of the widest vector register of the target, in bytes (16, 32 or 64)."""
    return describe()["vector_bytes"]


def emit_mul_add(builder, x, y, z):
    """LLVM IR for ``x * y + z`` under the target's one rule (scalars or vectors of one float type)."""
    if fused_multiply_add():
        ty = x.type
        if isinstance(ty, ir.VectorType):
            suffix = f"v{ty.count}f{64 if isinstance(ty.element, ir.DoubleType) else 32}"
        else:
            suffix = "f64" if isinstance(ty, ir.DoubleType) else "f32"
        fma = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ty, [ty] * 3), f"llvm.fma.{suffix}")
        return builder.call(fma, [x, y, z])
    # explicit flags, so numba's fast-math rewrite (which fills in only empty flags) adds no ``contract``
    return builder.fadd(builder.fmul(x, y, flags=("nsz",)), z, flags=("nsz",))


@intrinsic
def mul_add(typingctx, x, y, z):
    """``x * y + z`` in numba code, rounded as every DTW kernel rounds it (see the module docstring)."""
    if not (isinstance(x, types.Float) and x == y == z):
        return None
    sig = x(x, y, z)

    def codegen(context, builder, signature, args):
        return emit_mul_add(builder, *args)

    return sig, codegen
