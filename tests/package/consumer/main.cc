// SPDX-License-Identifier: MIT
// Uses the installed irtrack libraries: a scenario's flight, one rendered
// frame of its first camera, the detections in it and the truth beside.
#include <cmath>
#include <iostream>

#include "core/config_reader.h"
#include "core/version.h"
#include "detect/centroid_detector.h"
#include "render/frame_renderer.h"
#include "render/render_config.h"
#include "sim/scenario.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: consumer SCENARIO.yaml FRAME\n";
    return 2;
  }
  const irtrack::ConfigReader root = irtrack::ConfigReader::FromFile(argv[1]);
  const irtrack::sim::Scenario scenario = irtrack::sim::ParseScenario(root);
  const irtrack::render::RenderConfig config = irtrack::render::ParseRenderConfig(root, scenario);
  const irtrack::sim::TruthTrajectory truth = irtrack::sim::SimulateScenario(scenario);
  const auto cameras = irtrack::sim::BuildCameras(scenario, truth);
  const irtrack::render::FrameRenderer renderer(config, scenario, truth, cameras);
  const long long k = std::stoll(argv[2]);
  const irtrack::render::Frame frame = renderer.Render(0, k);
  const irtrack::render::FrameTruth t = renderer.Truth(0, k);
  irtrack::detect::FrameInfo info;
  info.camera_id = frame.camera_id;
  info.frame_index = k;
  info.t_s = frame.t_s;
  info.psf_sigma_px = config.optics.psf_sigma_px;
  irtrack::detect::CentroidDetector detector(irtrack::detect::DetectOptions{});
  const auto detections = detector.Detect(frame.pixels, info);
  double best = INFINITY;
  for (const auto& d : detections) best = std::min(best, (d.pixel - t.centroid_px).norm());
  std::cout << "irtrack " << irtrack::kVersion << ": " << detections.size() << " detections, nearest "
            << best << " px from the truth\n";
  return detections.empty() || !(best < 0.5) ? 1 : 0;
}
