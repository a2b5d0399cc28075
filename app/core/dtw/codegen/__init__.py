"""The build machinery of the kernels: the compile target and its one rounding rule, the LLVM IR of the SIMD
intrinsics, and the numba cache kept consistent with the sources."""
