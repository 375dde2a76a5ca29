// SPDX-License-Identifier: MIT
// Speed of the per-frame detect step (background mesh, matched filter,
// threshold, components, PSF fits) on a realistic 1280x960 frame: smooth
// clutter, shot and read noise, a few hot pixels and one target. Runs on one
// core (OpenCV's own threads off). Prints ms per frame as the "Time" column
// and, as counters, the parts of the step.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <random>

#include "detect/background.h"
#include "detect/centroid_detector.h"
#include "tests/detect/synthetic_frame.h"

namespace irtrack::detect {
namespace {

testing::SyntheticFrameSpec RealisticSpec(double sigma_px) {
  testing::SyntheticFrameSpec spec;
  spec.width_px = 1280;
  spec.height_px = 960;
  spec.psf_sigma_px = sigma_px;
  spec.background_e = 20000.0;
  spec.clutter_e = 2000.0;
  spec.clutter_scale_px = 300.0;
  spec.read_noise_e = 30.0;
  spec.gain_e_per_dn = 4.0;
  spec.bias_dn = 200.0;
  spec.full_well_e = 60000.0;
  spec.adc_bits = 14;
  spec.sources = {{640.3, 480.7, testing::FluxForSnr(spec, 20.0)}};
  spec.hot_pixels = {{100, 100, 5000.0}, {900, 300, 20000.0}, {1200, 900, 8000.0}};
  return spec;
}

FrameInfo InfoOf(const testing::SyntheticFrameSpec& spec) {
  FrameInfo info;
  info.camera_id = "bench";
  info.psf_sigma_px = spec.psf_sigma_px;
  info.gain_e_per_dn = spec.gain_e_per_dn;
  info.saturation_dn = std::ldexp(1.0, spec.adc_bits) - 1.0;
  return info;
}

void BM_DetectFrame(benchmark::State& state) {
  cv::setNumThreads(1);
  const double sigma = state.range(0) / 10.0;
  std::mt19937_64 rng(7);
  const auto spec = RealisticSpec(sigma);
  const cv::Mat1w frame = testing::RenderSyntheticFrame(spec, rng);
  CentroidDetector detector(DetectOptions{});
  size_t detections = 0;
  for (auto _ : state) {
    auto d = detector.Detect(frame, InfoOf(spec));
    detections = d.size();
    benchmark::DoNotOptimize(d);
  }
  state.counters["detections"] = static_cast<double>(detections);
  state.counters["sources_fit"] = detector.last_source_count();
}
BENCHMARK(BM_DetectFrame)->Arg(5)->Arg(10)->Arg(15)->Unit(benchmark::kMillisecond);

void BM_BackgroundMesh(benchmark::State& state) {
  std::mt19937_64 rng(7);
  const auto spec = RealisticSpec(1.0);
  const cv::Mat1w frame = testing::RenderSyntheticFrame(spec, rng);
  BackgroundMesh mesh;
  for (auto _ : state) {
    EstimateBackground(frame, BackgroundOptions{}, &mesh);
    benchmark::DoNotOptimize(mesh.level_dn().data());
  }
}
BENCHMARK(BM_BackgroundMesh)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace irtrack::detect

BENCHMARK_MAIN();
