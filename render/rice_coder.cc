// SPDX-License-Identifier: MIT
#include "render/rice_coder.h"

#include <algorithm>

namespace irtrack::render {

namespace {

constexpr int kFsBits = 4;   // width of a block's code
constexpr int kFsMax = 14;   // fs >= this: the block is stored raw
constexpr int kRawBits = 16;

// MSB-first bit packing (the FITS Rice bit order).
class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>* out) : out_(out) {}
  // count <= 32.
  void Put(std::uint32_t bits, int count) {
    acc_ = (acc_ << count) | (bits & (count == 32 ? 0xffffffffu : ((1u << count) - 1u)));
    used_ += count;
    if (used_ >= 32) {
      used_ -= 32;
      const std::uint32_t word = static_cast<std::uint32_t>(acc_ >> used_);
      out_->push_back(static_cast<std::uint8_t>(word >> 24));
      out_->push_back(static_cast<std::uint8_t>(word >> 16));
      out_->push_back(static_cast<std::uint8_t>(word >> 8));
      out_->push_back(static_cast<std::uint8_t>(word));
    }
  }
  void Zeros(std::uint32_t count) {
    while (count > 32) {
      Put(0, 32);
      count -= 32;
    }
    if (count > 0) Put(0, static_cast<int>(count));
  }
  // Pads the last byte with zeros.
  void Finish() {
    while (used_ >= 8) {
      used_ -= 8;
      out_->push_back(static_cast<std::uint8_t>(acc_ >> used_));
    }
    if (used_ > 0) out_->push_back(static_cast<std::uint8_t>(acc_ << (8 - used_)));
    used_ = 0;
  }

 private:
  std::vector<std::uint8_t>* out_;
  std::uint64_t acc_ = 0;
  int used_ = 0;
};

}  // namespace

void AppendRiceTile16(const std::int16_t* values, std::size_t count, std::vector<std::uint8_t>* out) {
  if (count == 0) return;
  BitWriter bits(out);
  bits.Put(static_cast<std::uint16_t>(values[0]), kRawBits);
  std::int16_t last = values[0];
  std::uint32_t diff[kRiceBlockSize];
  for (std::size_t i = 0; i < count; i += kRiceBlockSize) {
    const int n = static_cast<int>(std::min<std::size_t>(kRiceBlockSize, count - i));
    std::uint64_t sum = 0;
    for (int j = 0; j < n; ++j) {
      const std::int16_t next = values[i + static_cast<std::size_t>(j)];
      const std::int16_t d = static_cast<std::int16_t>(static_cast<std::uint16_t>(next) - static_cast<std::uint16_t>(last));
      // Zigzag in 16 bits: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...
      diff[j] = static_cast<std::uint16_t>(d < 0 ? ~(static_cast<std::uint32_t>(d) << 1) : (static_cast<std::uint32_t>(d) << 1));
      sum += diff[j];
      last = next;
    }
    // The split fs from the block's mean difference, as cfitsio chooses it.
    const double mean = (static_cast<double>(sum) - static_cast<double>(n / 2) - 1.0) / n;
    std::uint32_t p = static_cast<std::uint32_t>(std::max(0.0, mean)) >> 1;
    int fs = 0;
    for (; p > 0; ++fs) p >>= 1;
    if (fs >= kFsMax) {
      bits.Put(kFsMax + 1, kFsBits);
      for (int j = 0; j < n; ++j) bits.Put(diff[j], kRawBits);
    } else if (fs == 0 && sum == 0) {
      bits.Put(0, kFsBits);
    } else {
      bits.Put(static_cast<std::uint32_t>(fs + 1), kFsBits);
      const std::uint32_t low_mask = (1u << fs) - 1u;
      for (int j = 0; j < n; ++j) {
        const std::uint32_t top = diff[j] >> fs;
        // top zeros, a one, then the fs low bits: one write when it fits.
        const std::uint32_t length = top + 1 + static_cast<std::uint32_t>(fs);
        const std::uint32_t tail = (1u << fs) | (diff[j] & low_mask);
        if (length <= 32) {
          bits.Put(tail, static_cast<int>(length));
        } else {
          bits.Zeros(top);
          bits.Put(tail, fs + 1);
        }
      }
    }
  }
  bits.Finish();
}

}  // namespace irtrack::render
