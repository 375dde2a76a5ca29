// SPDX-License-Identifier: MIT
// Speed of the per-frame detect step (background mesh, matched filter,
// threshold, components, PSF fits) on one core (OpenCV's own threads off),
// ms per 1280x960 frame in the "CPU" column:
//   BM_DetectFrame/S     a synthetic frame (tests/detect/synthetic_frame.h):
//                        smooth clutter, shot and read noise, a few hot
//                        pixels and one target, PSF sigma S/10 px;
//   BM_DetectReference/K frames of the reference scenario
//                        (data/scenarios/paper.yaml, camera sat1) as the
//                        renderer draws them: K = 0 midcourse (body, SNR ~24),
//                        1 boost (saturated plume), 2 plume decay (2.5 s after
//                        burn-out), 3 frames cycled through the whole flight;
//                        8 different frames per case, cycled;
//   BM_BackgroundMesh    the noise/background mesh alone.
// Times depend on the core's clock: the reference cases also print
// core_ghz, measured right after their timed loop on the same thread (a
// chain of dependent integer additions, one cycle each), and mcycles, the
// detector's time per frame in millions of cycles at that clock, to compare
// machines. On CPUs that lower their clock for AVX-512 code the scalar
// chain runs faster than the detector's loops did, so mcycles is an upper
// bound there.
// The comparison with SEP on the same reference frames is
// bench/compare_sep_sextractor.py --dataset.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <random>

#include "detect/background.h"
#include "detect/centroid_detector.h"
#include "tests/detect/synthetic_frame.h"
#ifdef IRTRACK_SOURCE_DIR
#include <memory>

#include "core/config_reader.h"
#include "render/frame_renderer.h"
#include "sim/scenario.h"
#endif

namespace irtrack::detect {
namespace {

// The core's clock [GHz] from a chain of dependent integer additions, one
// cycle each on any x86-64 core (best of three runs of 5e7 additions);
// 0 where the chain is not written (other architectures, compilers).
double EstimateCoreGhz() {
#if defined(__x86_64__) && defined(__GNUC__)
  constexpr long kAdds = 50000000;
  double best_s = 1e30;
  for (int run = 0; run < 3; ++run) {
    unsigned long x = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (long i = 0; i < kAdds; i += 4) {
      asm volatile("add $1, %0\n\tadd $1, %0\n\tadd $1, %0\n\tadd $1, %0" : "+r"(x));
    }
    best_s = std::min(best_s,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(x);
  }
  return static_cast<double>(kAdds) / best_s * 1e-9;
#else
  return 0.0;
#endif
}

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

#ifdef IRTRACK_SOURCE_DIR
struct Reference {
  std::vector<std::vector<cv::Mat1w>> frames;  // per case
  FrameInfo info;
};

const Reference& ReferenceFrames() {
  static const Reference* reference = [] {
    auto* r = new Reference;
    const ConfigReader root =
        ConfigReader::FromFile(std::string(IRTRACK_SOURCE_DIR) + "/data/scenarios/paper.yaml");
    const sim::Scenario scenario = sim::ParseScenario(root);
    const render::RenderConfig config = render::ParseRenderConfig(root, scenario);
    const sim::TruthTrajectory truth = sim::SimulateScenario(scenario);
    const auto cameras = sim::BuildCameras(scenario, truth);
    const render::FrameRenderer renderer(config, scenario, truth, cameras);
    const double rate = cameras[0].frame_rate_hz;
    const double burnout = truth.BurnoutTime();
    const double apogee = truth.Event("apogee").state.t_s;
    const long long first[] = {static_cast<long long>(0.5 * (burnout + apogee) * rate),
                               static_cast<long long>(0.5 * burnout * rate),
                               static_cast<long long>((burnout + 2.5) * rate)};
    r->frames.resize(4);
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < 8; ++k) {
        cv::Mat1w pixels;
        renderer.RenderInto(0, first[c] + k, &pixels);
        r->frames[c].push_back(pixels.clone());
      }
    }
    for (int k = 0; k < 8; ++k) {
      cv::Mat1w pixels;
      renderer.RenderInto(0, k * (cameras[0].num_frames - 1) / 7, &pixels);
      r->frames[3].push_back(pixels.clone());
    }
    r->info.camera_id = cameras[0].id;
    r->info.psf_sigma_px = config.optics.psf_sigma_px;
    r->info.gain_e_per_dn = config.detector.gain_e_per_dn;
    r->info.saturation_dn = std::min(std::ldexp(1.0, config.detector.adc_bits) - 1.0,
                                     config.detector.bias_dn +
                                         config.detector.full_well_e / config.detector.gain_e_per_dn);
    return r;
  }();
  return *reference;
}

void BM_DetectReference(benchmark::State& state) {
  cv::setNumThreads(1);
  const Reference& r = ReferenceFrames();
  const auto& frames = r.frames[static_cast<size_t>(state.range(0))];
  CentroidDetector detector(DetectOptions{});
  size_t k = 0, detections = 0, fitted = 0, n = 0;
  DetectStageTimes sum;
  for (auto _ : state) {
    auto d = detector.Detect(frames[k++ % frames.size()], r.info);
    detections += d.size();
    fitted += static_cast<size_t>(detector.last_source_count());
    const DetectStageTimes& t = detector.last_stage_times();
    sum.background_ms += t.background_ms;
    sum.filter_ms += t.filter_ms;
    sum.local_background_ms += t.local_background_ms;
    sum.filter_rows_ms += t.filter_rows_ms;
    sum.calibration_ms += t.calibration_ms;
    sum.peaks_ms += t.peaks_ms;
    sum.measure_ms += t.measure_ms;
    ++n;
    benchmark::DoNotOptimize(d);
  }
  const double per = 1.0 / static_cast<double>(std::max<size_t>(1, n));
  state.counters["detections"] = static_cast<double>(detections) * per;
  state.counters["sources_fit"] = static_cast<double>(fitted) * per;
  // Where the time goes, ms per frame (wall, steady clock).
  state.counters["background_ms"] = sum.background_ms * per;
  state.counters["filter_ms"] = sum.filter_ms * per;
  state.counters["filter.local_background_ms"] = sum.local_background_ms * per;
  state.counters["filter.rows_ms"] = sum.filter_rows_ms * per;
  state.counters["filter.calibration_ms"] = sum.calibration_ms * per;
  state.counters["peaks_ms"] = sum.peaks_ms * per;
  state.counters["measure_ms"] = sum.measure_ms * per;
  const double stages_ms = sum.background_ms + sum.filter_ms + sum.peaks_ms + sum.measure_ms;
  const double ghz = EstimateCoreGhz();
  if (ghz > 0.0) {
    state.counters["core_ghz"] = ghz;
    state.counters["mcycles"] = stages_ms * per * ghz;
  }
}
BENCHMARK(BM_DetectReference)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
#endif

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
