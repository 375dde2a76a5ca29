// SPDX-License-Identifier: MIT
// irtrack.Scenario, irtrack.Camera, simulate, render_frame, encode_png.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>

#include "apps/pipeline.h"
#include "core/config_reader.h"
#include "core/units.h"
#include "core/utc_time.h"
#include "detect/limb_mask.h"
#include "python/src/convert.h"
#include "python/src/handles.h"
#include "render/fits_wcs.h"
#include "render/png_encoder.h"
#include "sim/earth.h"
#include "sim/scenario.h"
#include "sim/truth_io.h"

namespace irtrack::python {

const sim::TruthTrajectory& ScenarioHandle::Truth() {
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!truth_) truth_ = std::make_unique<sim::TruthTrajectory>(sim::SimulateScenario(file_.sim));
  return *truth_;
}

const std::vector<sim::SatelliteCamera>& ScenarioHandle::Cameras() {
  const sim::TruthTrajectory& truth = Truth();
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!cameras_) {
    cameras_ = std::make_unique<std::vector<sim::SatelliteCamera>>(sim::BuildCameras(file_.sim, truth));
  }
  return *cameras_;
}

const render::FrameRenderer& ScenarioHandle::Renderer() {
  if (!file_.render) {
    throw py::value_error(source_ + ": render: is required to render frames but missing");
  }
  const std::vector<sim::SatelliteCamera>& cameras = Cameras();
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!renderer_) {
    renderer_ = std::make_unique<render::FrameRenderer>(*file_.render, file_.sim, *truth_, cameras);
  }
  return *renderer_;
}

size_t ScenarioHandle::CameraIndex(const std::string& id) {
  const std::vector<sim::SatelliteCamera>& cameras = Cameras();
  std::string ids;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].id == id) return i;
    ids += (i ? ", " : "") + cameras[i].id;
  }
  throw py::key_error(source_ + ": no camera '" + id + "' (the cameras are " + ids + ")");
}

std::shared_ptr<const cv::Mat1b> CameraHandle::LimbMask(int margin_px) {
  // The GIL is released before the lock is taken: a thread waiting for the
  // lock must not hold the GIL that the one computing needs back.
  py::gil_scoped_release release;
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = masks_.find(margin_px);
  if (it == masks_.end()) {
    auto mask = std::make_shared<const cv::Mat1b>(detect::LimbExclusionMask(description, margin_px));
    it = masks_.emplace(margin_px, std::move(mask)).first;
  }
  return it->second;
}

std::shared_ptr<CameraHandle> CameraFromDescription(const detect::CameraDescription& description,
                                                   const std::optional<sim::SatelliteCamera>& pose,
                                                   py::object sensor) {
  auto camera = std::make_shared<CameraHandle>();
  camera->description = description;
  camera->pose = pose;
  camera->sensor = std::move(sensor);
  return camera;
}

std::shared_ptr<CameraHandle> CameraFromScenario(ScenarioHandle& scenario, size_t index) {
  const sim::SatelliteCamera& camera = scenario.Cameras().at(index);
  // As irtrack run describes its cameras: what cameras.yaml gives irtrack detect.
  const YAML::Node sensor_yaml =
      scenario.file().render ? scenario.Renderer().SensorYaml(index) : YAML::Node(YAML::NodeType::Null);
  const detect::CameraDescription description =
      apps::DescribeCamera(camera, sensor_yaml, scenario.source() + " (camera " + camera.id + ")");
  const py::object sensor = scenario.file().render ? ToPython(sensor_yaml) : py::object(py::none());
  return CameraFromDescription(description, camera, sensor);
}

namespace {

py::dict FrameTruthDict(const render::FrameTruth& t) {
  py::dict d;
  d["frame"] = t.frame;
  d["t_s"] = t.t_s;
  d["emit_time_s"] = t.emit_time_s;
  d["range_m"] = t.range_m;
  d["u_px"] = t.body_px.x();
  d["v_px"] = t.body_px.y();
  d["centroid_u_px"] = t.centroid_px.x();
  d["centroid_v_px"] = t.centroid_px.y();
  d["signal_e"] = t.signal_e;
  d["transmission"] = t.transmission;
  d["background_e"] = t.background_e;
  d["peak_e"] = t.peak_e;
  d["peak_snr"] = t.peak_snr;
  d["in_front"] = t.in_front;
  d["in_fov"] = t.in_fov;
  d["visible"] = t.visible;
  d["drawn"] = t.drawn;
  d["phase"] = sim::PhaseName(t.phase);
  return d;
}

// Columns of truth/trajectory.csv, sampled as `irtrack simulate` samples them.
py::dict TrajectoryColumns(const sim::TruthTrajectory& truth, double rate_hz) {
  std::vector<sim::TrajectoryState> states;
  {
    py::gil_scoped_release release;
    const double end = truth.EndTime();
    for (long long k = 0; static_cast<double>(k) / rate_hz < end; ++k) {
      states.push_back(truth.StateAt(static_cast<double>(k) / rate_hz));
    }
    states.push_back(truth.samples().back());
  }
  const py::ssize_t n = static_cast<py::ssize_t>(states.size());
  const char* names[] = {"t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps",
                         "lat_deg", "lon_deg", "alt_m", "mass_kg", "thrust_n"};
  std::vector<py::array_t<double>> columns;
  for (size_t c = 0; c < std::size(names); ++c) columns.emplace_back(n);
  py::list phase;
  for (py::ssize_t i = 0; i < n; ++i) {
    const sim::TrajectoryState& s = states[static_cast<size_t>(i)];
    const sim::Geodetic g = sim::GeodeticFromEcef(s.position_ecef);
    const double row[] = {s.t_s, s.position_ecef.x(), s.position_ecef.y(), s.position_ecef.z(),
                          s.velocity_ecef.x(), s.velocity_ecef.y(), s.velocity_ecef.z(),
                          RadToDeg(g.latitude_rad), RadToDeg(g.longitude_rad), g.height_m,
                          s.mass_kg, s.thrust_n};
    for (size_t c = 0; c < columns.size(); ++c) columns[c].mutable_at(i) = row[c];
    phase.append(sim::PhaseName(s.phase));
  }
  py::dict out;
  for (size_t c = 0; c < columns.size(); ++c) out[names[c]] = columns[c];
  out["phase"] = phase;
  return out;
}

py::dict TrackColumns(const std::vector<sim::TrackPoint>& track) {
  const py::ssize_t n = static_cast<py::ssize_t>(track.size());
  py::array_t<std::int64_t> frame(n);
  py::array_t<double> t(n), u(n), v(n), range(n);
  py::array_t<bool> in_fov(n), visible(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const sim::TrackPoint& p = track[static_cast<size_t>(i)];
    frame.mutable_at(i) = p.frame;
    t.mutable_at(i) = p.t_s;
    u.mutable_at(i) = p.pixel.x();
    v.mutable_at(i) = p.pixel.y();
    in_fov.mutable_at(i) = p.in_fov;
    visible.mutable_at(i) = p.visible;
    range.mutable_at(i) = p.range_m;
  }
  py::dict out;
  out["frame"] = frame;
  out["t_s"] = t;
  out["u_px"] = u;
  out["v_px"] = v;
  out["in_fov"] = in_fov;
  out["visible"] = visible;
  out["range_m"] = range;
  return out;
}

// A numpy array of native-order uint16 (by kind and size: a dtype that came
// through pickle or carries metadata is not numpy's builtin object).
bool IsNativeUint16(const py::handle& object) {
  if (!py::isinstance<py::array>(object)) return false;
  const py::dtype dtype = py::reinterpret_borrow<py::array>(object).dtype();
  return dtype.kind() == 'u' && dtype.itemsize() == 2 && dtype.attr("isnative").cast<bool>();
}

}  // namespace

void BindScenario(py::module_& m) {
  py::class_<ScenarioHandle, std::shared_ptr<ScenarioHandle>>(m, "Scenario", R"doc(
A scenario file (vehicle, satellites, render:, estimate:), parsed and
validated as the CLI parses it. Build one with Scenario.load(path) or
Scenario.from_dict(d); a bad key raises irtrack.ScenarioError naming it.)doc")
      .def_static(
          "load",
          [](const std::filesystem::path& path) {
            return std::make_shared<ScenarioHandle>(apps::LoadScenarioFile(path.string()), path.string());
          },
          py::arg("path"), "Reads and validates a scenario YAML file.")
      .def_static(
          "from_dict",
          [](const py::dict& d, const std::string& name) {
            const ConfigReader root(ToYaml(d, ""), "", name);
            return std::make_shared<ScenarioHandle>(apps::ParseScenarioFile(root), name);
          },
          py::arg("d"), py::arg("name") = "<dict>",
          "A scenario from a dict with the YAML file's keys (errors name `name`).")
      .def("to_dict", [](const ScenarioHandle& s) { return YamlTextToPython(s.file().sim.resolved_yaml); },
           "The scenario as parsed, as a dict (what datasets store as scenario.yaml).")
      .def_property_readonly("yaml", [](const ScenarioHandle& s) { return s.file().sim.resolved_yaml; },
                             "The scenario as parsed, as YAML text.")
      .def_property_readonly("source", &ScenarioHandle::source)
      .def_property_readonly("seed", [](const ScenarioHandle& s) { return s.file().sim.seed; })
      .def_property_readonly("has_render", [](const ScenarioHandle& s) { return s.file().render.has_value(); })
      .def_property_readonly(
          "camera_ids",
          [](ScenarioHandle& s) {
            std::vector<std::string> ids;
            for (const auto& c : s.Cameras()) ids.push_back(c.id);
            return ids;
          })
      .def(
          "camera",
          [](ScenarioHandle& s, const std::string& id) { return CameraFromScenario(s, s.CameraIndex(id)); },
          py::arg("id"), "The camera `id` (pose, intrinsics, sensor), as irtrack detect knows it.")
      .def("__repr__", [](const ScenarioHandle& s) { return "<irtrack.Scenario " + s.source() + ">"; });

  py::class_<CameraHandle, std::shared_ptr<CameraHandle>>(m, "Camera", R"doc(
A camera as the detector knows it: image size, frame timing, PSF, gain,
saturation and, for cameras of a scenario or a cameras.yaml, the pose
(position_ecef_m, cam_from_ecef) and pinhole intrinsics. Build one for your
own frames with Camera(width_px=..., height_px=..., frame_rate_hz=...,
psf_sigma_px=...).)doc")
      .def(py::init([](int width_px, int height_px, double frame_rate_hz, double psf_sigma_px,
                       const std::string& id, double first_frame_s, std::optional<double> gain_e_per_dn,
                       std::optional<double> read_noise_e, double saturation_dn,
                       std::optional<double> integration_time_s) {
             // Through the camera YAML reader: the same ranges and messages
             // (a value given is always checked; None leaves it unknown).
             YAML::Node node;
             node["schema_version"] = 1;
             node["id"] = id;
             node["width_px"] = width_px;
             node["height_px"] = height_px;
             node["frame_rate_hz"] = frame_rate_hz;
             node["first_frame_s"] = first_frame_s;
             node["psf_sigma_px"] = psf_sigma_px;
             if (gain_e_per_dn) node["gain_e_per_dn"] = *gain_e_per_dn;
             if (read_noise_e) node["read_noise_e"] = *read_noise_e;
             node["saturation_dn"] = saturation_dn;
             if (integration_time_s) node["integration_time_s"] = *integration_time_s;
             return CameraFromDescription(detect::ParseCameraYaml(ConfigReader(node, "", "irtrack.Camera")),
                                          std::nullopt, py::none());
           }),
           py::kw_only(), py::arg("width_px"), py::arg("height_px"), py::arg("frame_rate_hz"),
           py::arg("psf_sigma_px"), py::arg("id") = "camera", py::arg("first_frame_s") = 0.0,
           py::arg("gain_e_per_dn") = py::none(), py::arg("read_noise_e") = py::none(),
           py::arg("saturation_dn") = 65535.0, py::arg("integration_time_s") = py::none())
      .def_static(
          "load_yaml",
          [](const std::filesystem::path& path) {
            return CameraFromDescription(detect::LoadCameraYaml(path), std::nullopt, py::none());
          },
          py::arg("path"), "A camera YAML as `irtrack detect --camera-yaml` reads it.")
      .def_property_readonly("id", [](const CameraHandle& c) { return c.description.id; })
      .def_property_readonly("width_px", [](const CameraHandle& c) { return c.description.width_px; })
      .def_property_readonly("height_px", [](const CameraHandle& c) { return c.description.height_px; })
      .def_property_readonly("frame_rate_hz", [](const CameraHandle& c) { return c.description.frame_rate_hz; })
      .def_property_readonly("first_frame_s", [](const CameraHandle& c) { return c.description.first_frame_s; })
      .def_property_readonly("num_frames", [](const CameraHandle& c) { return c.description.num_frames; })
      .def_property_readonly("psf_sigma_px", [](const CameraHandle& c) { return c.description.psf_sigma_px; })
      .def_property_readonly("gain_e_per_dn", [](const CameraHandle& c) { return c.description.gain_e_per_dn; })
      .def_property_readonly("read_noise_e", [](const CameraHandle& c) { return c.description.read_noise_e; })
      .def_property_readonly("saturation_dn", [](const CameraHandle& c) { return c.description.saturation_dn; })
      .def_property_readonly("integration_time_s",
                             [](const CameraHandle& c) { return c.description.integration_time_s; })
      .def_property_readonly("has_pose", [](const CameraHandle& c) { return c.pose.has_value(); })
      .def_property_readonly("position_ecef_m",
                             [](const CameraHandle& c) -> py::object {
                               if (!c.pose) return py::none();
                               return py::cast(Eigen::Vector3d(c.pose->position_ecef));
                             })
      .def_property_readonly("cam_from_ecef",
                             [](const CameraHandle& c) -> py::object {
                               if (!c.pose) return py::none();
                               return py::cast(Eigen::Matrix3d(c.pose->cam_from_ecef));
                             })
      .def_property_readonly("intrinsics",
                             [](const CameraHandle& c) -> py::object {
                               if (!c.pose) return py::none();
                               py::dict d;
                               d["fx_px"] = c.pose->intrinsics[0];
                               d["fy_px"] = c.pose->intrinsics[1];
                               d["cx_px"] = c.pose->intrinsics[2];
                               d["cy_px"] = c.pose->intrinsics[3];
                               return d;
                             })
      .def_readonly("sensor", &CameraHandle::sensor, "The renderer's sensor block (dict), or None.")
      .def(
          "frame_time",
          [](const CameraHandle& c, long long frame) { return c.description.FrameTime(frame); },
          py::arg("frame"), "Mid-exposure time of a frame [s].")
      .def(
          "pixel_of",
          [](const CameraHandle& c, const Eigen::Vector3d& direction_ecef) -> py::object {
            if (!c.pose) throw py::value_error("camera " + c.description.id + " has no pose");
            const auto px = c.pose->PixelFromDirection(direction_ecef);
            if (!px) return py::none();
            return py::cast(Eigen::Vector2d(*px));
          },
          py::arg("direction_ecef"), "Pixel (u, v) of an ECEF direction, or None when behind the camera.")
      .def("__repr__", [](const CameraHandle& c) {
        return "<irtrack.Camera " + c.description.id + " " + std::to_string(c.description.width_px) + "x" +
               std::to_string(c.description.height_px) + ">";
      });

  m.def(
      "_simulate",
      [](ScenarioHandle& s, double rate_hz) {
        if (!(rate_hz > 0.0 && rate_hz <= 1000.0)) {
          throw py::value_error("rate_hz = " + std::to_string(rate_hz) + " must be in (0, 1000] Hz");
        }
        const sim::TruthTrajectory& truth = s.Truth();
        const std::vector<sim::SatelliteCamera>& cameras = s.Cameras();
        py::dict out;
        out["trajectory"] = TrajectoryColumns(truth, rate_hz);
        out["events"] = YamlTextToPython(sim::EventsYaml(truth));
        py::dict tracks;
        for (const sim::SatelliteCamera& camera : cameras) {
          std::vector<sim::TrackPoint> track;
          {
            py::gil_scoped_release release;
            track = sim::ApparentTrack(camera, truth, s.file().sim);
          }
          tracks[py::str(camera.id)] = TrackColumns(track);
        }
        out["tracks"] = tracks;
        return out;
      },
      py::arg("scenario"), py::arg("rate_hz") = 10.0);

  m.def(
      "render_frame",
      [](ScenarioHandle& s, const std::string& camera, long long frame, py::object out) {
        const render::FrameRenderer& renderer = s.Renderer();
        const size_t index = s.CameraIndex(camera);
        if (frame < 0) throw py::value_error("frame = " + std::to_string(frame) + " must be >= 0");
        const sim::SatelliteCamera& c = renderer.camera(index);
        cv::Mat1w view;
        py::object array;
        if (out.is_none()) {
          array = NewFrameArray(c.height_px, c.width_px, &view);
        } else {
          if (!IsNativeUint16(out)) throw py::type_error("out must be a numpy.ndarray of native uint16");
          py::array a = py::reinterpret_borrow<py::array>(out);
          if (a.ndim() != 2 || a.shape(0) != c.height_px || a.shape(1) != c.width_px) {
            throw py::value_error("out must have shape (" + std::to_string(c.height_px) + ", " +
                                  std::to_string(c.width_px) + ") for camera " + camera);
          }
          if (!(a.flags() & py::array::c_style) || !a.writeable()) {
            throw py::value_error("out must be C-contiguous and writeable (np.empty((h, w), np.uint16))");
          }
          view = cv::Mat1w(c.height_px, c.width_px, static_cast<std::uint16_t*>(a.mutable_data()));
          array = out;
        }
        render::FrameTruth truth;
        {
          py::gil_scoped_release release;
          renderer.RenderInto(index, frame, &view, &truth);
        }
        return py::make_tuple(array, FrameTruthDict(truth));
      },
      py::arg("scenario"), py::arg("camera"), py::arg("frame"), py::arg("out") = py::none(),
      R"doc(Renders one frame of a camera: (uint16 array of shape (height, width), truth dict).
Deterministic: the same counts as `irtrack render` for that frame. `out`,
when given, is a C-contiguous uint16 array of that shape written in place.)doc");

  // For the tests: irtrack's own catalog GCRS direction of a pixel at a UTC time.
  m.def(
      "_celestial_direction",
      [](const CameraHandle& c, double u, double v, const std::string& utc) {
        if (!c.pose) throw py::value_error("camera " + c.description.id + " has no pose");
        const UtcTime t = ParseUtc(utc, "utc");
        return Eigen::Vector3d(render::CelestialDirection(*c.pose, render::GcrsFromItrs(t), {u, v}));
      },
      py::arg("camera"), py::arg("u"), py::arg("v"), py::arg("utc"));

  m.def(
      "encode_png",
      [](const py::object& frame, int compression) {
        if (compression < 0 || compression > 9) {
          throw py::value_error("compression = " + std::to_string(compression) + " must be 0-9");
        }
        if (!IsNativeUint16(frame)) throw py::type_error("encode_png takes a numpy.ndarray of native uint16");
        const py::array a = py::reinterpret_borrow<py::array>(frame);
        if (a.ndim() != 2 || a.shape(0) < 1 || a.shape(1) < 1 || a.shape(0) > 32768 || a.shape(1) > 32768) {
          throw py::value_error("encode_png takes a 2-D frame of 1 to 32768 px a side");
        }
        const py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast> c(a);
        const FrameView view{cv::Mat1w(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                                       const_cast<std::uint16_t*>(c.data())),
                             c};
        std::vector<std::uint8_t> png;
        {
          py::gil_scoped_release release;
          render::EncodePng16(view.mat, compression, &png);
        }
        return py::bytes(reinterpret_cast<const char*>(png.data()), png.size());
      },
      py::arg("frame"), py::arg("compression") = render::kDefaultPngCompression,
      "The 16-bit grey PNG `irtrack render` writes for these counts (bytes).");
}

}  // namespace irtrack::python
