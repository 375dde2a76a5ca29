// SPDX-License-Identifier: MIT
#include "render/deflate_huffman.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <random>

namespace irtrack::render {
namespace {

std::vector<std::uint8_t> Inflate(const std::vector<std::uint8_t>& stream, std::size_t size) {
  std::vector<std::uint8_t> out(size + 1);
  uLongf n = static_cast<uLongf>(out.size());
  EXPECT_EQ(uncompress(out.data(), &n, stream.data(), static_cast<uLong>(stream.size())), Z_OK);
  out.resize(n);
  return out;
}

void ExpectRoundTrip(const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> huffman = {0xAA};  // appends after what is there
  AppendZlibHuffmanOnly(data.data(), data.size(), &huffman);
  EXPECT_EQ(huffman[0], 0xAA);
  huffman.erase(huffman.begin());
  EXPECT_EQ(Inflate(huffman, data.size()), data) << data.size() << " bytes, Huffman";
  std::vector<std::uint8_t> stored;
  AppendZlibStored(data.data(), data.size(), &stored);
  EXPECT_EQ(Inflate(stored, data.size()), data) << data.size() << " bytes, stored";
}

TEST(ZlibHuffmanOnly, RoundTripsThroughZlib) {
  std::mt19937_64 rng(7);
  ExpectRoundTrip({});
  ExpectRoundTrip({42});
  ExpectRoundTrip(std::vector<std::uint8_t>(100000, 0));  // one symbol and the end of block
  std::vector<std::uint8_t> noise(3 * 65536 + 17);  // several blocks, a short last one
  for (std::uint8_t& b : noise) b = static_cast<std::uint8_t>(rng());
  ExpectRoundTrip(noise);
  // Sensor-like bytes: Gaussian noise around a level, and 16-bit samples.
  std::normal_distribution<double> gauss(128.0, 9.0);
  std::vector<std::uint8_t> frame(200000);
  for (std::uint8_t& b : frame) b = static_cast<std::uint8_t>(std::clamp(gauss(rng), 0.0, 255.0));
  ExpectRoundTrip(frame);
}

TEST(ZlibHuffmanOnly, SkewedDataNeedsTheLengthLimit) {
  // Fibonacci-like counts give an unrestricted Huffman code deeper than 15
  // bits; the limited code must still decode.
  std::vector<std::uint8_t> data;
  std::uint64_t a = 1, b = 1;
  for (int s = 0; s < 25; ++s) {
    for (std::uint64_t k = 0; k < a; ++k) data.push_back(static_cast<std::uint8_t>(s));
    const std::uint64_t c = a + b;
    a = b;
    b = c;
    if (data.size() > 60000) break;
  }
  ExpectRoundTrip(data);
}

TEST(ZlibHuffmanOnly, CodesNoiseNearItsEntropy) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss(128.0, 6.0);
  std::vector<std::uint8_t> data(1 << 18);
  for (std::uint8_t& b : data) b = static_cast<std::uint8_t>(std::lround(std::clamp(gauss(rng), 0.0, 255.0)));
  std::vector<std::uint8_t> out;
  AppendZlibHuffmanOnly(data.data(), data.size(), &out);
  // Entropy of a rounded Gaussian: log2(sigma sqrt(2 pi e)) = 4.63 bits.
  const double bits_per_byte = 8.0 * static_cast<double>(out.size()) / static_cast<double>(data.size());
  EXPECT_LT(bits_per_byte, 4.63 + 0.08);
  EXPECT_GT(bits_per_byte, 4.5);
}

TEST(HuffmanCodeLengths, AreCompleteAndLimited) {
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::uint32_t> counts(257, 0);
    if (trial == 0) counts = std::vector<std::uint32_t>(257, 5);
    if (trial == 1) {
      std::uint32_t a = 1, b = 1;
      for (int s = 0; s < 30; ++s) {
        counts[s] = a;
        const std::uint32_t c = a + b;
        a = b;
        b = c;
      }
    }
    if (trial == 2) counts[9] = 1000;  // a single symbol: a second one is added
    const std::vector<std::uint8_t> lengths = HuffmanCodeLengths(counts, 15);
    double kraft = 0.0;
    int used = 0;
    for (size_t s = 0; s < lengths.size(); ++s) {
      EXPECT_LE(lengths[s], 15);
      if (counts[s] > 0) EXPECT_GT(lengths[s], 0) << s;
      if (lengths[s] > 0) {
        kraft += std::ldexp(1.0, -lengths[s]);
        ++used;
      }
    }
    EXPECT_GE(used, 2);
    EXPECT_DOUBLE_EQ(kraft, 1.0) << "trial " << trial;
  }
}

}  // namespace
}  // namespace irtrack::render
