// SPDX-License-Identifier: MIT
#include "detect/hdf5_frames.h"

#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>

#include <sys/stat.h>
#include <string>

#include "core/error.h"
#include "detect/frame_io.h"

namespace irtrack::detect {

namespace fs = std::filesystem;

namespace {

std::mutex& Hdf5Lock() {
  static std::mutex lock;
  return lock;
}

// What the file on disk is: a file rewritten or replaced under the same
// path (a dataset rendered again) is opened again, not read from the old
// handles.
struct FileIdentity {
  dev_t device = 0;
  ino_t inode = 0;
  off_t size = 0;
  long long mtime_ns = 0;
  bool operator==(const FileIdentity&) const = default;
};

bool Identify(const fs::path& path, FileIdentity* id) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  id->device = st.st_dev;
  id->inode = st.st_ino;
  id->size = st.st_size;
  id->mtime_ns = static_cast<long long>(st.st_mtim.tv_sec) * 1000000000LL + st.st_mtim.tv_nsec;
  return true;
}

struct OpenFile {
  FileIdentity identity;
  hid_t file = -1;
  hid_t frames = -1;
  int rows = 0, cols = 0;
  long long count = 0;
  bool raw_chunks = false;  // shuffle + deflate, one uint16 frame per chunk
  ~OpenFile() {
    if (frames >= 0) H5Dclose(frames);
    if (file >= 0) H5Fclose(file);
  }
};

[[noreturn]] void Fail(const fs::path& path, const std::string& what) {
  throw InputError(path.string() + ": " + what);
}

std::map<std::string, std::unique_ptr<OpenFile>>& OpenFiles() {
  static std::map<std::string, std::unique_ptr<OpenFile>> files;
  return files;
}

// Under the lock: the file's handles, opened once per process.
OpenFile& Open(const fs::path& path) {
  std::map<std::string, std::unique_ptr<OpenFile>>& files = OpenFiles();
  const std::string key = fs::absolute(path).lexically_normal().string();
  FileIdentity identity;
  const bool exists = Identify(path, &identity);
  auto found = files.find(key);
  if (found != files.end()) {
    if (exists && found->second->identity == identity) return *found->second;
    files.erase(found);  // gone or replaced since it was opened
  }
  std::error_code ec;
  if (!exists || !fs::is_regular_file(path, ec)) Fail(path, "cannot read frames: no such file");
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are reported as exceptions
  auto f = std::make_unique<OpenFile>();
  f->identity = identity;
  f->file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f->file < 0) Fail(path, "not an HDF5 file (or unreadable)");
  if (H5Lexists(f->file, "frames", H5P_DEFAULT) <= 0) Fail(path, "no dataset /frames (frame, row, column)");
  f->frames = H5Dopen2(f->file, "frames", H5P_DEFAULT);
  if (f->frames < 0) Fail(path, "/frames is not a dataset");
  const hid_t space = H5Dget_space(f->frames);
  hsize_t dims[3] = {0, 0, 0};
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank == 3) H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  if (rank != 3 || dims[1] == 0 || dims[2] == 0) {
    Fail(path, "/frames must be 3-D (frame, row, column), got rank " + std::to_string(rank));
  }
  const hid_t type = H5Dget_type(f->frames);
  const bool integer = H5Tget_class(type) == H5T_INTEGER;
  const bool u16le = H5Tequal(type, H5T_STD_U16LE) > 0;
  H5Tclose(type);
  if (!integer) Fail(path, "/frames must hold integers (16-bit counts)");
  CheckFrameSize(path, static_cast<long long>(std::min<hsize_t>(dims[2], 1ULL << 40)),
                 static_cast<long long>(std::min<hsize_t>(dims[1], 1ULL << 40)));
  if (dims[0] > (1ULL << 32)) Fail(path, "/frames claims " + std::to_string(dims[0]) + " frames");
  f->count = static_cast<long long>(dims[0]);
  f->rows = static_cast<int>(dims[1]);
  f->cols = static_cast<int>(dims[2]);
  const hid_t dcpl = H5Dget_create_plist(f->frames);
  if (u16le && H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_nfilters(dcpl) == 2) {
    hsize_t chunk[3] = {0, 0, 0};
    H5Pget_chunk(dcpl, 3, chunk);
    unsigned flags = 0;
    size_t n = 0;
    const H5Z_filter_t first = H5Pget_filter2(dcpl, 0, &flags, &n, nullptr, 0, nullptr, nullptr);
    const H5Z_filter_t second = H5Pget_filter2(dcpl, 1, &flags, &n, nullptr, 0, nullptr, nullptr);
    f->raw_chunks = first == H5Z_FILTER_SHUFFLE && second == H5Z_FILTER_DEFLATE && chunk[0] == 1 &&
                    chunk[1] == dims[1] && chunk[2] == dims[2];
  }
  H5Pclose(dcpl);
  OpenFile& ref = *f;
  files.emplace(key, std::move(f));
  return ref;
}

template <typename T>
bool ReadVector(hid_t file, const char* name, hid_t memory_type, long long count, std::vector<T>* out) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) return false;
  const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
  if (set < 0) return false;
  const hid_t space = H5Dget_space(set);
  const bool ok = H5Sget_simple_extent_ndims(space) == 1 &&
                  H5Sget_simple_extent_npoints(space) == static_cast<hssize_t>(count);
  H5Sclose(space);
  out->resize(static_cast<size_t>(count));
  const bool read = ok && H5Dread(set, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()) >= 0;
  H5Dclose(set);
  return read;
}

}  // namespace

void CloseHdf5Frames() {
  std::lock_guard<std::mutex> lock(Hdf5Lock());
  OpenFiles().clear();
}

bool IsHdf5Extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".h5" || ext == ".hdf5" || ext == ".he5";
}

Hdf5FrameList ListHdf5Frames(const fs::path& path) {
  std::lock_guard<std::mutex> lock(Hdf5Lock());
  OpenFile& f = Open(path);
  Hdf5FrameList list;
  list.rows = f.rows;
  list.cols = f.cols;
  if (!ReadVector(f.file, "frame", H5T_NATIVE_LLONG, f.count, &list.frame)) {
    list.frame.resize(static_cast<size_t>(f.count));
    for (long long i = 0; i < f.count; ++i) list.frame[static_cast<size_t>(i)] = i;
  }
  std::vector<double> t;
  list.t_s.assign(static_cast<size_t>(f.count), std::nullopt);
  if (ReadVector(f.file, "t_s", H5T_NATIVE_DOUBLE, f.count, &t)) {
    for (size_t i = 0; i < t.size(); ++i) {
      if (!std::isfinite(t[i])) Fail(path, "/t_s[" + std::to_string(i) + "] is not finite");
      list.t_s[i] = t[i];
    }
  }
  for (size_t i = 1; i < list.frame.size(); ++i) {
    if (list.frame[i] <= list.frame[i - 1]) Fail(path, "/frame must increase (slice " + std::to_string(i) + ")");
  }
  if (!list.frame.empty() && list.frame.front() < 0) Fail(path, "/frame holds a negative index");
  return list;
}

cv::Mat1w ReadHdf5Frame(const fs::path& path, long long slot) {
  const std::string where = "frame slot " + std::to_string(slot);
  std::vector<std::uint8_t> raw;
  cv::Mat1w image;
  std::uint32_t filter_mask = 0;
  {
    std::lock_guard<std::mutex> lock(Hdf5Lock());
    OpenFile& f = Open(path);
    if (slot < 0 || slot >= f.count) Fail(path, where + " is outside the " + std::to_string(f.count) + " slices");
    image.create(f.rows, f.cols);
    const hsize_t offset[3] = {static_cast<hsize_t>(slot), 0, 0};
    if (f.raw_chunks) {
      hsize_t bytes = 0;
      if (H5Dget_chunk_storage_size(f.frames, offset, &bytes) < 0 || bytes == 0) {
        Fail(path, where + ": chunk missing (file not complete?)");
      }
      raw.resize(bytes);
      if (H5Dread_chunk(f.frames, H5P_DEFAULT, offset, &filter_mask, raw.data()) < 0) {
        Fail(path, where + ": cannot read the chunk (truncated file?)");
      }
    } else {
      const hsize_t count[3] = {1, static_cast<hsize_t>(f.rows), static_cast<hsize_t>(f.cols)};
      const hid_t file_space = H5Dget_space(f.frames);
      H5Sselect_hyperslab(file_space, H5S_SELECT_SET, offset, nullptr, count, nullptr);
      const hid_t memory_space = H5Screate_simple(3, count, nullptr);
      // Read as int32 to refuse values outside 16 bits rather than wrap them.
      std::vector<std::int32_t> values(image.total());
      const herr_t status =
          H5Dread(f.frames, H5T_NATIVE_INT32, memory_space, file_space, H5P_DEFAULT, values.data());
      H5Sclose(memory_space);
      H5Sclose(file_space);
      if (status < 0) Fail(path, where + ": cannot read the pixels");
      for (size_t i = 0; i < values.size(); ++i) {
        if (values[i] < 0 || values[i] > 65535) {
          Fail(path, where + ": pixel value " + std::to_string(values[i]) + " is outside 0..65535");
        }
        image.ptr<std::uint16_t>()[i] = static_cast<std::uint16_t>(values[i]);
      }
      return image;
    }
  }
  // Outside the lock: inflate, then undo the byte shuffle.
  const size_t n = image.total();
  std::vector<std::uint8_t> shuffled;
  const std::uint8_t* bytes = raw.data();
  const bool shuffle = (filter_mask & 1u) == 0;
  const bool deflate = (filter_mask & 2u) == 0;
  if (deflate) {
    shuffled.resize(2 * n);
    uLongf size = static_cast<uLongf>(shuffled.size());
    if (uncompress(shuffled.data(), &size, raw.data(), static_cast<uLong>(raw.size())) != Z_OK || size != 2 * n) {
      Fail(path, where + ": corrupt deflate chunk");
    }
    bytes = shuffled.data();
  } else if (raw.size() != 2 * n) {
    Fail(path, where + ": chunk has " + std::to_string(raw.size()) + " bytes, expected " + std::to_string(2 * n));
  }
  std::uint16_t* out = image.ptr<std::uint16_t>();
  if (shuffle) {
    for (size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint16_t>(bytes[i] | (bytes[n + i] << 8));
  } else {
    for (size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint16_t>(bytes[2 * i] | (bytes[2 * i + 1] << 8));
  }
  return image;
}

}  // namespace irtrack::detect
