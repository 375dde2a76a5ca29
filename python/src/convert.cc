// SPDX-License-Identifier: MIT
#include "python/src/convert.h"

#include <pybind11/stl.h>

#include <Eigen/Dense>

#include <cmath>
#include <cstring>
#include <algorithm>
#include <limits>
#include <map>

namespace irtrack::python {

void RegisterDtypes() {
  PYBIND11_NUMPY_DTYPE(DetectionRow, frame, t_s, u_px, v_px, sigma_u_px, sigma_v_px, cov_uv_px2, flux_e,
                       snr, flags, plume_axis_u_px, plume_axis_v_px);
  PYBIND11_NUMPY_DTYPE(TrackRow, track_id, frame, t_s, u_px, v_px, sigma_u_px, sigma_v_px, cov_uv_px2,
                       flux_e, snr, plume_axis_u_px, plume_axis_v_px);
}

namespace {

py::object ScalarToPython(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  // A quoted scalar ('1', "yes") stays a string.
  if (node.Tag() == "!") return py::str(text);
  if (text == "~" || text == "null" || text == "Null" || text == "NULL" || text.empty()) return py::none();
  if (text == "true" || text == "True" || text == "TRUE") return py::bool_(true);
  if (text == "false" || text == "False" || text == "FALSE") return py::bool_(false);
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const long long integer = std::strtoll(begin, &end, 10);
  if (end != begin && *end == '\0' && errno == 0) return py::int_(integer);
  errno = 0;
  const double number = std::strtod(begin, &end);
  if (end != begin && *end == '\0') {
    // strtod also reads "nan", "inf", hex; YAML spells those .nan, .inf.
    return py::float_(number);
  }
  if (text == ".nan" || text == ".NaN" || text == ".NAN") return py::float_(std::nan(""));
  if (text == ".inf" || text == "+.inf" || text == ".Inf") return py::float_(HUGE_VAL);
  if (text == "-.inf" || text == "-.Inf") return py::float_(-HUGE_VAL);
  return py::str(text);
}

std::string TypeName(const py::handle& value) {
  return py::str(py::type::of(value).attr("__name__")).cast<std::string>();
}

}  // namespace

py::object ToPython(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      py::dict out;
      for (const auto& kv : node) out[py::str(kv.first.as<std::string>())] = ToPython(kv.second);
      return out;
    }
    case YAML::NodeType::Sequence: {
      py::list out;
      for (const auto& item : node) out.append(ToPython(item));
      return out;
    }
    case YAML::NodeType::Scalar:
      return ScalarToPython(node);
    default:
      return py::none();
  }
}

namespace {

// Deeper than any scenario (and than yaml-cpp reads back): a cycle or a runaway structure.
constexpr int kMaxYamlDepth = 200;

YAML::Node ToYamlAt(const py::handle& value, const std::string& where, int depth);

}  // namespace

py::object YamlTextToPython(const std::string& text) { return ToPython(YAML::Load(text)); }

YAML::Node ToYaml(const py::handle& value, const std::string& where) { return ToYamlAt(value, where, 0); }

namespace {

YAML::Node ToYamlAt(const py::handle& value, const std::string& where, int depth) {
  if (depth > kMaxYamlDepth) {
    throw py::value_error(where + ": nested deeper than " + std::to_string(kMaxYamlDepth) +
                          " levels (a dict or list that contains itself?)");
  }
  if (value.is_none()) return YAML::Node(YAML::NodeType::Null);
  if (py::isinstance<py::bool_>(value)) return YAML::Node(value.cast<bool>() ? "true" : "false");
  // NumPy scalars and 0-d arrays: their Python value.
  if (py::hasattr(value, "dtype") && py::hasattr(value, "item") &&
      py::int_(py::getattr(value, "ndim", py::int_(0))).cast<int>() == 0) {
    return ToYamlAt(value.attr("item")(), where, depth + 1);
  }
  if (py::isinstance<py::int_>(value)) return YAML::Node(py::str(value).cast<std::string>());
  if (py::isinstance<py::float_>(value)) {
    const double x = value.cast<double>();
    if (std::isnan(x)) return YAML::Node(".nan");
    if (std::isinf(x)) return YAML::Node(x > 0 ? ".inf" : "-.inf");
    // repr: the shortest text that reads back as the same double.
    return YAML::Node(py::repr(value).cast<std::string>());
  }
  if (py::isinstance<py::str>(value)) {
    return YAML::Node(value.cast<std::string>());
  }
  if (py::isinstance<py::dict>(value)) {
    YAML::Node node(YAML::NodeType::Map);
    for (const auto& kv : py::reinterpret_borrow<py::dict>(value)) {
      if (!py::isinstance<py::str>(kv.first)) {
        throw py::type_error((where.empty() ? std::string("scenario") : where) + ": keys must be str, not " +
                             TypeName(kv.first));
      }
      const std::string key = kv.first.cast<std::string>();
      node[key] = ToYamlAt(kv.second, where.empty() ? key : where + "." + key, depth + 1);
    }
    return node;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) || py::isinstance<py::array>(value)) {
    YAML::Node node(YAML::NodeType::Sequence);
    size_t i = 0;
    for (const auto& item : value) node.push_back(ToYamlAt(item, where + "[" + std::to_string(i++) + "]", depth + 1));
    return node;
  }
  throw py::type_error(where + ": a " + TypeName(value) +
                       " cannot be a scenario value (use dict, list, str, int, float, bool or None)");
}

}  // namespace

FrameView FrameFromArray(const py::handle& object, const std::string& name) {
  if (!py::isinstance<py::array>(object)) {
    throw py::type_error(name + " must be a numpy.ndarray of uint16 or float32, not " + TypeName(object));
  }
  py::array array = py::reinterpret_borrow<py::array>(object);
  if (array.ndim() != 2) {
    throw py::value_error(name + " must be 2-D (height, width); it has shape " +
                          py::str(array.attr("shape")).cast<std::string>());
  }
  const auto rows = array.shape(0), cols = array.shape(1);
  if (rows < 32 || cols < 32 || rows > 32768 || cols > 32768) {
    throw py::value_error(name + " is " + std::to_string(cols) + " x " + std::to_string(rows) +
                          " px; the detector needs 32 to 32768 px a side");
  }
  FrameView view;
  const py::dtype dtype = array.dtype();
  if (dtype.is(py::dtype::of<std::uint16_t>()) || (dtype.kind() == 'u' && dtype.itemsize() == 2)) {
    if (!dtype.attr("isnative").cast<bool>()) {
      throw py::type_error(name + " is big-endian uint16: use frame.astype('=u2')");
    }
    const bool c_contiguous = (array.flags() & py::array::c_style) != 0;
    if (c_contiguous) {
      // No copy: the Mat is a header over the array's buffer.
      view.mat = cv::Mat1w(static_cast<int>(rows), static_cast<int>(cols),
                           const_cast<std::uint16_t*>(static_cast<const std::uint16_t*>(array.data())));
      view.keep = array;
      return view;
    }
    py::array_t<std::uint16_t, py::array::c_style> copy(array);
    view.mat = cv::Mat1w(static_cast<int>(rows), static_cast<int>(cols), copy.mutable_data());
    view.keep = copy;
    return view;
  }
  if (dtype.kind() == 'f' && dtype.itemsize() == 4) {
    if (!dtype.attr("isnative").cast<bool>()) {
      throw py::type_error(name + " is big-endian float32: use frame.astype('=f4')");
    }
    py::array_t<float, py::array::c_style | py::array::forcecast> values(array);
    py::array_t<std::uint16_t> counts({rows, cols});
    const float* in = values.data();
    std::uint16_t* out = counts.mutable_data();
    const size_t n = static_cast<size_t>(rows) * static_cast<size_t>(cols);
    for (size_t i = 0; i < n; ++i) {
      const float x = in[i];
      if (!(x >= 0.0f && x <= 65535.0f)) {
        throw py::value_error(name + "[" + std::to_string(i / cols) + ", " + std::to_string(i % cols) +
                              "] = " + py::repr(py::float_(x)).cast<std::string>() +
                              ": a float32 frame holds counts in DN in [0, 65535] (no NaN)");
      }
      out[i] = static_cast<std::uint16_t>(std::lround(x));
    }
    view.mat = cv::Mat1w(static_cast<int>(rows), static_cast<int>(cols), out);
    view.keep = counts;
    return view;
  }
  throw py::type_error(name + " has dtype " + py::str(static_cast<const py::handle&>(dtype)).cast<std::string>() +
                       "; the detector reads uint16 counts (or float32 counts in DN)");
}

py::array_t<std::uint16_t> NewFrameArray(int rows, int cols, cv::Mat1w* view) {
  py::array_t<std::uint16_t> array({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
  *view = cv::Mat1w(rows, cols, array.mutable_data());
  return array;
}

namespace {

void FillRow(const Detection& d, double* t_s, double* u, double* v, double* su, double* sv, double* cuv,
             double* flux, double* snr, double* au, double* av) {
  *t_s = d.t_s;
  *u = d.pixel.x();
  *v = d.pixel.y();
  *su = std::sqrt(d.pixel_covariance(0, 0));
  *sv = std::sqrt(d.pixel_covariance(1, 1));
  *cuv = d.pixel_covariance(0, 1);
  *flux = d.flux_e;
  *snr = d.snr;
  *au = d.plume_axis_px.x();
  *av = d.plume_axis_px.y();
}

// The field `field` of a structured array, as a contiguous array of T.
template <typename T>
py::array_t<T, py::array::c_style | py::array::forcecast> Column(const py::array& rows, const char* field,
                                                                 const std::string& name, bool required = true) {
  const py::object names = rows.dtype().attr("names");
  bool has = false;
  if (!names.is_none()) {
    for (const auto& n : names) has = has || n.cast<std::string>() == field;
  }
  if (!has) {
    if (!required) return py::array_t<T, py::array::c_style | py::array::forcecast>();
    throw py::value_error(name + " has no field '" + field + "' (a structured array with the columns of " +
                          "detections.csv / tracks.csv, such as irtrack.detect or irtrack.read_tracks return)");
  }
  return py::array_t<T, py::array::c_style | py::array::forcecast>(rows[py::str(field)]);
}

py::array StructuredRows(const py::handle& object, const std::string& name) {
  if (!py::isinstance<py::array>(object)) {
    throw py::type_error(name + " must be a numpy structured array, not " + TypeName(object));
  }
  py::array rows = py::reinterpret_borrow<py::array>(object);
  if (rows.ndim() != 1 || rows.dtype().attr("names").is_none()) {
    throw py::value_error(name + " must be a 1-D structured array (fields frame, t_s, u_px, ...)");
  }
  return rows;
}

std::vector<Detection> RowsToDetections(const py::array& rows, const std::string& camera_id,
                                        const std::string& name, bool with_flags) {
  const auto frame = Column<std::int64_t>(rows, "frame", name);
  const auto t = Column<double>(rows, "t_s", name);
  const auto u = Column<double>(rows, "u_px", name);
  const auto v = Column<double>(rows, "v_px", name);
  const auto su = Column<double>(rows, "sigma_u_px", name);
  const auto sv = Column<double>(rows, "sigma_v_px", name);
  const auto cuv = Column<double>(rows, "cov_uv_px2", name);
  const auto flux = Column<double>(rows, "flux_e", name);
  const auto snr = Column<double>(rows, "snr", name);
  const auto flags = with_flags ? Column<std::uint64_t>(rows, "flags", name, false)
                                : py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>();
  const auto au = Column<double>(rows, "plume_axis_u_px", name, false);
  const auto av = Column<double>(rows, "plume_axis_v_px", name, false);
  const py::ssize_t n = rows.shape(0);
  std::vector<Detection> out(static_cast<size_t>(n));
  for (py::ssize_t i = 0; i < n; ++i) {
    Detection& d = out[static_cast<size_t>(i)];
    d.camera_id = camera_id;
    d.frame_index = frame.at(i);
    d.t_s = t.at(i);
    d.pixel = Eigen::Vector2d(u.at(i), v.at(i));
    // As ReadDetectionRow: the covariance from the sigmas and cov_uv.
    const double s_u = su.at(i), s_v = sv.at(i), c = cuv.at(i);
    d.pixel_covariance << s_u * s_u, c, c, s_v * s_v;
    if (!(std::isfinite(d.t_s) && d.pixel.allFinite() && s_u > 0.0 && s_v > 0.0 &&
          d.pixel_covariance.determinant() > 0.0)) {
      throw py::value_error(name + "[" + std::to_string(i) + "]: t_s, u_px, v_px must be finite and " +
                            "sigma_u_px, sigma_v_px, cov_uv_px2 a positive-definite covariance");
    }
    d.flux_e = flux.at(i);
    d.snr = snr.at(i);
    if (flags.size() > 0) d.flags = static_cast<std::uint32_t>(flags.at(i));
    if (au.size() > 0 && av.size() > 0) d.plume_axis_px = Eigen::Vector2d(au.at(i), av.at(i));
  }
  return out;
}

}  // namespace

py::array DetectionsToArray(const std::vector<Detection>& detections) {
  py::array_t<DetectionRow> out(static_cast<py::ssize_t>(detections.size()));
  DetectionRow* rows = out.mutable_data();
  for (size_t i = 0; i < detections.size(); ++i) {
    const Detection& d = detections[i];
    DetectionRow& r = rows[i];
    r.frame = d.frame_index;
    r.flags = d.flags;
    FillRow(d, &r.t_s, &r.u_px, &r.v_px, &r.sigma_u_px, &r.sigma_v_px, &r.cov_uv_px2, &r.flux_e, &r.snr,
            &r.plume_axis_u_px, &r.plume_axis_v_px);
  }
  return out;
}

std::vector<Detection> DetectionsFromArray(const py::handle& array, const std::string& camera_id,
                                           const std::string& name) {
  return RowsToDetections(StructuredRows(array, name), camera_id, name, /*with_flags=*/true);
}

py::array TracksToArray(const std::vector<Track>& tracks) {
  size_t n = 0;
  for (const Track& t : tracks) n += t.detections.size();
  py::array_t<TrackRow> out(static_cast<py::ssize_t>(n));
  TrackRow* rows = out.mutable_data();
  size_t i = 0;
  for (const Track& t : tracks) {
    for (const Detection& d : t.detections) {
      TrackRow& r = rows[i++];
      r.track_id = t.track_id;
      r.frame = d.frame_index;
      FillRow(d, &r.t_s, &r.u_px, &r.v_px, &r.sigma_u_px, &r.sigma_v_px, &r.cov_uv_px2, &r.flux_e, &r.snr,
              &r.plume_axis_u_px, &r.plume_axis_v_px);
    }
  }
  return out;
}

std::vector<Track> TracksFromArray(const py::handle& array, const std::string& camera_id,
                                   const std::string& name) {
  const py::array rows = StructuredRows(array, name);
  const auto ids = Column<std::int64_t>(rows, "track_id", name);
  const std::vector<Detection> detections = RowsToDetections(rows, camera_id, name, /*with_flags=*/false);
  std::vector<Track> tracks;
  std::map<std::int64_t, size_t> index;
  for (size_t i = 0; i < detections.size(); ++i) {
    const std::int64_t id = ids.at(static_cast<py::ssize_t>(i));
    if (id < 0 || id > std::numeric_limits<int>::max()) {
      throw py::value_error(name + "[" + std::to_string(i) + "]: track_id = " + std::to_string(id) +
                            " must be in [0, 2^31)");
    }
    auto it = index.find(id);
    if (it == index.end()) {
      it = index.emplace(id, tracks.size()).first;
      tracks.push_back(Track{static_cast<int>(id), camera_id, {}});
    }
    tracks[it->second].detections.push_back(detections[i]);
  }
  // Each track's detections by frame, whatever the rows' order (the burn-out
  // and the estimate read them as a time series); a frame twice is an error.
  for (Track& t : tracks) {
    std::stable_sort(t.detections.begin(), t.detections.end(),
                     [](const Detection& a, const Detection& b) { return a.frame_index < b.frame_index; });
    for (size_t i = 1; i < t.detections.size(); ++i) {
      if (t.detections[i].frame_index == t.detections[i - 1].frame_index) {
        throw py::value_error(name + ": track " + std::to_string(t.track_id) + " has frame " +
                              std::to_string(t.detections[i].frame_index) + " twice");
      }
    }
  }
  return tracks;
}

}  // namespace irtrack::python
