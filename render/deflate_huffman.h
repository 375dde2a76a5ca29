// SPDX-License-Identifier: MIT
// A zlib stream (RFC 1950) of Huffman-only deflate blocks (RFC 1951): every
// byte a literal, one dynamic Huffman table per 64 KiB block, no string
// matching. Any inflater (zlib, libpng, OpenCV, HDF5's deflate filter,
// h5py, astropy) reads it.
//
// Why written here (docs/datasets.md): a rendered frame is sensor noise on a
// smooth background; there are no repeated strings for LZ77 to find, and the
// whole gain is the entropy coding of the bytes. zlib's Z_HUFFMAN_ONLY codes
// ~120 MB/s on this machine and libdeflate (no Huffman-only mode) ~200 MB/s
// at its level 1; this coder does ~0.7 GB/s for the same size within 1 %,
// which is what lets a 2-core machine write PNG and HDF5 datasets at the
// renderer's speed (issue 24).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace irtrack::render {

// Appends to `out` the zlib stream of data[0, size).
void AppendZlibHuffmanOnly(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out);

// Appends to `out` the zlib stream of data[0, size) as stored (uncompressed)
// blocks.
void AppendZlibStored(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>* out);

// Canonical code lengths (<= max_bits) of a Huffman code for `counts`
// (zero count: length 0). At least two symbols get a length, so the code is
// complete. Exposed for the tests.
std::vector<std::uint8_t> HuffmanCodeLengths(const std::vector<std::uint32_t>& counts, int max_bits);

}  // namespace irtrack::render
