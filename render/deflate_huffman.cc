// SPDX-License-Identifier: MIT
#include "render/deflate_huffman.h"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <numeric>

namespace irtrack::render {

namespace {

constexpr std::size_t kBlockBytes = 1 << 16;  // input bytes per dynamic block
constexpr int kEndOfBlock = 256;
constexpr int kLiteralCodes = 257;        // HLIT = 257: literals and the end of block
constexpr int kDistanceCodes = 2;         // HDIST = 2, both of length 1 (never used)
constexpr int kMaxCodeBits = 15;
constexpr int kMaxCodeLengthBits = 7;
// RFC 1951 3.2.7: the order the code-length code's lengths are sent in.
constexpr std::array<int, 19> kCodeLengthOrder = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5,
                                                  11, 4, 12, 3, 13, 2, 14, 1, 15};

// Lengths of an unrestricted Huffman code of the nonzero counts (two-queue
// merge of the leaves in count order).
std::vector<std::uint8_t> UnrestrictedLengths(const std::vector<std::uint32_t>& counts) {
  std::vector<int> leaves;
  for (int s = 0; s < static_cast<int>(counts.size()); ++s) {
    if (counts[s] > 0) leaves.push_back(s);
  }
  std::stable_sort(leaves.begin(), leaves.end(), [&](int a, int b) { return counts[a] < counts[b]; });
  const int m = static_cast<int>(leaves.size());
  std::vector<std::uint64_t> weight(2 * m - 1);
  std::vector<int> parent(2 * m - 1, -1);
  for (int i = 0; i < m; ++i) weight[i] = counts[leaves[i]];
  int next_leaf = 0, next_node = m, made = m;
  auto take = [&]() {
    if (next_leaf < m && (next_node >= made || weight[next_leaf] <= weight[next_node])) return next_leaf++;
    return next_node++;
  };
  while (made < 2 * m - 1) {
    const int a = take();
    const int b = take();
    weight[made] = weight[a] + weight[b];
    parent[a] = parent[b] = made;
    ++made;
  }
  std::vector<int> depth(2 * m - 1, 0);
  for (int i = 2 * m - 3; i >= 0; --i) depth[i] = depth[parent[i]] + 1;
  std::vector<std::uint8_t> lengths(counts.size(), 0);
  for (int i = 0; i < m; ++i) lengths[leaves[i]] = static_cast<std::uint8_t>(depth[i]);
  return lengths;
}

// Canonical codes (RFC 1951 3.2.2), bit-reversed for the LSB-first stream.
std::vector<std::uint32_t> CanonicalCodes(const std::vector<std::uint8_t>& lengths) {
  std::array<std::uint32_t, kMaxCodeBits + 2> count{};
  for (std::uint8_t l : lengths) ++count[l];
  count[0] = 0;
  std::array<std::uint32_t, kMaxCodeBits + 2> next{};
  std::uint32_t code = 0;
  for (int bits = 1; bits <= kMaxCodeBits; ++bits) {
    code = (code + count[bits - 1]) << 1;
    next[bits] = code;
  }
  std::vector<std::uint32_t> codes(lengths.size(), 0);
  for (std::size_t s = 0; s < lengths.size(); ++s) {
    const int l = lengths[s];
    if (l == 0) continue;
    std::uint32_t c = next[l]++;
    std::uint32_t reversed = 0;
    for (int b = 0; b < l; ++b) {
      reversed = (reversed << 1) | (c & 1u);
      c >>= 1;
    }
    codes[s] = reversed;
  }
  return codes;
}

// LSB-first bit packing into a buffer sized by the caller.
class BitWriter {
 public:
  explicit BitWriter(std::uint8_t* out) : out_(out) {}
  void Put(std::uint32_t bits, int count) {
    acc_ |= static_cast<std::uint64_t>(bits) << used_;
    used_ += count;
    if (used_ >= 32) {
      const std::uint32_t word = static_cast<std::uint32_t>(acc_);
      std::memcpy(out_, &word, 4);  // little-endian machine: the stream's byte order
      out_ += 4;
      acc_ >>= 32;
      used_ -= 32;
    }
  }
  // Three codes of <= 15 bits each, then the whole bytes stored with one
  // 8-byte write (the buffer has slack past the bound for it).
  void PutThree(std::uint32_t c0, std::uint32_t l0, std::uint32_t c1, std::uint32_t l1, std::uint32_t c2,
                std::uint32_t l2) {
    if (used_ > 18) FlushBytes();  // 18 + 3 x 15 < 64
    acc_ |= static_cast<std::uint64_t>(c0) << used_;
    used_ += static_cast<int>(l0);
    acc_ |= static_cast<std::uint64_t>(c1) << used_;
    used_ += static_cast<int>(l1);
    acc_ |= static_cast<std::uint64_t>(c2) << used_;
    used_ += static_cast<int>(l2);
    FlushBytes();
  }
  void FlushBytes() {
    std::memcpy(out_, &acc_, 8);
    const int whole = used_ >> 3;
    out_ += whole;
    acc_ = whole == 8 ? 0 : acc_ >> (8 * whole);
    used_ &= 7;
  }
  // Writes the pending bits, padding the last byte with zeros.
  std::uint8_t* Finish() {
    while (used_ > 0) {
      *out_++ = static_cast<std::uint8_t>(acc_);
      acc_ >>= 8;
      used_ -= 8;
    }
    used_ = 0;
    acc_ = 0;
    return out_;
  }

 private:
  std::uint8_t* out_;
  std::uint64_t acc_ = 0;
  int used_ = 0;
};

static_assert(std::endian::native == std::endian::little, "BitWriter stores little-endian words");

struct CodeLengthSymbol {
  std::uint8_t symbol;
  std::uint8_t extra;  // the repeat count's extra bits' value
};

// The code-length sequence run-length coded with symbols 16, 17, 18.
std::vector<CodeLengthSymbol> RunLengthCode(const std::vector<std::uint8_t>& lengths) {
  std::vector<CodeLengthSymbol> out;
  const std::size_t n = lengths.size();
  for (std::size_t i = 0; i < n;) {
    const std::uint8_t v = lengths[i];
    std::size_t run = 1;
    while (i + run < n && lengths[i + run] == v) ++run;
    i += run;
    if (v == 0) {
      while (run >= 11) {
        const std::size_t r = std::min<std::size_t>(run, 138);
        out.push_back({18, static_cast<std::uint8_t>(r - 11)});
        run -= r;
      }
      if (run >= 3) {
        out.push_back({17, static_cast<std::uint8_t>(run - 3)});
        run = 0;
      }
      for (; run > 0; --run) out.push_back({0, 0});
    } else {
      out.push_back({v, 0});
      --run;
      while (run >= 3) {
        const std::size_t r = std::min<std::size_t>(run, 6);
        out.push_back({16, static_cast<std::uint8_t>(r - 3)});
        run -= r;
      }
      for (; run > 0; --run) out.push_back({v, 0});
    }
  }
  return out;
}

// One dynamic block of literals; returns the writer's position unchanged
// (the caller finishes the stream).
void WriteBlock(const std::uint8_t* data, std::size_t size, bool final, BitWriter* bits) {
  std::array<std::array<std::uint32_t, 256>, 4> partial{};
  std::size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    ++partial[0][data[i]];
    ++partial[1][data[i + 1]];
    ++partial[2][data[i + 2]];
    ++partial[3][data[i + 3]];
  }
  for (; i < size; ++i) ++partial[0][data[i]];
  std::vector<std::uint32_t> counts(kLiteralCodes, 0);
  for (int s = 0; s < 256; ++s) counts[s] = partial[0][s] + partial[1][s] + partial[2][s] + partial[3][s];
  counts[kEndOfBlock] = 1;
  const std::vector<std::uint8_t> lit_lengths = HuffmanCodeLengths(counts, kMaxCodeBits);
  const std::vector<std::uint32_t> lit_codes = CanonicalCodes(lit_lengths);

  std::vector<std::uint8_t> all_lengths(lit_lengths);
  for (int d = 0; d < kDistanceCodes; ++d) all_lengths.push_back(1);
  const std::vector<CodeLengthSymbol> rle = RunLengthCode(all_lengths);
  std::vector<std::uint32_t> cl_counts(19, 0);
  for (const CodeLengthSymbol& s : rle) ++cl_counts[s.symbol];
  const std::vector<std::uint8_t> cl_lengths = HuffmanCodeLengths(cl_counts, kMaxCodeLengthBits);
  const std::vector<std::uint32_t> cl_codes = CanonicalCodes(cl_lengths);
  int hclen = 19;
  while (hclen > 4 && cl_lengths[kCodeLengthOrder[hclen - 1]] == 0) --hclen;

  bits->Put(final ? 1u : 0u, 1);
  bits->Put(2u, 2);  // BTYPE 10: dynamic Huffman codes
  bits->Put(kLiteralCodes - 257, 5);
  bits->Put(kDistanceCodes - 1, 5);
  bits->Put(static_cast<std::uint32_t>(hclen - 4), 4);
  for (int k = 0; k < hclen; ++k) bits->Put(cl_lengths[kCodeLengthOrder[k]], 3);
  for (const CodeLengthSymbol& s : rle) {
    bits->Put(cl_codes[s.symbol], cl_lengths[s.symbol]);
    if (s.symbol == 16) bits->Put(s.extra, 2);
    if (s.symbol == 17) bits->Put(s.extra, 3);
    if (s.symbol == 18) bits->Put(s.extra, 7);
  }
  // One table word per literal: the code in the low bits, its length above.
  std::array<std::uint32_t, 256> entry{};
  for (int s = 0; s < 256; ++s) entry[s] = lit_codes[s] | (static_cast<std::uint32_t>(lit_lengths[s]) << 16);
  std::size_t k = 0;
  for (; k + 3 <= size; k += 3) {
    const std::uint32_t a = entry[data[k]], b = entry[data[k + 1]], c = entry[data[k + 2]];
    bits->PutThree(a & 0xffffu, a >> 16, b & 0xffffu, b >> 16, c & 0xffffu, c >> 16);
  }
  for (; k < size; ++k) bits->Put(entry[data[k]] & 0xffffu, static_cast<int>(entry[data[k]] >> 16));
  bits->Put(lit_codes[kEndOfBlock], lit_lengths[kEndOfBlock]);
}

void AppendAdler32(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out) {
  const std::uint32_t a = libdeflate_adler32(1, data, size);
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<std::uint8_t>(a >> shift));
}

// CMF 0x78 (deflate, 32 KiB window), FLG 0x01 (no dictionary, fastest; the
// pair a multiple of 31).
void AppendZlibHeader(std::vector<std::uint8_t>* out) {
  out->push_back(0x78);
  out->push_back(0x01);
}

}  // namespace

std::vector<std::uint8_t> HuffmanCodeLengths(const std::vector<std::uint32_t>& counts_in, int max_bits) {
  std::vector<std::uint32_t> counts = counts_in;
  // A code needs two symbols: give unused ones a count of one.
  int used = static_cast<int>(std::count_if(counts.begin(), counts.end(), [](std::uint32_t c) { return c > 0; }));
  for (std::size_t s = 0; s < counts.size() && used < 2; ++s) {
    if (counts[s] == 0) {
      counts[s] = 1;
      ++used;
    }
  }
  while (true) {
    std::vector<std::uint8_t> lengths = UnrestrictedLengths(counts);
    if (*std::max_element(lengths.begin(), lengths.end()) <= max_bits) return lengths;
    // Too deep: flatten the distribution and build again (the counts tend to
    // equal, whose code is log2(n) deep, so this ends).
    for (std::uint32_t& c : counts) {
      if (c > 0) c = (c + 1) / 2;
    }
  }
}

void AppendZlibHuffmanOnly(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out) {
  AppendZlibHeader(out);
  const std::size_t blocks = std::max<std::size_t>(1, (size + kBlockBytes - 1) / kBlockBytes);
  // Bound: 15 bits a literal, ~300 bytes of table per block. The blocks are
  // coded into a buffer the thread keeps (no page faults and no zeroing of
  // a fresh bound-sized vector per frame), then copied once.
  thread_local std::vector<std::uint8_t> scratch;
  const std::size_t bound = size * 2 + blocks * 320 + 16;
  if (scratch.size() < bound) scratch.resize(bound);
  BitWriter bits(scratch.data());
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t offset = b * kBlockBytes;
    const std::size_t n = std::min(kBlockBytes, size - std::min(size, offset));
    WriteBlock(data + offset, n, b + 1 == blocks, &bits);
  }
  std::uint8_t* end = bits.Finish();
  out->insert(out->end(), scratch.data(), end);
  AppendAdler32(data, size, out);
}

void AppendZlibStored(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out) {
  AppendZlibHeader(out);
  constexpr std::size_t kMaxStored = 65535;
  std::size_t offset = 0;
  do {
    const std::size_t n = std::min(kMaxStored, size - offset);
    const bool final = offset + n == size;
    out->push_back(final ? 1 : 0);  // BFINAL, BTYPE 00, then padding to the byte
    out->push_back(static_cast<std::uint8_t>(n));
    out->push_back(static_cast<std::uint8_t>(n >> 8));
    out->push_back(static_cast<std::uint8_t>(~n));
    out->push_back(static_cast<std::uint8_t>(~n >> 8));
    out->insert(out->end(), data + offset, data + offset + n);
    offset += n;
  } while (offset < size);
  AppendAdler32(data, size, out);
}

}  // namespace irtrack::render
