// SPDX-License-Identifier: MIT
// irtrack.Detector, detect, Tracker, find_burnout and the readers of the
// detector's files and of frames (PNG, FITS, HDF5).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <functional>
#include <map>

#include "core/config_reader.h"
#include "detect/burnout.h"
#include "detect/centroid_detector.h"
#include "detect/dataset_io.h"
#include "detect/frame_io.h"
#include "detect/hdf5_frames.h"
#include "detect/tracker.h"
#include "python/src/convert.h"
#include "python/src/handles.h"
#include "sim/truth_io.h"

namespace irtrack::python {

namespace {

// Keyword options onto a C++ options struct: each name a setter; an unknown
// name is a TypeError naming the nearest known one, as Python's own.
template <typename Options>
using Setters = std::map<std::string, std::function<void(Options*, const py::handle&)>>;

template <typename Options>
void ApplyOptions(const Setters<Options>& setters, const py::kwargs& kwargs, const std::string& where,
                  Options* options) {
  for (const auto& kv : kwargs) {
    const std::string key = kv.first.cast<std::string>();
    const auto it = setters.find(key);
    if (it == setters.end()) {
      std::string best;
      size_t best_distance = 3;
      std::string known;
      for (const auto& s : setters) {
        known += (known.empty() ? "" : ", ") + s.first;
        const size_t d = EditDistance(key, s.first);
        if (d < best_distance) best_distance = d, best = s.first;
      }
      throw py::type_error(where + "() got an unexpected keyword argument '" + key + "'" +
                           (best.empty() ? "" : " (did you mean '" + best + "'?)") + "; it takes " + known);
    }
    try {
      it->second(options, kv.second);
    } catch (const py::cast_error&) {
      throw py::type_error(where + "(): " + key + " has the wrong type (" +
                           py::str(py::type::of(kv.second).attr("__name__")).cast<std::string>() + ")");
    }
  }
}

#define IRTRACK_OPTION(Struct, field, member) \
  {#field, [](Struct* o, const py::handle& v) { o->member = v.cast<decltype(o->member)>(); }}

const Setters<detect::DetectOptions>& DetectSetters() {
  using O = detect::DetectOptions;
  static const Setters<O> setters = {
      IRTRACK_OPTION(O, threshold_snr, threshold_snr),
      IRTRACK_OPTION(O, min_snr, min_snr),
      IRTRACK_OPTION(O, calibrate_snr, calibrate_snr),
      IRTRACK_OPTION(O, matched_filter_radius_sigma, matched_filter_radius_sigma),
      IRTRACK_OPTION(O, local_background_bin_px, local_background_bin_px),
      IRTRACK_OPTION(O, local_background_ring_bins, local_background_ring_bins),
      IRTRACK_OPTION(O, deblend_min_dip_snr, deblend_min_dip_snr),
      IRTRACK_OPTION(O, deblend_min_dip_fraction, deblend_min_dip_fraction),
      IRTRACK_OPTION(O, fit_half_width_sigma, fit_half_width_sigma),
      IRTRACK_OPTION(O, min_fit_half_width_px, min_fit_half_width_px),
      IRTRACK_OPTION(O, fit_sigma, fit.fit_sigma),
      IRTRACK_OPTION(O, background_prior, background_prior),
      IRTRACK_OPTION(O, local_gradient, local_gradient),
      IRTRACK_OPTION(O, extended_chi2_per_dof, extended_chi2_per_dof),
      IRTRACK_OPTION(O, extended_width_ratio, extended_width_ratio),
      IRTRACK_OPTION(O, footprint_sigma_floor_px, footprint_sigma_floor_px),
      IRTRACK_OPTION(O, plume_fit, plume_fit),
      IRTRACK_OPTION(O, shape_chi2_sigma, shape_chi2_sigma),
      IRTRACK_OPTION(O, sharp_reject_sigma, sharp_reject_sigma),
      IRTRACK_OPTION(O, max_sources_per_frame, max_sources_per_frame),
      IRTRACK_OPTION(O, max_component_extent_px, max_component_extent_px),
      IRTRACK_OPTION(O, limb_exclusion_px, limb_exclusion_px),
      IRTRACK_OPTION(O, curvature_box_bins, curvature_box_bins),
  };
  return setters;
}

const Setters<detect::TrackerOptions>& TrackerSetters() {
  using O = detect::TrackerOptions;
  static const Setters<O> setters = {
      IRTRACK_OPTION(O, gate_chi2, gate_chi2),
      IRTRACK_OPTION(O, accel_noise_px2_s3, accel_noise_px2_s3),
      IRTRACK_OPTION(O, initial_speed_sigma_px_s, initial_speed_sigma_px_s),
      IRTRACK_OPTION(O, measurement_floor_px, measurement_floor_px),
      IRTRACK_OPTION(O, confirm_hits, confirm_hits),
      IRTRACK_OPTION(O, confirm_window_frames, confirm_window_frames),
      IRTRACK_OPTION(O, min_speed_px_s, min_speed_px_s),
      IRTRACK_OPTION(O, min_displacement_px, min_displacement_px),
      IRTRACK_OPTION(O, motion_chi2, motion_chi2),
      IRTRACK_OPTION(O, max_coast_s, max_coast_s),
      IRTRACK_OPTION(O, max_coast_frames, max_coast_frames),
      IRTRACK_OPTION(O, stationary_min_duration_s, stationary_min_duration_s),
  };
  return setters;
}

const Setters<detect::BurnoutOptions>& BurnoutSetters() {
  using O = detect::BurnoutOptions;
  static const Setters<O> setters = {
      IRTRACK_OPTION(O, min_drop_log10, min_drop_log10),
      IRTRACK_OPTION(O, min_samples_each_side, min_samples_each_side),
      IRTRACK_OPTION(O, max_join_gap_s, max_join_gap_s),
      IRTRACK_OPTION(O, max_join_distance_px, max_join_distance_px),
      IRTRACK_OPTION(O, min_followed_s, min_followed_s),
      IRTRACK_OPTION(O, subframe_timing, subframe_timing),
      IRTRACK_OPTION(O, integration_time_s, integration_time_s),
  };
  return setters;
}

#undef IRTRACK_OPTION

// A detector and its scratch buffers for one camera, reused frame to frame.
class DetectorHandle {
 public:
  DetectorHandle(std::shared_ptr<CameraHandle> camera, const py::kwargs& kwargs)
      : camera_(std::move(camera)) {
    ApplyOptions(DetectSetters(), kwargs, "Detector", &options_);
    options_.Validate();
    if (!(camera_->description.psf_sigma_px > 0.0)) {
      throw py::value_error("camera " + camera_->description.id +
                            ": psf_sigma_px is unknown (no sensor block): give it to irtrack.Camera");
    }
    detector_ = std::make_unique<detect::CentroidDetector>(options_);
    limb_ = camera_->LimbMask(options_.limb_exclusion_px);
  }

  py::array Detect(const py::handle& frame, long long frame_index, std::optional<double> t_s) {
    const FrameView view = FrameFromArray(frame, "frame");
    const detect::CameraDescription& camera = camera_->description;
    if (view.mat.cols != camera.width_px || view.mat.rows != camera.height_px) {
      throw py::value_error("frame is " + std::to_string(view.mat.cols) + " x " + std::to_string(view.mat.rows) +
                            " px, camera " + camera.id + " is " + std::to_string(camera.width_px) + " x " +
                            std::to_string(camera.height_px));
    }
    if (t_s && !std::isfinite(*t_s)) throw py::value_error("t_s must be finite");
    std::unique_lock<std::mutex> lock(busy_, std::try_to_lock);
    if (!lock.owns_lock()) {
      throw py::value_error("this Detector is in use by another thread: make one Detector per thread");
    }
    detect::FrameInfo info = detect::MakeFrameInfo(camera, frame_index, t_s);
    if (!limb_->empty()) info.exclusion_mask = limb_.get();
    std::vector<Detection> detections;
    {
      py::gil_scoped_release release;
      detections = detector_->Detect(view.mat, info);
    }
    return DetectionsToArray(detections);
  }

  const std::shared_ptr<CameraHandle>& camera() const { return camera_; }

 private:
  std::shared_ptr<CameraHandle> camera_;
  detect::DetectOptions options_;
  std::unique_ptr<detect::CentroidDetector> detector_;
  std::shared_ptr<const cv::Mat1b> limb_;
  std::mutex busy_;
};

// A Tracker with the checks a Python caller needs (frames in order, one
// thread at a time).
struct TrackerHandle {
  TrackerHandle(const std::string& id, const detect::TrackerOptions& options)
      : camera_id(id), tracker(id, options) {}
  std::string camera_id;
  detect::Tracker tracker;
  long long last_frame = 0;
  long long frames = 0;
  std::mutex busy;
};

py::dict BurnoutDict(const detect::BurnoutEstimate& b) {
  py::dict d;
  d["found"] = b.found;
  d["method"] = b.method;
  d["t_s"] = b.t_s;
  d["sigma_s"] = b.sigma_s;
  d["drop_log10"] = b.drop_log10;
  d["level_before_log10_e"] = b.level_before_log10_e;
  d["level_after_log10_e"] = b.level_after_log10_e;
  d["last_bright_frame"] = b.last_bright_frame;
  d["first_dim_frame"] = b.first_dim_frame;
  return d;
}

std::string PathText(const py::handle& item, const std::string& what) {
  if (py::isinstance<py::str>(item) || py::hasattr(item, "__fspath__")) {
    return py::str(py::module_::import("os").attr("fspath")(item)).cast<std::string>();
  }
  throw py::type_error(what + " must be a path (str or os.PathLike), not " +
                       py::str(py::type::of(item).attr("__name__")).cast<std::string>());
}

detect::FrameFile FrameFileFrom(const py::handle& item) {
  detect::FrameFile f;
  if (py::isinstance<py::dict>(item)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(item);
    if (!d.contains("path")) throw py::value_error("frame: a dict needs 'path' (an item of list_frames)");
    f.path = PathText(d["path"], "frame['path']");
    try {
      f.index = d.contains("index") ? d["index"].cast<long long>() : 0;
      f.slot = d.contains("slot") && !d["slot"].is_none() ? d["slot"].cast<long long>() : -1;
      if (d.contains("t_s") && !d["t_s"].is_none()) f.t_s = d["t_s"].cast<double>();
    } catch (const py::cast_error&) {
      throw py::type_error("frame: 'index' and 'slot' must be integers and 't_s' a number");
    }
  } else {
    f.path = PathText(item, "frame");
  }
  if (f.slot < 0 && detect::IsHdf5Extension(f.path)) {
    throw py::value_error(f.path.string() + ": an HDF5 file holds many frames: give an item of "
                          "list_frames(path) (with its 'slot')");
  }
  return f;
}

}  // namespace

void BindDetect(py::module_& m) {
  py::class_<DetectorHandle>(m, "Detector", R"doc(
The point-source detector for one camera, with its scratch buffers reused
from frame to frame (one per thread). Keyword options are DetectOptions'
fields: threshold_snr, min_snr, limb_exclusion_px, fit_sigma, ...)doc")
      .def(py::init<std::shared_ptr<CameraHandle>, const py::kwargs&>(), py::arg("camera").none(false))
      .def("detect", &DetectorHandle::Detect, py::arg("frame"), py::kw_only(), py::arg("frame_index") = 0,
           py::arg("t_s") = py::none(),
           R"doc(Detections of one frame (uint16 counts, or float32 counts in DN) as a
structured array with detections.csv's columns. t_s defaults to the
camera's time of frame_index.)doc")
      .def_property_readonly("camera", &DetectorHandle::camera);

  py::class_<TrackerHandle>(m, "Tracker", R"doc(
Links detections across frames into tracks (M-of-N confirmation, a
constant-velocity Kalman filter per track). Keyword options are
TrackerOptions' fields: gate_chi2, confirm_hits, max_coast_s, ...)doc")
      .def(py::init([](const std::string& camera_id, const py::kwargs& kwargs) {
             detect::TrackerOptions options;
             ApplyOptions(TrackerSetters(), kwargs, "Tracker", &options);
             options.Validate();
             return std::make_unique<TrackerHandle>(camera_id, options);
           }),
           py::arg("camera_id") = "camera")
      .def(
          "add_frame",
          [](TrackerHandle& t, long long frame_index, double t_s, const py::handle& detections) {
            if (!std::isfinite(t_s)) throw py::value_error("t_s = " + std::to_string(t_s) + " must be finite");
            const std::vector<Detection> d = DetectionsFromArray(detections, t.camera_id, "detections");
            std::unique_lock<std::mutex> lock(t.busy, std::try_to_lock);
            if (!lock.owns_lock()) throw py::value_error("this Tracker is in use by another thread");
            if (t.frames > 0 && frame_index <= t.last_frame) {
              throw py::value_error("frame_index = " + std::to_string(frame_index) + " after " +
                                    std::to_string(t.last_frame) + ": frames must come in increasing order");
            }
            {
              py::gil_scoped_release release;
              t.tracker.AddFrame(frame_index, t_s, d);
            }
            t.last_frame = frame_index;
            ++t.frames;
          },
          py::arg("frame_index"), py::arg("t_s"), py::arg("detections"),
          "Adds one frame's detections (frames in increasing index; gaps allowed).")
      .def(
          "tracks", [](const TrackerHandle& t) { return TracksToArray(t.tracker.Tracks()); },
          "The confirmed tracks so far, a structured array with tracks.csv's columns.");

  m.def(
      "find_burnout",
      [](const py::handle& tracks, const py::kwargs& kwargs) {
        detect::BurnoutOptions options;
        ApplyOptions(BurnoutSetters(), kwargs, "find_burnout", &options);
        options.Validate();
        return BurnoutDict(detect::EstimateBurnout(TracksFromArray(tracks, "", "tracks"), options));
      },
      py::arg("tracks"), "The burn-out in a camera's tracks (burnout.yaml's keys as a dict).");

  // For bench/python_bench.py: the same render + detect loop as a Python
  // user's, all in C++ on one thread (a reused frame buffer and detector).
  m.def(
      "_render_detect_seconds",
      [](ScenarioHandle& s, const std::string& camera_id, const std::vector<long long>& frames) {
        const render::FrameRenderer& renderer = s.Renderer();
        const size_t index = s.CameraIndex(camera_id);
        const std::shared_ptr<CameraHandle> camera = CameraFromScenario(s, index);
        detect::DetectOptions options;
        const std::shared_ptr<const cv::Mat1b> limb = camera->LimbMask(options.limb_exclusion_px);
        py::gil_scoped_release release;
        detect::CentroidDetector detector(options);
        cv::Mat1w pixels;
        render::FrameTruth truth;
        size_t detections = 0;
        const auto start = std::chrono::steady_clock::now();
        for (const long long k : frames) {
          renderer.RenderInto(index, k, &pixels, &truth);
          detect::FrameInfo info = detect::MakeFrameInfo(camera->description, k, std::nullopt);
          if (!limb->empty()) info.exclusion_mask = limb.get();
          detections += detector.Detect(pixels, info).size();
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        return std::make_pair(seconds, detections);
      },
      py::arg("scenario"), py::arg("camera"), py::arg("frames"));

  m.def(
      "list_frames",
      [](const std::filesystem::path& dir, const std::string& format) {
        const std::vector<detect::FrameFile> files = detect::ListFrames(dir, detect::ParseFrameFormat(format));
        py::list out;
        for (const detect::FrameFile& f : files) {
          py::dict d;
          d["index"] = f.index;
          d["path"] = f.path.string();
          d["slot"] = f.slot;
          d["t_s"] = f.t_s ? py::object(py::float_(*f.t_s)) : py::object(py::none());
          out.append(d);
        }
        return out;
      },
      py::arg("dir"), py::arg("format") = "auto",
      "The frames of a directory (<frame>.png / .fits) or of an HDF5 file, by index.");
  m.def(
      "read_frame",
      [](const py::handle& what) {
        const detect::FrameFile file = FrameFileFrom(what);
        detect::LoadedFrame frame;
        {
          py::gil_scoped_release release;
          frame = detect::ReadFrame(file);
        }
        cv::Mat1w view;
        py::array_t<std::uint16_t> array = NewFrameArray(frame.image.rows, frame.image.cols, &view);
        frame.image.copyTo(view);
        const std::optional<double> t_s = file.t_s ? file.t_s : frame.t_s;
        return py::make_tuple(array, t_s ? py::object(py::float_(*t_s)) : py::object(py::none()));
      },
      py::arg("frame"),
      "Reads a frame file (a path, or an item of list_frames): (uint16 array, t_s or None).");

  m.def(
      "read_detections",
      [](const std::filesystem::path& path) { return DetectionsToArray(detect::ReadDetectionsCsv(path, "")); },
      py::arg("path"), "A detections.csv as a structured array.");
  m.def(
      "read_tracks",
      [](const std::filesystem::path& path) { return TracksToArray(detect::ReadTracksCsv(path, "")); },
      py::arg("path"), "A tracks.csv as a structured array.");
  m.def(
      "read_burnout",
      [](const std::filesystem::path& path) { return BurnoutDict(detect::ReadBurnoutYaml(path)); },
      py::arg("path"), "A burnout.yaml as a dict.");
  m.def(
      "read_cameras",
      [](const std::filesystem::path& path) {
        const std::vector<detect::CameraDescription> descriptions = detect::LoadCameras(path);
        const YAML::Node entries = YAML::LoadFile(path.string())["cameras"];
        py::dict out;
        for (size_t i = 0; i < descriptions.size(); ++i) {
          const detect::CameraDescription& c = descriptions[i];
          std::optional<sim::SatelliteCamera> pose;
          if (c.has_pose) {  // the entry's pose and intrinsics, as ReadCamerasYaml reads them
            sim::SatelliteCamera s;
            s.id = c.id;
            s.position_ecef = c.position_ecef_m;
            s.cam_from_ecef = c.cam_from_ecef;
            s.intrinsics = {c.fx_px, c.fy_px, c.cx_px, c.cy_px};
            s.width_px = c.width_px;
            s.height_px = c.height_px;
            s.frame_rate_hz = c.frame_rate_hz;
            s.first_frame_s = c.first_frame_s;
            s.num_frames = c.num_frames;
            pose = s;
          }
          py::object sensor = py::none();
          if (entries[i]["sensor"]) sensor = ToPython(entries[i]["sensor"]);
          out[py::str(c.id)] = CameraFromDescription(c, pose, sensor);
        }
        return out;
      },
      py::arg("path"), "A dataset's cameras.yaml: {id: Camera}.");
}

}  // namespace irtrack::python
