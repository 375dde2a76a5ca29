// SPDX-License-Identifier: MIT
// Blocks of 8 floats (one AVX register) for the detector's hot loops, as
// GCC vector extensions: the loops that keep several independent sums in
// registers (so none waits out the latency of the one before) are written
// with them, and each function's target clones compile them to one AVX
// register or to two SSE halves. Internal to detect/.
#pragma once

#include <cstdlib>
#include <cstring>

// IRTRACK_DETECT_CLONES: a loop compiled for x86-64-v4 (AVX-512, 512-bit
// vectors preferred: detect/CMakeLists.txt), AVX2 and the baseline, the
// best picked at load time (GCC function multi-versioning). The few loops
// the compiler does not vectorize well at 512 bits have hand-written
// AVX-512 versions behind IRTRACK_DETECT_INTRINSICS, picked once at run
// time. Define IRTRACK_NO_CLONES to build one portable version only.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(IRTRACK_NO_CLONES)
#define IRTRACK_DETECT_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#define IRTRACK_DETECT_INTRINSICS 1
#else
#define IRTRACK_DETECT_CLONES
#define IRTRACK_DETECT_INTRINSICS 0
#endif

namespace irtrack::detect {

// Whether the hand-written AVX-512 kernels run: the CPU has AVX-512
// (F, VL, BW, DQ) and IRTRACK_NO_AVX512 is not set in the environment (the
// tests run the portable kernels that way too).
inline bool UseAvx512Kernels() {
#if IRTRACK_DETECT_INTRINSICS
  if (std::getenv("IRTRACK_NO_AVX512") != nullptr) return false;
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
#else
  return false;
#endif
}

}  // namespace irtrack::detect

namespace irtrack::detect {

typedef float FloatBlock __attribute__((vector_size(32)));
// Lane masks of comparisons between FloatBlocks: -1 (all bits) or 0;
// `mask ? a : b` picks lanes.
typedef int MaskBlock __attribute__((vector_size(32)));
inline constexpr int kFloatBlock = 8;

// Always inlined, so the 32-byte value never crosses a call: GCC's note
// that such a return changes the ABI of the default (SSE) clone is moot.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
__attribute__((always_inline)) inline FloatBlock LoadBlock(const float* p) {
  FloatBlock b;
  std::memcpy(&b, p, sizeof b);
  return b;
}

__attribute__((always_inline)) inline void StoreBlock(float* p, FloatBlock b) {
  std::memcpy(p, &b, sizeof b);
}

// Sum of the 8 lanes.
__attribute__((always_inline)) inline float SumLanes(FloatBlock b) {
  return ((b[0] + b[1]) + (b[2] + b[3])) + ((b[4] + b[5]) + (b[6] + b[7]));
}
#pragma GCC diagnostic pop

}  // namespace irtrack::detect
