// SPDX-License-Identifier: MIT
// Conversions between the C++ stages' types and what Python users hold:
// YAML nodes <-> dicts, 2-D NumPy frames <-> cv::Mat1w, Detections and
// Tracks <-> structured arrays with the columns of detections.csv and
// tracks.csv (detect/dataset_io.h), so an array and its file read the same.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <yaml-cpp/yaml.h>

#include <opencv2/core.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "core/detection.h"

namespace irtrack::python {

namespace py = pybind11;

// One row of a detections array: detections.csv's columns, in its order.
struct DetectionRow {
  std::int64_t frame;
  double t_s, u_px, v_px, sigma_u_px, sigma_v_px, cov_uv_px2, flux_e, snr;
  std::uint64_t flags;  // DetectionFlag bits (64-bit: the array has no padding)
  double plume_axis_u_px, plume_axis_v_px;
};
// One row of a tracks array: tracks.csv's columns, in its order.
struct TrackRow {
  std::int64_t track_id;
  std::int64_t frame;
  double t_s, u_px, v_px, sigma_u_px, sigma_v_px, cov_uv_px2, flux_e, snr;
  double plume_axis_u_px, plume_axis_v_px;
};

void RegisterDtypes();

// YAML -> Python: maps to dicts (in order), sequences to lists, plain
// scalars to int, float, bool or None when they read as one, else str.
py::object ToPython(const YAML::Node& node);
// The same of YAML text (what irtrack's YAML writers return).
py::object YamlTextToPython(const std::string& text);
// Python -> YAML (dict, list/tuple, str, bool, int, float, None, NumPy
// scalars and 1-D arrays); `where` names the value in errors (TypeError).
YAML::Node ToYaml(const py::handle& value, const std::string& where);

// A frame the detector can read. A C-contiguous uint16 array is wrapped
// without a copy (`keep` then holds it); any other layout of uint16, and
// float32 counts in [0, 65535] (rounded to the nearest DN), are copied.
// TypeError for other dtypes, ValueError for other shapes or values.
struct FrameView {
  cv::Mat1w mat;
  py::object keep;
};
FrameView FrameFromArray(const py::handle& array, const std::string& name);

// A new uint16 array of rows x cols and a cv::Mat1w header over its data.
py::array_t<std::uint16_t> NewFrameArray(int rows, int cols, cv::Mat1w* view);

py::array DetectionsToArray(const std::vector<Detection>& detections);
std::vector<Detection> DetectionsFromArray(const py::handle& array, const std::string& camera_id,
                                           const std::string& name);
py::array TracksToArray(const std::vector<Track>& tracks);
// Rows grouped by track_id in order of first appearance.
std::vector<Track> TracksFromArray(const py::handle& array, const std::string& camera_id,
                                   const std::string& name);


}  // namespace irtrack::python
