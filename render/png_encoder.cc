// SPDX-License-Identifier: MIT
#include "render/png_encoder.h"

#include <libdeflate.h>
#include <zlib.h>

#include <algorithm>
#include <string>

#include "core/error.h"
#include "render/deflate_huffman.h"

namespace irtrack::render {

namespace {

constexpr std::uint8_t kFilterNone = 0;
constexpr std::uint8_t kFilterSub = 1;

void PutBigEndian32(std::uint32_t v, std::vector<std::uint8_t>* out) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<std::uint8_t>(v >> shift));
}

// Length, type, data, CRC-32 of type and data (PNG 5.3).
void PutChunk(const char type[4], const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out) {
  PutBigEndian32(static_cast<std::uint32_t>(size), out);
  const std::size_t type_at = out->size();
  out->insert(out->end(), type, type + 4);
  if (size > 0) out->insert(out->end(), data, data + size);
  PutBigEndian32(libdeflate_crc32(0, out->data() + type_at, size + 4), out);
}

// The filtered scanlines: a filter byte, then the big-endian samples (Sub:
// each byte minus the byte two before it, modulo 256).
// Into a buffer the thread keeps from frame to frame.
const std::vector<std::uint8_t>& Scanlines(const cv::Mat1w& pixels, std::uint8_t filter) {
  const int width = pixels.cols;
  const std::size_t stride = 1 + 2 * static_cast<std::size_t>(width);
  thread_local std::vector<std::uint8_t> raw;
  raw.resize(stride * static_cast<std::size_t>(pixels.rows));
  for (int r = 0; r < pixels.rows; ++r) {
    const std::uint16_t* row = pixels.ptr<std::uint16_t>(r);
    std::uint8_t* out = raw.data() + stride * static_cast<std::size_t>(r);
    out[0] = filter;
    ++out;
    if (filter == kFilterSub) {
      std::uint16_t previous = 0;
      for (int x = 0; x < width; ++x) {
        const std::uint16_t p = row[x];
        out[2 * x] = static_cast<std::uint8_t>((p >> 8) - (previous >> 8));
        out[2 * x + 1] = static_cast<std::uint8_t>(p - previous);
        previous = p;
      }
    } else {
      for (int x = 0; x < width; ++x) {
        out[2 * x] = static_cast<std::uint8_t>(row[x] >> 8);
        out[2 * x + 1] = static_cast<std::uint8_t>(row[x]);
      }
    }
  }
  return raw;
}

std::vector<std::uint8_t> ZlibDeflate(const std::vector<std::uint8_t>& raw, int level) {
  z_stream z{};
  if (deflateInit2(&z, level, Z_DEFLATED, 15, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    throw RuntimeFailure("PNG encoding: zlib deflateInit2 failed");
  }
  std::vector<std::uint8_t> out(deflateBound(&z, raw.size()));
  z.next_in = const_cast<Bytef*>(raw.data());
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (status != Z_STREAM_END) throw RuntimeFailure("PNG encoding: zlib deflate failed");
  return out;
}

}  // namespace

std::vector<std::uint8_t> EncodePng16(const cv::Mat1w& pixels, int level) {
  std::vector<std::uint8_t> png;
  EncodePng16(pixels, level, &png);
  return png;
}

void EncodePng16(const cv::Mat1w& pixels, int level, std::vector<std::uint8_t>* out) {
  if (level < 0 || level > 9) {
    throw ConfigError("png compression must be in [0, 9], got " + std::to_string(level));
  }
  if (pixels.empty()) throw ConfigError("PNG encoding: empty image");
  const std::vector<std::uint8_t>& raw = Scanlines(pixels, level == 0 ? kFilterNone : kFilterSub);
  std::vector<std::uint8_t>& png = *out;
  png.clear();
  png.reserve((level == 0 ? raw.size() + raw.size() / 8192 : raw.size() / 2) + 64);
  static const std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.insert(png.end(), kSignature, kSignature + 8);
  std::vector<std::uint8_t> header;
  PutBigEndian32(static_cast<std::uint32_t>(pixels.cols), &header);
  PutBigEndian32(static_cast<std::uint32_t>(pixels.rows), &header);
  header.insert(header.end(), {16, 0, 0, 0, 0});  // 16 bit, greyscale, deflate, adaptive filters, no interlace
  PutChunk("IHDR", header.data(), header.size(), &png);
  // One IDAT chunk holding the whole zlib stream, coded in place (a chunk
  // may hold up to 2^31 - 1 bytes; every decoder joins IDATs anyway).
  const std::size_t length_at = png.size();
  PutBigEndian32(0, &png);
  png.insert(png.end(), {'I', 'D', 'A', 'T'});
  const std::size_t data_at = png.size();
  if (level == 0) {
    AppendZlibStored(raw.data(), raw.size(), &png);
  } else if (level == 1) {
    AppendZlibHuffmanOnly(raw.data(), raw.size(), &png);
  } else {
    const std::vector<std::uint8_t> z = ZlibDeflate(raw, level);
    png.insert(png.end(), z.begin(), z.end());
  }
  const std::size_t size = png.size() - data_at;
  if (size > 0x7fffffffu) throw RuntimeFailure("PNG encoding: image too large for one IDAT chunk");
  for (int k = 0; k < 4; ++k) png[length_at + k] = static_cast<std::uint8_t>(size >> (24 - 8 * k));
  PutBigEndian32(libdeflate_crc32(0, png.data() + data_at - 4, size + 4), &png);
  PutChunk("IEND", nullptr, 0, &png);
}

}  // namespace irtrack::render
