// SPDX-License-Identifier: MIT
#include "tests/render/render_testing.h"

#include <cmath>
#include <stdexcept>

#include "core/config_reader.h"
#include "core/output_dir.h"
#include "tests/testutil/testutil.h"

namespace irtrack::render::rendertest {

const Reference& Paper() {
  static const Reference* ref = [] {
    auto* r = new Reference;
    const std::string path = testutil::DataPath("scenarios/paper.yaml");
    r->text = ReadFile(path);
    const ConfigReader root = ConfigReader::FromString(r->text, path);
    r->scenario = sim::ParseScenario(root);
    r->config = ParseRenderConfig(root, r->scenario);
    r->truth = sim::SimulateScenario(r->scenario);
    r->cameras = sim::BuildCameras(r->scenario, r->truth);
    return r;
  }();
  return *ref;
}

namespace {

long long FrameAt(const Reference& ref, size_t camera, double t_s) {
  const sim::SatelliteCamera& c = ref.cameras.at(camera);
  return static_cast<long long>(std::llround((t_s - c.first_frame_s) * c.frame_rate_hz));
}

}  // namespace

long long MidcourseFrame(const Reference& ref, size_t camera) {
  return FrameAt(ref, camera, ref.truth.Event("apogee").state.t_s);
}

long long BoostFrame(const Reference& ref, size_t camera) {
  return FrameAt(ref, camera, 0.6 * ref.truth.BurnoutTime());
}

long long TerminalFrame(const Reference& ref, size_t camera) {
  return FrameAt(ref, camera, ref.truth.ImpactTime() - 10.0);
}

sim::SatelliteCamera WindowAround(const Reference& ref, size_t camera, long long frame,
                                  int width_px, int height_px, double du, double dv) {
  sim::SatelliteCamera c = ref.cameras.at(camera);
  const sim::TrackPoint p = sim::ApparentTrackPoint(c, ref.truth, frame, ref.scenario.line_of_sight,
                                                    ref.scenario.earth_margin_m);
  if (!p.in_front) throw std::logic_error("WindowAround: target behind the camera");
  // New principal point: the body lands at (width/2 + du, height/2 + dv).
  const double u_new = std::floor(width_px / 2.0) + du;
  const double v_new = std::floor(height_px / 2.0) + dv;
  c.intrinsics[2] += u_new - p.pixel.x();
  c.intrinsics[3] += v_new - p.pixel.y();
  c.width_px = width_px;
  c.height_px = height_px;
  return c;
}

RenderConfig WithoutPatterns(RenderConfig config) {
  config.background.clutter_rms_fraction = 0.0;
  config.detector.offset_rms_dn = 0.0;
  config.detector.prnu_rms = 0.0;
  config.detector.hot_pixels = 0;
  config.detector.dead_pixels = 0;
  return config;
}

std::string PaperTextWith(const std::string& from, const std::string& to) {
  std::string text = Paper().text;
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("PaperTextWith: '" + from + "' not in paper.yaml");
  text.replace(at, from.size(), to);
  return text;
}

std::string PaperWithoutAtmosphere() {
  std::string text = Paper().text;
  const std::string key = "\n  atmosphere:\n";
  const size_t at = text.find(key);
  if (at == std::string::npos) throw std::logic_error("PaperWithoutAtmosphere: no atmosphere section");
  size_t end = at + key.size();
  while (end < text.size() && text.compare(end, 4, "    ") == 0) {
    const size_t eol = text.find('\n', end);
    end = eol == std::string::npos ? text.size() : eol + 1;
  }
  text.erase(at + 1, end - (at + 1));
  return text;
}

RenderConfig WithoutAtmosphere(RenderConfig config) {
  config.atmosphere.reset();
  return config;
}

}  // namespace irtrack::render::rendertest
