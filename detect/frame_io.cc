// SPDX-License-Identifier: MIT
#include "detect/frame_io.h"

#include <fitsio.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <fstream>
#include <charconv>
#include <limits>
#include <map>

#include "core/error.h"
#include "detect/hdf5_frames.h"

namespace irtrack::detect {

namespace fs = std::filesystem;

namespace {

constexpr int kMax16 = 65535;

std::string FitsMessage(int status) {
  char text[FLEN_STATUS] = {0};
  fits_get_errstatus(status, text);
  return std::string(text) + " (cfitsio status " + std::to_string(status) + ")";
}

// Closes the file on every path out.
class FitsFile {
 public:
  FitsFile() = default;
  ~FitsFile() {
    if (file_ != nullptr) {
      int status = 0;
      fits_close_file(file_, &status);
    }
  }
  FitsFile(const FitsFile&) = delete;
  FitsFile& operator=(const FitsFile&) = delete;
  fitsfile** out() { return &file_; }
  fitsfile* get() { return file_; }

 private:
  fitsfile* file_ = nullptr;
};

std::string ExtensionLower(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

bool IsFitsExtension(const std::string& ext) {
  return ext == ".fits" || ext == ".fit" || ext == ".fts";
}

}  // namespace

cv::Mat1w ReadPng16(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(path.string() + ": cannot read frame: no such file");
  }
  // The size from the PNG's IHDR before anything is decoded: a header that
  // claims 100000 x 100000 px is refused by CheckFrameSize here, not by an
  // OpenCV assertion (or an allocation) inside imread.
  {
    std::ifstream in(path, std::ios::binary);
    unsigned char head[24] = {0};
    in.read(reinterpret_cast<char*>(head), sizeof(head));
    static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (in.gcount() == sizeof(head) && std::equal(kSignature, kSignature + 8, head) &&
        std::equal(head + 12, head + 16, reinterpret_cast<const unsigned char*>("IHDR"))) {
      const auto be32 = [&](int at) {
        return (static_cast<long long>(head[at]) << 24) | (head[at + 1] << 16) | (head[at + 2] << 8) | head[at + 3];
      };
      CheckFrameSize(path, be32(16), be32(20));
    }
  }
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path.string() + ": cannot decode the image (" + e.err + ")");
  }
  if (image.empty()) {
    throw InputError(path.string() +
                     ": cannot decode the image (corrupt or truncated PNG, or not an image)");
  }
  if (image.channels() != 1) {
    throw InputError(path.string() + ": expected a 1-channel (grayscale) 16-bit image, got " +
                     std::to_string(image.channels()) + " channels");
  }
  if (image.depth() != CV_16U) {
    throw InputError(path.string() + ": expected 16-bit pixels, got " +
                     (image.depth() == CV_8U ? std::string("8-bit") : "depth code " + std::to_string(image.depth())));
  }
  return cv::Mat1w(image);
}

namespace {

// The tile-compression keys cfitsio's decoders trust: a Rice BYTEPIX of 3,
// say, crashes cfitsio 4.2's fits_rdecomp (found by fuzz/frame_readers).
// Values the convention allows: BLOCKSIZE 16 or 32, BYTEPIX 1, 2, 4 or 8,
// tiles of at least one pixel within the image.
void CheckCompressionKeys(fitsfile* file, const fs::path& path) {
  int status = 0;
  char type[FLEN_VALUE] = {0};
  if (fits_read_key(file, TSTRING, "ZCMPTYPE", type, nullptr, &status)) {
    throw InputError(path.string() + ": compressed image without ZCMPTYPE");
  }
  long long znaxis = 0;
  status = 0;
  fits_read_key(file, TLONGLONG, "ZNAXIS", &znaxis, nullptr, &status);
  if (status != 0 || znaxis != 2) {
    throw InputError(path.string() + ": compressed image: ZNAXIS must be 2, got " + std::to_string(znaxis));
  }
  for (int axis = 1; axis <= 2; ++axis) {
    long long length = 0, tile = 1;
    status = 0;
    fits_read_key(file, TLONGLONG, ("ZNAXIS" + std::to_string(axis)).c_str(), &length, nullptr, &status);
    if (status != 0 || length <= 0 || length > (1 << 20)) {
      throw InputError(path.string() + ": compressed image: bad ZNAXIS" + std::to_string(axis));
    }
    status = 0;
    if (fits_read_key(file, TLONGLONG, ("ZTILE" + std::to_string(axis)).c_str(), &tile, nullptr, &status) == 0 &&
        (tile < 1 || tile > length)) {
      throw InputError(path.string() + ": compressed image: ZTILE" + std::to_string(axis) + " = " +
                       std::to_string(tile) + " is outside [1, ZNAXIS" + std::to_string(axis) + "]");
    }
  }
  for (int i = 1; i <= 9; ++i) {
    char name[FLEN_VALUE] = {0};
    status = 0;
    if (fits_read_key(file, TSTRING, ("ZNAME" + std::to_string(i)).c_str(), name, nullptr, &status) != 0) break;
    long long value = 0;
    status = 0;
    fits_read_key(file, TLONGLONG, ("ZVAL" + std::to_string(i)).c_str(), &value, nullptr, &status);
    const std::string key = name;
    const bool bad = status != 0 || (key == "BLOCKSIZE" && value != 16 && value != 32) ||
                     (key == "BYTEPIX" && value != 1 && value != 2 && value != 4 && value != 8);
    if (bad) {
      throw InputError(path.string() + ": compressed image: " + key + " = " + std::to_string(value) +
                       " is not allowed by the tiled-image convention");
    }
  }
}

}  // namespace

LoadedFrame ReadFits(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(path.string() + ": cannot read frame: no such file");
  }
  FitsFile file;
  int status = 0;
  // "[0]" would be parsed as an extension name; open the path as is.
  if (fits_open_diskfile(file.out(), path.c_str(), READONLY, &status)) {
    throw InputError(path.string() + ": cannot open as FITS: " + FitsMessage(status));
  }
  int bitpix = 0, naxis = 0;
  long naxes[3] = {0, 0, 0};
  if (fits_get_img_param(file.get(), 3, &bitpix, &naxis, naxes, &status)) {
    throw InputError(path.string() + ": bad FITS image header: " + FitsMessage(status));
  }
  int num_hdus = 0;
  if (naxis == 0 && fits_get_num_hdus(file.get(), &num_hdus, &status) == 0 && num_hdus > 1) {
    // An empty primary HDU: a tile-compressed image (or an image extension) follows.
    int hdu_type = 0;
    if (fits_movabs_hdu(file.get(), 2, &hdu_type, &status) || hdu_type != IMAGE_HDU) {
      throw InputError(path.string() + ": the primary HDU is empty and the first extension is not an image");
    }
    if (fits_is_compressed_image(file.get(), &status)) CheckCompressionKeys(file.get(), path);
    if (fits_get_img_param(file.get(), 3, &bitpix, &naxis, naxes, &status)) {
      throw InputError(path.string() + ": bad FITS image header: " + FitsMessage(status));
    }
  }
  if (naxis != 2 || naxes[0] <= 0 || naxes[1] <= 0) {
    throw InputError(path.string() + ": expected a 2-D FITS image, got NAXIS = " +
                     std::to_string(naxis));
  }
  int equiv = 0;
  fits_get_img_equivtype(file.get(), &equiv, &status);
  if (!(equiv == USHORT_IMG || equiv == LONG_IMG || equiv == SHORT_IMG || equiv == ULONG_IMG)) {
    throw InputError(path.string() + ": expected 16-bit unsigned (BITPIX 16, BZERO 32768) or "
                     "32-bit integer pixels, got BITPIX = " + std::to_string(bitpix));
  }
  CheckFrameSize(path, naxes[0], naxes[1]);
  const int width = static_cast<int>(naxes[0]);
  const int height = static_cast<int>(naxes[1]);
  LoadedFrame frame;
  frame.image.create(height, width);
  const long long n = static_cast<long long>(width) * height;
  long first[2] = {1, 1};
  int any_null = 0;
  if (equiv == USHORT_IMG) {
    if (fits_read_pix(file.get(), TUSHORT, first, n, nullptr, frame.image.ptr<std::uint16_t>(),
                      &any_null, &status)) {
      throw InputError(path.string() + ": cannot read the pixels (truncated file?): " +
                       FitsMessage(status));
    }
  } else {
    std::vector<long long> values(n);
    if (fits_read_pix(file.get(), TLONGLONG, first, n, nullptr, values.data(), &any_null,
                      &status)) {
      throw InputError(path.string() + ": cannot read the pixels (truncated file?): " +
                       FitsMessage(status));
    }
    for (long long i = 0; i < n; ++i) {
      if (values[i] < 0 || values[i] > kMax16) {
        throw InputError(path.string() + ": pixel value " + std::to_string(values[i]) +
                         " is outside the 16-bit range 0..65535");
      }
      frame.image.ptr<std::uint16_t>()[i] = static_cast<std::uint16_t>(values[i]);
    }
  }
  double t_s = 0.0;
  int key_status = 0;
  if (fits_read_key(file.get(), TDOUBLE, "T_S", &t_s, nullptr, &key_status) == 0) {
    if (!std::isfinite(t_s)) throw InputError(path.string() + ": header T_S is not finite");
    frame.t_s = t_s;
  }
  return frame;
}

LoadedFrame ReadFrame(const fs::path& path) {
  const std::string ext = ExtensionLower(path);
  if (IsFitsExtension(ext)) return ReadFits(path);
  if (ext == ".png") return LoadedFrame{ReadPng16(path), std::nullopt};
  throw InputError(path.string() + ": unknown frame format (expected .png or .fits)");
}

void WriteFits16(const fs::path& path, const cv::Mat1w& image, std::optional<double> t_s,
                 const std::string& camera_id, std::optional<long long> frame_index) {
  std::error_code ec;
  fs::remove(path, ec);
  FitsFile file;
  int status = 0;
  if (fits_create_diskfile(file.out(), path.c_str(), &status)) {
    throw InputError(path.string() + ": cannot create FITS file: " + FitsMessage(status));
  }
  long naxes[2] = {image.cols, image.rows};
  fits_create_img(file.get(), USHORT_IMG, 2, naxes, &status);
  if (t_s) {
    double t = *t_s;
    fits_write_key(file.get(), TDOUBLE, "T_S", &t, "mid-exposure time since epoch [s]", &status);
  }
  if (!camera_id.empty()) {
    fits_write_key(file.get(), TSTRING, "CAMERA", const_cast<char*>(camera_id.c_str()),
                   "camera id", &status);
  }
  if (frame_index) {
    long long f = *frame_index;
    fits_write_key(file.get(), TLONGLONG, "FRAME", &f, "frame index", &status);
  }
  cv::Mat1w contiguous = image.isContinuous() ? image : image.clone();
  long first[2] = {1, 1};
  fits_write_pix(file.get(), TUSHORT, first, static_cast<long long>(image.cols) * image.rows,
                 contiguous.ptr<std::uint16_t>(), &status);
  if (status) throw InputError(path.string() + ": cannot write FITS file: " + FitsMessage(status));
}

FrameFormat ParseFrameFormat(const std::string& name) {
  if (name == "auto") return FrameFormat::kAuto;
  if (name == "png") return FrameFormat::kPng;
  if (name == "fits") return FrameFormat::kFits;
  if (name == "hdf5") return FrameFormat::kHdf5;
  throw ConfigError("--format: must be one of {auto, png, fits, hdf5}, got '" + name + "'");
}

void CheckFrameSize(const fs::path& path, long long width, long long height) {
  if (width < 1 || height < 1 || width > kMaxFrameSide || height > kMaxFrameSide ||
      width * height > kMaxFramePixels) {
    throw InputError(path.string() + ": frame of " + std::to_string(width) + " x " + std::to_string(height) +
                     " px is outside the readers' limits (" + std::to_string(kMaxFrameSide) + " px a side, " +
                     std::to_string(kMaxFramePixels) + " pixels)");
  }
}

LoadedFrame ReadFrame(const FrameFile& frame) {
  if (frame.slot >= 0) return LoadedFrame{ReadHdf5Frame(frame.path, frame.slot), frame.t_s};
  return ReadFrame(frame.path);
}

namespace {

std::vector<FrameFile> ListHdf5(const fs::path& file) {
  const Hdf5FrameList list = ListHdf5Frames(file);
  if (list.frame.empty()) throw InputError(file.string() + ": /frames holds no frame");
  std::vector<FrameFile> frames;
  for (size_t i = 0; i < list.frame.size(); ++i) {
    frames.push_back({list.frame[i], file, static_cast<long long>(i), list.t_s[i]});
  }
  return frames;
}

}  // namespace

std::vector<FrameFile> ListFrames(const fs::path& dir, FrameFormat format) {
  std::error_code ec;
  if (fs::is_regular_file(dir, ec) && IsHdf5Extension(dir)) return ListHdf5(dir);
  const fs::path beside = dir.parent_path() / (dir.filename().string() + ".h5");
  if (format == FrameFormat::kHdf5 || (format == FrameFormat::kAuto && !fs::is_directory(dir, ec))) {
    if (fs::is_regular_file(beside, ec)) return ListHdf5(beside);
    if (format == FrameFormat::kHdf5) {
      throw InputError(dir.string() + ": no HDF5 frames (" + beside.string() + " does not exist)");
    }
  }
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir.string() + ": frame directory does not exist (nor " + beside.filename().string() +
                     " beside it)");
  }
  std::map<long long, fs::path> png, fits;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string ext = ExtensionLower(entry.path());
    const std::string stem = entry.path().stem().string();
    long long index = 0;
    const auto [end, err] = std::from_chars(stem.data(), stem.data() + stem.size(), index);
    if (err != std::errc() || end != stem.data() + stem.size() || index < 0) continue;
    if (ext == ".png") png[index] = entry.path();
    if (IsFitsExtension(ext)) fits[index] = entry.path();
  }
  std::map<long long, fs::path> chosen;
  if (format == FrameFormat::kPng) chosen = png;
  if (format == FrameFormat::kFits) chosen = fits;
  if (format == FrameFormat::kAuto) {
    chosen = png;
    for (const auto& [index, path] : fits) chosen[index] = path;
  }
  if (chosen.empty()) {
    throw InputError(dir.string() + ": no frame files (<frame>.png or <frame>.fits)" +
                     (format == FrameFormat::kAuto ? std::string() : " of the requested format"));
  }
  std::vector<FrameFile> frames;
  for (const auto& [index, path] : chosen) frames.push_back({index, path, -1, std::nullopt});
  return frames;
}

std::vector<long long> MissingFrames(const std::vector<FrameFile>& frames) {
  std::vector<long long> missing;
  if (frames.size() < 2) return missing;
  long long step = std::numeric_limits<long long>::max();
  for (size_t i = 1; i < frames.size(); ++i) step = std::min(step, frames[i].index - frames[i - 1].index);
  for (size_t i = 1; i < frames.size(); ++i) {
    for (long long f = frames[i - 1].index + step; f < frames[i].index; f += step) {
      missing.push_back(f);
    }
  }
  return missing;
}

}  // namespace irtrack::detect
