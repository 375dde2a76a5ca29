// SPDX-License-Identifier: MIT
// Blocks of 8 floats (one AVX register) for the detector's hot loops, as
// GCC vector extensions: the loops that keep several independent sums in
// registers (so none waits out the latency of the one before) are written
// with them, and each function's target clones compile them to one AVX
// register or to two SSE halves. Internal to detect/.
#pragma once

#include <cstring>

// The detector's loops are cloned with IRTRACK_VECTOR_CLONES
// (core/vector_clones.h; 512-bit vectors preferred in the x86-64-v4 clone:
// detect/CMakeLists.txt). GCC 12 compiles 16-lane vector extensions to
// scalar code, so the few loops that need masks or many registers at 512
// bits have hand-written AVX-512 versions, behind IRTRACK_X86_INTRINSICS
// and picked once at run time (CpuHasX86_64V4).
#include "core/vector_clones.h"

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
