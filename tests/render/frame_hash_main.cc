// SPDX-License-Identifier: MIT
// Prints a hash of rendered frames of the reference scenario (boost,
// midcourse and a low-light frame with exact Poisson noise, both cameras).
// Built twice, against irtrack_render (multi-versioned kernels, the best
// instruction set of this CPU) and against irtrack_render_baseline (built
// with IRTRACK_NO_CLONES: baseline x86-64, generic Philox); the CTest
// render/same_bytes_on_every_isa checks that both print the same.
#include <cstdint>
#include <cstdio>

#include "core/config_reader.h"
#include "render/frame_renderer.h"
#include "sim/scenario.h"

int main(int argc, char** argv) {
  using namespace irtrack;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s paper.yaml\n", argv[0]);
    return 2;
  }
  const ConfigReader root = ConfigReader::FromFile(argv[1]);
  const sim::Scenario scenario = sim::ParseScenario(root);
  render::RenderConfig config = render::ParseRenderConfig(root, scenario);
  const sim::TruthTrajectory truth = sim::SimulateScenario(scenario);
  const auto cameras = sim::BuildCameras(scenario, truth);
  std::uint64_t hash = 0xCBF29CE484222325ull;
  auto add = [&](const cv::Mat1w& pixels) {
    for (int y = 0; y < pixels.rows; ++y) {
      for (int x = 0; x < pixels.cols; ++x) {
        hash = (hash ^ pixels(y, x)) * 0x100000001B3ull;
      }
    }
  };
  {
    const render::FrameRenderer renderer(config, scenario, truth, cameras);
    for (size_t c = 0; c < cameras.size(); ++c) {
      for (long long frame : {400LL, 3000LL}) add(renderer.Render(c, frame).pixels);
    }
  }
  config.background.earth_radiance_w_per_m2_sr *= 0.01;  // ~265 e-/px: exact Poisson path
  const render::FrameRenderer dim(config, scenario, truth, cameras);
  add(dim.Render(0, 3000).pixels);
  std::printf("frames hash %016llx\n", static_cast<unsigned long long>(hash));
  return 0;
}
