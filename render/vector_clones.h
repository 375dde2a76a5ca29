// SPDX-License-Identifier: MIT
// IRTRACK_VECTOR_CLONES: compile a loop kernel for several x86-64 levels
// (x86-64-v4 = AVX-512, AVX2, baseline) and pick the best at load time (GCC
// function multi-versioning through an ifunc). The render library is built
// with -ffp-contract=off, so every version performs the same IEEE operations
// in the same order and returns the same bits; kernels must not call libm
// (whose results may differ between code paths) except sqrt, which IEEE
// rounds exactly. Define IRTRACK_NO_CLONES to build one version only.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(IRTRACK_NO_CLONES)
#define IRTRACK_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#define IRTRACK_X86_INTRINSICS 1
#else
#define IRTRACK_VECTOR_CLONES
#define IRTRACK_X86_INTRINSICS 0
#endif
