// SPDX-License-Identifier: MIT
#include "render/hdf5_writer.h"

#include <hdf5.h>

#include <cstddef>
#include <cstring>

#include "core/error.h"
#include "render/deflate_huffman.h"

namespace irtrack::render {

namespace fs = std::filesystem;

namespace {

// The deflate filter's level recorded in the file (informative only: the
// chunks arrive compressed; a reader never needs it).
constexpr unsigned kDeflateLevel = 1;

struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~Handle() {
    if (id >= 0) close(id);
  }
};

void WriteAttribute(hid_t owner, const std::string& name, const YAML::Node& value, const fs::path& path);

void WriteStringAttribute(hid_t owner, const std::string& name, const std::string& text) {
  Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, text.empty() ? 1 : text.size());
  H5Tset_strpad(type.id, H5T_STR_NULLTERM);
  Handle space{H5Screate(H5S_SCALAR), H5Sclose};
  Handle attr{H5Acreate2(owner, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attr.id >= 0) H5Awrite(attr.id, type.id, text.c_str());
}

void WriteNumberAttribute(hid_t owner, const std::string& name, const std::vector<double>& values,
                          const std::vector<hsize_t>& dims) {
  Handle space{dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               H5Sclose};
  Handle attr{H5Acreate2(owner, name.c_str(), H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attr.id >= 0) H5Awrite(attr.id, H5T_NATIVE_DOUBLE, values.data());
}

bool AsNumber(const YAML::Node& node, double* value) {
  if (!node.IsScalar()) return false;
  try {
    *value = node.as<double>();
    return true;
  } catch (const YAML::Exception&) {
    return false;
  }
}

// Scalars, vectors and matrices of numbers as float64; other scalars as
// strings; nested maps are the caller's.
void WriteAttribute(hid_t owner, const std::string& name, const YAML::Node& value, const fs::path& path) {
  double number = 0.0;
  if (AsNumber(value, &number)) {
    WriteNumberAttribute(owner, name, {number}, {});
    return;
  }
  if (value.IsScalar()) {
    WriteStringAttribute(owner, name, value.as<std::string>());
    return;
  }
  if (value.IsSequence() && value.size() > 0) {
    std::vector<double> flat;
    const bool matrix = value[0].IsSequence();
    const size_t cols = matrix ? value[0].size() : 1;
    for (const YAML::Node& row : value) {
      if (matrix) {
        if (!row.IsSequence() || row.size() != cols) throw InputError(path.string() + ": attribute " + name + " is ragged");
        for (const YAML::Node& v : row) {
          if (!AsNumber(v, &number)) throw InputError(path.string() + ": attribute " + name + " is not numeric");
          flat.push_back(number);
        }
      } else {
        if (!AsNumber(row, &number)) throw InputError(path.string() + ": attribute " + name + " is not numeric");
        flat.push_back(number);
      }
    }
    if (matrix) {
      WriteNumberAttribute(owner, name, flat, {static_cast<hsize_t>(value.size()), static_cast<hsize_t>(cols)});
    } else {
      WriteNumberAttribute(owner, name, flat, {static_cast<hsize_t>(value.size())});
    }
  }
}

void WriteAttributes(hid_t owner, const YAML::Node& map, const fs::path& path) {
  for (const auto& entry : map) {
    const std::string key = entry.first.as<std::string>();
    if (entry.second.IsMap()) continue;
    WriteAttribute(owner, key, entry.second, path);
  }
}

// Object creation properties without the times HDF5 stamps by default, so a
// dataset written twice is the same bytes.
Handle Untimed(hid_t property_class) {
  Handle plist{H5Pcreate(property_class), H5Pclose};
  H5Pset_obj_track_times(plist.id, false);
  return plist;
}

template <typename T>
void Write1D(hid_t file, const char* name, hid_t file_type, hid_t memory_type, const std::vector<T>& values) {
  const hsize_t n = values.size();
  Handle space{H5Screate_simple(1, &n, nullptr), H5Sclose};
  const Handle dcpl = Untimed(H5P_DATASET_CREATE);
  Handle set{H5Dcreate2(file, name, file_type, space.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT), H5Dclose};
  if (set.id >= 0 && n > 0) H5Dwrite(set.id, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
}

}  // namespace

std::vector<std::uint8_t> CompressFrameChunk(const cv::Mat1w& pixels) {
  const cv::Mat1w data = pixels.isContinuous() ? pixels : pixels.clone();
  const std::size_t n = data.total();
  thread_local std::vector<std::uint8_t> shuffled;
  shuffled.resize(2 * n);
  const std::uint16_t* __restrict p = data.ptr<std::uint16_t>();
  std::uint8_t* __restrict low = shuffled.data();
  std::uint8_t* __restrict high = shuffled.data() + n;
  // HDF5's shuffle of 2-byte little-endian elements: every first (low) byte,
  // then every second (high) byte.
  for (std::size_t i = 0; i < n; ++i) {
    low[i] = static_cast<std::uint8_t>(p[i]);
    high[i] = static_cast<std::uint8_t>(p[i] >> 8);
  }
  std::vector<std::uint8_t> out;
  out.reserve(n);
  AppendZlibHuffmanOnly(shuffled.data(), shuffled.size(), &out);
  return out;
}

Hdf5FrameWriter::Hdf5FrameWriter(const fs::path& path, int rows, int cols, long long num_frames,
                                 const YAML::Node& camera)
    : path_(path), num_frames_(num_frames) {
  if (rows <= 0 || cols <= 0 || num_frames <= 0) {
    throw ConfigError(path.string() + ": an HDF5 frame file needs a positive size and frame count");
  }
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  Check(file_, "cannot create the file");
  const hsize_t dims[3] = {static_cast<hsize_t>(num_frames), static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  const hsize_t chunk[3] = {1, static_cast<hsize_t>(rows), static_cast<hsize_t>(cols)};
  Handle space{H5Screate_simple(3, dims, nullptr), H5Sclose};
  const Handle dcpl = Untimed(H5P_DATASET_CREATE);
  Check(H5Pset_chunk(dcpl.id, 3, chunk), "cannot set the chunk shape");
  Check(H5Pset_shuffle(dcpl.id), "cannot set the shuffle filter");
  Check(H5Pset_deflate(dcpl.id, kDeflateLevel), "cannot set the deflate filter");
  frames_ = H5Dcreate2(file_, "frames", H5T_STD_U16LE, space.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT);
  Check(frames_, "cannot create /frames");
  WriteStringAttribute(frames_, "dimensions", "frame, row (v), column (u)");
  WriteStringAttribute(frames_, "units", "DN (16-bit counts)");
  if (camera.IsMap()) {
    WriteAttributes(file_, camera, path);
    // (A const node's missing key is an invalid node: test it before its type.)
    const YAML::Node sensor = camera["sensor"];
    if (sensor && sensor.IsMap()) {
      const Handle gcpl = Untimed(H5P_GROUP_CREATE);
      Handle group{H5Gcreate2(file_, "sensor", H5P_DEFAULT, gcpl.id, H5P_DEFAULT), H5Gclose};
      Check(group.id, "cannot create /sensor");
      WriteAttributes(group.id, sensor, path);
    }
  }
  WriteStringAttribute(file_, "pixel_convention",
                       "u = column, v = row; the centre of pixel (0,0) is at (0,0); frames[k, v, u]");
  frame_index_.reserve(static_cast<std::size_t>(num_frames));
  t_s_.reserve(static_cast<std::size_t>(num_frames));
  truth_.reserve(static_cast<std::size_t>(num_frames));
}

Hdf5FrameWriter::~Hdf5FrameWriter() {
  if (frames_ >= 0) H5Dclose(frames_);
  if (file_ >= 0) H5Fclose(file_);
}

void Hdf5FrameWriter::Check(long long status, const std::string& what) const {
  if (status < 0) throw InputError(path_.string() + ": HDF5: " + what);
}

void Hdf5FrameWriter::Write(long long frame, double t_s, const std::vector<std::uint8_t>& chunk,
                            const Hdf5TruthRow& truth) {
  if (written_ >= num_frames_) throw RuntimeFailure(path_.string() + ": more frames than the file was made for");
  const hsize_t offset[3] = {static_cast<hsize_t>(written_), 0, 0};
  Check(H5Dwrite_chunk(frames_, H5P_DEFAULT, 0, offset, chunk.size(), chunk.data()),
        "cannot write frame " + std::to_string(frame) + " (disk full?)");
  frame_index_.push_back(frame);
  t_s_.push_back(t_s);
  truth_.push_back(truth);
  ++written_;
}

void Hdf5FrameWriter::Close() {
  if (written_ != num_frames_) {
    throw RuntimeFailure(path_.string() + ": " + std::to_string(written_) + " of " +
                         std::to_string(num_frames_) + " frames written");
  }
  Write1D(file_, "frame", H5T_STD_I64LE, H5T_NATIVE_LLONG, frame_index_);
  Write1D(file_, "t_s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, t_s_);
  {
    Handle row{H5Tcreate(H5T_COMPOUND, sizeof(Hdf5TruthRow)), H5Tclose};
    Handle phase{H5Tcopy(H5T_C_S1), H5Tclose};
    H5Tset_size(phase.id, sizeof(Hdf5TruthRow::phase));
    H5Tset_strpad(phase.id, H5T_STR_NULLTERM);
    H5Tinsert(row.id, "frame", offsetof(Hdf5TruthRow, frame), H5T_NATIVE_LLONG);
    H5Tinsert(row.id, "t_s", offsetof(Hdf5TruthRow, t_s), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "u_px", offsetof(Hdf5TruthRow, u_px), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "v_px", offsetof(Hdf5TruthRow, v_px), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "centroid_u_px", offsetof(Hdf5TruthRow, centroid_u_px), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "centroid_v_px", offsetof(Hdf5TruthRow, centroid_v_px), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "signal_e", offsetof(Hdf5TruthRow, signal_e), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "background_e", offsetof(Hdf5TruthRow, background_e), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "peak_snr", offsetof(Hdf5TruthRow, peak_snr), H5T_NATIVE_DOUBLE);
    H5Tinsert(row.id, "in_fov", offsetof(Hdf5TruthRow, in_fov), H5T_NATIVE_INT8);
    H5Tinsert(row.id, "visible", offsetof(Hdf5TruthRow, visible), H5T_NATIVE_INT8);
    H5Tinsert(row.id, "phase", offsetof(Hdf5TruthRow, phase), phase.id);
    const hsize_t n = truth_.size();
    Handle space{H5Screate_simple(1, &n, nullptr), H5Sclose};
    const Handle dcpl = Untimed(H5P_DATASET_CREATE);
    Handle set{H5Dcreate2(file_, "truth", row.id, space.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT), H5Dclose};
    Check(set.id, "cannot create /truth");
    Check(H5Dwrite(set.id, row.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, truth_.data()), "cannot write /truth");
  }
  Check(H5Dclose(frames_), "cannot close /frames");
  frames_ = -1;
  const herr_t closed = H5Fclose(file_);
  file_ = -1;
  Check(closed, "cannot close the file (disk full?)");
}

}  // namespace irtrack::render
