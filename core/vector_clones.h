// SPDX-License-Identifier: MIT
// IRTRACK_VECTOR_CLONES: compile a loop kernel for several x86-64 levels
// (x86-64-v4 = AVX-512, AVX2, baseline) and pick the best at load time (GCC
// function multi-versioning through an ifunc). IRTRACK_X86_INTRINSICS:
// hand-written x86 kernels (behind a target attribute and a run-time CPU
// check) may be compiled. Define IRTRACK_NO_CLONES to build one portable
// version only (the tests build render/ and detect/ that way too); other
// compilers and architectures get it anyway (clang included: it would
// need its own attribute spelling).
//
// A library whose versions must return the same bits (render/) is built
// with -ffp-contract=off, so every version performs the same IEEE
// operations in the same order; its kernels must not call libm (whose
// results may differ between code paths) except sqrt, which IEEE rounds
// exactly.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(IRTRACK_NO_CLONES)
#define IRTRACK_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#define IRTRACK_X86_INTRINSICS 1
#else
#define IRTRACK_VECTOR_CLONES
#define IRTRACK_X86_INTRINSICS 0
#endif

namespace irtrack {

// Whether this CPU runs code compiled for x86-64-v4 (AVX-512 F, VL, BW,
// DQ, CD and all of x86-64-v3): the same test the clones' resolver makes,
// for the kernels written with target("arch=x86-64-v4"). Always false
// where IRTRACK_X86_INTRINSICS is 0.
inline bool CpuHasX86_64V4() {
#if IRTRACK_X86_INTRINSICS
  static const bool has = __builtin_cpu_supports("x86-64-v4");
  return has;
#else
  return false;
#endif
}

}  // namespace irtrack
