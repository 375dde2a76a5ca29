// SPDX-License-Identifier: MIT
// The Rice coder of the FITS tiled-image convention (RICE_1: White,
// Greenfield, Pence & Tody; cfitsio's fits_rcomp_short), 16-bit pixels,
// blocks of 32: the first pixel in 16 bits, then per block a 4-bit code
// (fs + 1; 0 for a block of equal pixels, 15 for raw 16-bit differences)
// and each difference to the previous pixel, zigzag-mapped, as fs low bits
// behind a unary high part. Any FITS reader decodes it (cfitsio, astropy's
// CompImageHDU, fpack/funpack).
//
// Why written here (docs/datasets.md): cfitsio's own coder takes ~7 ms of
// the ~12.5 ms it spends on a 1280 x 960 frame, which caps a 2-core machine
// at ~130 frames/s; this one emits a sample's unary and low bits in one
// write into a 64-bit accumulator. cfitsio still writes the file (the
// BINTABLE, its heap and every header card): render/fits_writer.cc.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace irtrack::render {

constexpr int kRiceBlockSize = 32;

// Appends the Rice code of `values` (the tile's signed 16-bit pixels, FITS's
// stored values: counts - 32768 for unsigned data) to `out`.
void AppendRiceTile16(const std::int16_t* values, std::size_t count, std::vector<std::uint8_t>* out);

}  // namespace irtrack::render
