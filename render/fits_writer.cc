// SPDX-License-Identifier: MIT
#include "render/fits_writer.h"

#include <fitsio.h>

#include <memory>
#include <mutex>

#include "core/error.h"
#include "render/rice_coder.h"

namespace irtrack::render {

namespace {

// Negative: cfitsio's %G format with this many significant digits.
constexpr int kDoubleDigits = -17;

[[noreturn]] void Fail(const std::filesystem::path& path, int status) {
  char text[FLEN_STATUS] = {0};
  fits_get_errstatus(status, text);
  throw InputError(path.string() + ": cannot write FITS: " + text);
}

}  // namespace

FitsCompression ParseFitsCompression(const std::string& name) {
  if (name == "none") return FitsCompression::kNone;
  if (name == "rice") return FitsCompression::kRice;
  if (name == "gzip") return FitsCompression::kGzip;
  throw ConfigError("--fits-compression: must be one of {none, rice, gzip}, got '" + name + "'");
}

const char* FitsCompressionName(FitsCompression compression) {
  switch (compression) {
    case FitsCompression::kRice:
      return "rice";
    case FitsCompression::kGzip:
      return "gzip";
    case FitsCompression::kNone:
      break;
  }
  return "none";
}

void WriteFitsU16(const std::filesystem::path& path, const cv::Mat1w& pixels,
                  const std::vector<FitsCard>& cards, FitsCompression compression) {
  static std::mutex not_reentrant;
  std::unique_lock<std::mutex> lock(not_reentrant, std::defer_lock);
  if (!fits_is_reentrant()) lock.lock();
  const cv::Mat1w data = pixels.isContinuous() ? pixels : pixels.clone();
  int status = 0;
  fitsfile* raw = nullptr;
  // A leading '!' tells cfitsio to replace an existing file.
  std::string name(1, '!');
  name += path.string();
  if (fits_create_file(&raw, name.c_str(), &status) != 0) Fail(path, status);
  auto closer = [](fitsfile* f) {
    int ignored = 0;
    fits_close_file(f, &ignored);
  };
  std::unique_ptr<fitsfile, decltype(closer)> file(raw, closer);
  // Rice: the tiles coded here (render/rice_coder.h), the table written by
  // cfitsio with the keywords of the tiled-image convention; gzip: cfitsio's.
  const bool rice = compression == FitsCompression::kRice;
  if (compression == FitsCompression::kGzip) fits_set_compression_type(file.get(), GZIP_2, &status);
  if (status != 0) Fail(path, status);
  long naxes[2] = {data.cols, data.rows};
  if (rice) {
    if (fits_create_img(file.get(), SHORT_IMG, 0, naxes, &status) != 0) Fail(path, status);
    char ttype[] = "COMPRESSED_DATA";
    char tform[] = "1PB";
    char* ttypes[] = {ttype};
    char* tforms[] = {tform};
    if (fits_create_tbl(file.get(), BINARY_TBL, data.rows, 1, ttypes, tforms, nullptr, nullptr, &status) != 0) {
      Fail(path, status);
    }
    int yes = 1;
    long long bitpix = 16, naxis = 2, cols = data.cols, rows = data.rows, one = 1, block = kRiceBlockSize,
              bytepix = 2, bzero = 32768;
    fits_write_key(file.get(), TLOGICAL, "ZIMAGE", &yes, "extension contains compressed image", &status);
    fits_write_key(file.get(), TLONGLONG, "ZBITPIX", &bitpix, "data type of original image", &status);
    fits_write_key(file.get(), TLONGLONG, "ZNAXIS", &naxis, "dimension of original image", &status);
    fits_write_key(file.get(), TLONGLONG, "ZNAXIS1", &cols, "length of original image axis", &status);
    fits_write_key(file.get(), TLONGLONG, "ZNAXIS2", &rows, "length of original image axis", &status);
    fits_write_key(file.get(), TLONGLONG, "ZTILE1", &cols, "size of tiles to be compressed", &status);
    fits_write_key(file.get(), TLONGLONG, "ZTILE2", &one, "size of tiles to be compressed", &status);
    fits_write_key(file.get(), TSTRING, "ZCMPTYPE", const_cast<char*>("RICE_1"), "compression algorithm", &status);
    fits_write_key(file.get(), TSTRING, "ZNAME1", const_cast<char*>("BLOCKSIZE"), "compression block size", &status);
    fits_write_key(file.get(), TLONGLONG, "ZVAL1", &block, "pixels per block", &status);
    fits_write_key(file.get(), TSTRING, "ZNAME2", const_cast<char*>("BYTEPIX"), "bytes per pixel", &status);
    fits_write_key(file.get(), TLONGLONG, "ZVAL2", &bytepix, "bytes per pixel", &status);
    fits_write_key(file.get(), TLONGLONG, "BZERO", &bzero, "offset data range to that of unsigned short", &status);
    fits_write_key(file.get(), TLONGLONG, "BSCALE", &one, "default scaling factor", &status);
    if (status != 0) Fail(path, status);
  } else if (fits_create_img(file.get(), USHORT_IMG, 2, naxes, &status) != 0) {
    Fail(path, status);
  }
  for (const FitsCard& card : cards) {
    char* comment = const_cast<char*>(card.comment.c_str());
    char* key = const_cast<char*>(card.key.c_str());
    if (const auto* s = std::get_if<std::string>(&card.value)) {
      fits_update_key(file.get(), TSTRING, key, const_cast<char*>(s->c_str()), comment, &status);
    } else if (const auto* d = std::get_if<double>(&card.value)) {
      // 17 significant digits: doubles round-trip exactly.
      fits_update_key_dbl(file.get(), key, *d, kDoubleDigits, comment, &status);
    } else if (const auto* i = std::get_if<long long>(&card.value)) {
      LONGLONG v = *i;
      fits_update_key(file.get(), TLONGLONG, key, &v, comment, &status);
    } else {
      int v = std::get<bool>(card.value) ? 1 : 0;
      fits_update_key(file.get(), TLOGICAL, key, &v, comment, &status);
    }
    if (status != 0) Fail(path, status);
  }
  if (rice) {
    std::vector<std::int16_t> stored(static_cast<size_t>(data.cols));
    std::vector<std::uint8_t> tile;
    tile.reserve(2 * stored.size() + 64);
    for (int r = 0; r < data.rows; ++r) {
      const std::uint16_t* row = data.ptr<std::uint16_t>(r);
      // The stored value of unsigned data: counts - BZERO.
      for (int u = 0; u < data.cols; ++u) stored[static_cast<size_t>(u)] = static_cast<std::int16_t>(row[u] ^ 0x8000u);
      tile.clear();
      AppendRiceTile16(stored.data(), stored.size(), &tile);
      if (fits_write_col(file.get(), TBYTE, 1, r + 1, 1, static_cast<LONGLONG>(tile.size()), tile.data(),
                         &status) != 0) {
        Fail(path, status);
      }
    }
  } else {
    const LONGLONG count = static_cast<LONGLONG>(data.total());
    if (fits_write_img(file.get(), TUSHORT, 1, count, const_cast<std::uint16_t*>(data.ptr<std::uint16_t>()),
                       &status) != 0) {
      Fail(path, status);
    }
  }
  fitsfile* done = file.release();
  if (fits_close_file(done, &status) != 0) Fail(path, status);
}

}  // namespace irtrack::render
