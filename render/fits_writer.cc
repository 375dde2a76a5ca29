// SPDX-License-Identifier: MIT
#include "render/fits_writer.h"

#include <fitsio.h>

#include <memory>
#include <mutex>

#include "core/error.h"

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
  if (compression == FitsCompression::kRice) {
    fits_set_compression_type(file.get(), RICE_1, &status);
  } else if (compression == FitsCompression::kGzip) {
    fits_set_compression_type(file.get(), GZIP_2, &status);
  }
  if (status != 0) Fail(path, status);
  long naxes[2] = {data.cols, data.rows};
  if (fits_create_img(file.get(), USHORT_IMG, 2, naxes, &status) != 0) Fail(path, status);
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
  const LONGLONG count = static_cast<LONGLONG>(data.total());
  if (fits_write_img(file.get(), TUSHORT, 1, count, const_cast<std::uint16_t*>(data.ptr<std::uint16_t>()),
                     &status) != 0) {
    Fail(path, status);
  }
  fitsfile* done = file.release();
  if (fits_close_file(done, &status) != 0) Fail(path, status);
}

}  // namespace irtrack::render
