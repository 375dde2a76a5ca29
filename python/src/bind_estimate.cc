// SPDX-License-Identifier: MIT
// irtrack.estimate (ballistic or boost fit of tracks) and irtrack.evaluate
// (an estimate against the scenario's truth).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "apps/dataset_inputs.h"
#include "core/units.h"
#include "estimate/boost_run.h"
#include "estimate/estimate_io.h"
#include "estimate/evaluation/report.h"
#include "estimate/observation.h"
#include "python/src/convert.h"
#include "python/src/handles.h"

namespace irtrack::python {

namespace {

// One fit and what it was given (evaluate bounds it by the same tracks).
struct EstimateHandle {
  std::shared_ptr<ScenarioHandle> scenario;
  std::vector<Track> tracks;
  std::vector<sim::SatelliteCamera> cameras;
  std::optional<estimate::EstimationResult> ballistic;
  std::optional<estimate::BoostRunResult> boost;

  bool usable() const { return ballistic ? ballistic->IsUsable() : boost->IsUsable(); }
  std::string failure() const { return usable() ? "" : (ballistic ? ballistic->Failure() : boost->Failure()); }
  std::string yaml() const { return ballistic ? estimate::EstimateYaml(*ballistic) : estimate::BoostYaml(*boost); }
  const estimate::ImpactPrediction& impact() const {
    return ballistic ? ballistic->impact : boost->estimate.impact;
  }
};

py::dict ImpactDict(const estimate::ImpactPrediction& p) {
  py::dict d;
  d["valid"] = p.valid;
  d["failure"] = p.failure;
  d["t_s"] = p.t_s;
  d["sigma_t_s"] = p.sigma_t_s;
  d["lat_deg"] = RadToDeg(p.geodetic.latitude_rad);
  d["lon_deg"] = RadToDeg(p.geodetic.longitude_rad);
  d["position_ecef_m"] = Eigen::Vector3d(p.position_ecef);
  d["velocity_ecef_mps"] = Eigen::Vector3d(p.velocity_ecef);
  d["covariance_en_m2"] = Eigen::Matrix2d(p.covariance_en);
  py::dict e;
  e["a_m"] = p.ellipse.a_m;
  e["b_m"] = p.ellipse.b_m;
  e["azimuth_deg"] = RadToDeg(p.ellipse.azimuth_rad);
  e["cep50_m"] = p.ellipse.cep50_m;
  e["cep90_m"] = p.ellipse.cep90_m;
  d["ellipse"] = e;
  return d;
}

// The per-camera tracks of a {camera_id: tracks array} mapping.
std::vector<Track> AllTracks(const py::dict& tracks) {
  std::vector<Track> all;
  for (const auto& kv : tracks) {
    const std::string id = py::str(kv.first).cast<std::string>();
    for (Track& t : TracksFromArray(kv.second, id, "tracks['" + id + "']")) all.push_back(std::move(t));
  }
  return all;
}

// A burn-out time the readers would accept (detect's ReadBurnoutYaml).
void CheckBurnout(double t_s, double sigma_s, const std::string& where) {
  if (!(std::isfinite(t_s) && std::abs(t_s) <= 1e9)) {
    throw py::value_error(where + ": t_s = " + std::to_string(t_s) + " must be finite, within 1e9 s");
  }
  if (!(std::isfinite(sigma_s) && sigma_s >= 0.0 && sigma_s <= 1e9)) {
    throw py::value_error(where + ": sigma_s = " + std::to_string(sigma_s) + " must be in [0, 1e9] s");
  }
}

apps::CameraBurnout BurnoutFromDict(const py::handle& item, const std::string& where) {
  const py::dict d = py::reinterpret_borrow<py::dict>(item);
  if (!d.contains("t_s")) throw py::value_error(where + ": needs 't_s' (a burnout dict: find_burnout, read_burnout)");
  try {
    const std::string method = d.contains("method") ? d["method"].cast<std::string>() : "track_end";
    const double t = d["t_s"].cast<double>();
    const double sigma = d.contains("sigma_s") ? d["sigma_s"].cast<double>() : 0.0;
    CheckBurnout(t, sigma, where);
    return {{t, sigma}, method == "log_flux_step" || method == "subframe_flux"};
  } catch (const py::cast_error&) {
    throw py::type_error(where + ": t_s and sigma_s must be numbers, method a str");
  }
}

// The burn-out the fit starts from: a time [s], one burnout dict, a list of
// them (combined as irtrack estimate combines the cameras'), or None: found
// in each camera's tracks as irtrack detect finds it.
estimate::BurnoutEstimate ResolveBurnout(const py::object& burnout, const py::dict& tracks,
                                         const std::vector<Track>& all,
                                         const std::map<std::string, double>& integration_s) {
  std::vector<apps::CameraBurnout> per_camera;
  if ((py::isinstance<py::float_>(burnout) || py::isinstance<py::int_>(burnout)) && !py::isinstance<py::bool_>(burnout)) {
    const double t = burnout.cast<double>();
    CheckBurnout(t, 0.0, "burnout");
    return {t, 0.0};
  }
  if (py::isinstance<py::dict>(burnout)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(burnout);
    if (d.contains("found") && !d["found"].cast<bool>()) {
      throw py::value_error("burnout: this burnout dict says found: False (give a time [s] instead)");
    }
    per_camera.push_back(BurnoutFromDict(burnout, "burnout"));
  } else if (py::isinstance<py::list>(burnout) || py::isinstance<py::tuple>(burnout)) {
    size_t i = 0;
    for (const auto& item : burnout) {
      const std::string where = "burnout[" + std::to_string(i++) + "]";
      if (!py::isinstance<py::dict>(item)) throw py::type_error(where + ": a list of burnout dicts");
      const py::dict d = py::reinterpret_borrow<py::dict>(item);
      if (!d.contains("found") || d["found"].cast<bool>()) per_camera.push_back(BurnoutFromDict(item, where));
    }
  } else if (burnout.is_none()) {
    for (const auto& kv : tracks) {
      const std::string id = py::str(kv.first).cast<std::string>();
      std::vector<Track> camera_tracks;
      for (const Track& t : all) {
        if (t.camera_id == id) camera_tracks.push_back(t);
      }
      detect::BurnoutOptions options;
      const auto it = integration_s.find(id);
      if (it != integration_s.end()) options.integration_time_s = it->second;
      const detect::BurnoutEstimate b = detect::EstimateBurnout(camera_tracks, options);
      if (b.found) per_camera.push_back({{b.t_s, b.sigma_s}, b.method == "log_flux_step" || b.method == "subframe_flux"});
    }
  } else {
    throw py::type_error("burnout must be None, a time [s], a burnout dict or a list of them");
  }
  if (per_camera.empty()) throw py::value_error("no burn-out found in the tracks: give burnout= (a time [s])");
  return apps::CombineBurnouts(per_camera);
}

}  // namespace

void BindEstimate(py::module_& m) {
  py::class_<EstimateHandle, std::shared_ptr<EstimateHandle>>(m, "Estimate", R"doc(
The result of irtrack.estimate: to_dict() holds estimate.yaml's (or
estimate_boost.yaml's) keys; state, covariance and impact as arrays.)doc")
      .def_property_readonly("model", [](const EstimateHandle& e) { return e.ballistic ? "ballistic" : "boost"; })
      .def_property_readonly("usable", &EstimateHandle::usable)
      .def_property_readonly("failure", &EstimateHandle::failure)
      .def_property_readonly("yaml", &EstimateHandle::yaml, "estimate.yaml's text, as irtrack estimate writes it")
      .def("to_dict", [](const EstimateHandle& e) { return YamlTextToPython(e.yaml()); })
      .def_property_readonly("epoch_s",
                             [](const EstimateHandle& e) {
                               return e.ballistic ? e.ballistic->estimate.epoch_s : e.boost->estimate.burnout_time_s;
                             })
      .def_property_readonly("state",
                             [](const EstimateHandle& e) {
                               return Eigen::Matrix<double, 6, 1>(e.ballistic ? e.ballistic->estimate.state
                                                                              : e.boost->estimate.burnout_state);
                             },
                             "ECEF position and velocity at epoch_s [m, m/s]")
      .def_property_readonly("covariance",
                             [](const EstimateHandle& e) {
                               return Eigen::Matrix<double, 6, 6>(
                                   e.ballistic ? e.ballistic->estimate.covariance
                                               : Eigen::Matrix<double, 6, 6>(
                                                     e.boost->estimate.burnout_covariance.topLeftCorner<6, 6>()));
                             })
      .def_property_readonly("impact", [](const EstimateHandle& e) { return ImpactDict(e.impact()); })
      .def_property_readonly("run_time_s", [](const EstimateHandle& e) {
        return e.ballistic ? e.ballistic->run_time_s : e.boost->run_time_s;
      });

  m.def(
      "estimate",
      [](const py::dict& tracks, std::shared_ptr<ScenarioHandle> scenario, const py::object& cameras,
         const py::object& burnout, const std::string& method, const py::object& window,
         const std::string& model) {
        if (model != "ballistic" && model != "boost") {
          throw py::value_error("model = '" + model + "': ballistic or boost");
        }
        if (method != "subpixel" && method != "paper") {
          throw py::value_error("method = '" + method + "': subpixel or paper");
        }
        auto e = std::make_shared<EstimateHandle>();
        e->scenario = scenario;
        e->tracks = AllTracks(tracks);
        std::map<std::string, double> integration_s;
        if (cameras.is_none()) {
          e->cameras = scenario->Cameras();
          // The exposure times (for the sub-frame burn-out timing) only when
          // the burn-out is to be found: they come with the renderer.
          for (size_t i = 0; burnout.is_none() && i < e->cameras.size(); ++i) {
            integration_s[e->cameras[i].id] = CameraFromScenario(*scenario, i)->description.integration_time_s;
          }
        } else {
          if (!py::isinstance<py::dict>(cameras)) throw py::type_error("cameras must be a dict {camera_id: Camera}");
          for (const auto& kv : py::reinterpret_borrow<py::dict>(cameras)) {
            if (!py::isinstance<CameraHandle>(kv.second) || kv.second.is_none()) {
              throw py::type_error("cameras['" + py::str(kv.first).cast<std::string>() + "'] must be an irtrack.Camera");
            }
            const auto camera = kv.second.cast<std::shared_ptr<CameraHandle>>();
            if (!camera->pose) {
              throw py::value_error("cameras['" + py::str(kv.first).cast<std::string>() +
                                    "'] has no pose: the estimator needs each camera's position and attitude");
            }
            e->cameras.push_back(*camera->pose);
            integration_s[camera->description.id] = camera->description.integration_time_s;
          }
        }
        const estimate::BurnoutEstimate b = ResolveBurnout(burnout, tracks, e->tracks, integration_s);
        // A burn-out far from every detection is a mistake (the boost fit
        // would grid the whole interval).
        double first = HUGE_VAL, last = -HUGE_VAL;
        for (const Track& t : e->tracks) {
          for (const Detection& d : t.detections) first = std::min(first, d.t_s), last = std::max(last, d.t_s);
        }
        if (first <= last && (b.t_s < first - 600.0 || b.t_s > last + 600.0)) {
          throw py::value_error("burnout t_s = " + std::to_string(b.t_s) + " s is more than 600 s outside the tracks (" +
                                std::to_string(first) + " to " + std::to_string(last) + " s)");
        }
        estimate::EstimationConfig config = scenario->file().estimate;
        if (!window.is_none()) {
          if (!py::isinstance<py::str>(window)) throw py::type_error("window must be a str, e.g. 'ballistic' or 'first:120'");
          if (model == "boost") throw py::value_error("window applies to model='ballistic' only");
          config.window = estimate::WindowOptions::Parse(window.cast<std::string>(), "window");
        }
        const sim::Scenario& sim = scenario->file().sim;
        py::gil_scoped_release release;
        if (model == "boost") {
          e->boost = estimate::RunBoostEstimation(e->tracks, e->cameras, b, config, sim);
        } else {
          e->ballistic = estimate::RunEstimation(e->tracks, e->cameras, b, config, sim, method);
        }
        return e;
      },
      py::arg("tracks"), py::arg("scenario").none(false), py::kw_only(), py::arg("cameras") = py::none(),
      py::arg("burnout") = py::none(), py::arg("method") = "subpixel", py::arg("window") = py::none(),
      py::arg("model") = "ballistic",
      R"doc(Fits the trajectory to tracks ({camera_id: tracks array}) with the
scenario's estimate: settings, as irtrack estimate does.)doc");

  m.def(
      "evaluate",
      [](const EstimateHandle& e) {
        const sim::TruthTrajectory& truth = e.scenario->Truth();
        estimate::Report report;
        {
          py::gil_scoped_release release;
          if (e.boost) {
            report = estimate::MakeBoostReport(truth, *e.boost);
          } else {
            const std::vector<estimate::Observation> crlb = estimate::SelectObservations(
                e.tracks, e.cameras, e.ballistic->window_begin_s, e.ballistic->window_end_s);
            report = estimate::MakeReport(truth, *e.ballistic, crlb);
          }
        }
        return YamlTextToPython(estimate::ReportYaml(report));
      },
      py::arg("estimate"),
      "The estimate against its scenario's truth: report.yaml's keys (errors, NEES, Cramer-Rao bound).");
}

}  // namespace irtrack::python
