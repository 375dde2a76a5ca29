// SPDX-License-Identifier: MIT
// Renderer speed on one core: milliseconds per 1280x960 frame of the
// reference scenario (data/scenarios/paper.yaml), for
//   RenderMidcourse  a midcourse frame (point target): the goal is <= 3 ms;
//   RenderBoost      a boost frame (plume: ~100 point sources x smear);
//   RenderAndPng/L   render + 16-bit PNG encode at level L + write to a temporary file;
//   RenderAndFits/C  render + FITS write, C = 0 plain, 1 Rice, 2 gzip;
//   RenderAndHdf5Chunk render + the HDF5 chunk (shuffle + Huffman-only deflate);
//   RowNormals       the noise floor alone: 1280 x 960 normals;
//   Truth            the truth row of a frame (no pixels).
// Run: build/bench/render_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fstream>
#include <memory>

#include "core/config_reader.h"
#include "render/fits_writer.h"
#include "render/hdf5_writer.h"
#include "render/png_encoder.h"
#include "render/frame_renderer.h"
#include "render/noise.h"
#include "sim/scenario.h"

namespace irtrack::render {
namespace {

struct Fixture {
  sim::Scenario scenario;
  sim::TruthTrajectory truth;
  std::unique_ptr<FrameRenderer> renderer;
  long long midcourse_frame = 0;
  long long boost_frame = 0;
};

const Fixture& Reference() {
  static const Fixture* fixture = [] {
    auto* f = new Fixture;
    const ConfigReader root =
        ConfigReader::FromFile(std::string(IRTRACK_SOURCE_DIR) + "/data/scenarios/paper.yaml");
    f->scenario = sim::ParseScenario(root);
    const RenderConfig config = ParseRenderConfig(root, f->scenario);
    f->truth = sim::SimulateScenario(f->scenario);
    const auto cameras = sim::BuildCameras(f->scenario, f->truth);
    f->renderer = std::make_unique<FrameRenderer>(config, f->scenario, f->truth, cameras);
    const double rate = cameras[0].frame_rate_hz;
    f->boost_frame = static_cast<long long>(0.5 * f->truth.BurnoutTime() * rate);
    f->midcourse_frame = static_cast<long long>(
        0.5 * (f->truth.BurnoutTime() + f->truth.Event("apogee").state.t_s) * rate);
    return f;
  }();
  return *fixture;
}

void RenderFrame(benchmark::State& state, bool boost) {
  const Fixture& f = Reference();
  cv::Mat1w pixels;
  long long frame = boost ? f.boost_frame : f.midcourse_frame;
  for (auto _ : state) {
    f.renderer->RenderInto(0, frame, &pixels);
    benchmark::DoNotOptimize(pixels.data);
    ++frame;  // a new frame each time (new noise, new position)
  }
  state.counters["pixels"] = static_cast<double>(pixels.total());
}

void BM_RenderMidcourse(benchmark::State& state) { RenderFrame(state, false); }
void BM_RenderBoost(benchmark::State& state) { RenderFrame(state, true); }

// Render + encode + write one midcourse frame: PNG at the level given
// (render/png_encoder.h), FITS plain / Rice / gzip, the HDF5 chunk.
void BM_RenderAndPng(benchmark::State& state) {
  const Fixture& f = Reference();
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "irtrack_render_bench.png";
  cv::Mat1w pixels;
  std::vector<std::uint8_t> bytes;
  long long frame = f.midcourse_frame;
  const int level = static_cast<int>(state.range(0));
  for (auto _ : state) {
    f.renderer->RenderInto(0, frame++, &pixels);
    bytes = EncodePng16(pixels, level);
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                static_cast<std::streamsize>(bytes.size()));
  }
  state.counters["MB_per_frame"] = static_cast<double>(bytes.size()) / 1e6;
  std::filesystem::remove(path);
}

void BM_RenderAndFits(benchmark::State& state) {
  const Fixture& f = Reference();
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "irtrack_render_bench.fits";
  const FitsCompression compression = state.range(0) == 1   ? FitsCompression::kRice
                                      : state.range(0) == 2 ? FitsCompression::kGzip
                                                            : FitsCompression::kNone;
  state.SetLabel(FitsCompressionName(compression));
  cv::Mat1w pixels;
  long long frame = f.midcourse_frame;
  for (auto _ : state) {
    f.renderer->RenderInto(0, frame++, &pixels);
    WriteFitsU16(path, pixels, {{"FRAME", frame, "frame index"}}, compression);
  }
  state.counters["MB_per_frame"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  std::filesystem::remove(path);
}

void BM_RenderAndHdf5Chunk(benchmark::State& state) {
  const Fixture& f = Reference();
  cv::Mat1w pixels;
  std::vector<std::uint8_t> chunk;
  long long frame = f.midcourse_frame;
  for (auto _ : state) {
    f.renderer->RenderInto(0, frame++, &pixels);
    chunk = CompressFrameChunk(pixels);
    benchmark::DoNotOptimize(chunk.data());
  }
  state.counters["MB_per_frame"] = static_cast<double>(chunk.size()) / 1e6;
}

void BM_RowNormals(benchmark::State& state) {
  constexpr int kWidth = 1280, kHeight = 960;
  const int nb = kWidth / 4;
  std::vector<float> z(4 * nb);
  long long frame = 0;
  for (auto _ : state) {
    for (int y = 0; y < kHeight; ++y) {
      RowNormals(KeyFor(1, "bench", Stream::kPixelNoise), static_cast<std::uint32_t>(y * nb), frame, nb,
                 z.data());
      benchmark::DoNotOptimize(z.data());
    }
    ++frame;
  }
}

void BM_Truth(benchmark::State& state) {
  const Fixture& f = Reference();
  long long frame = f.midcourse_frame;
  for (auto _ : state) benchmark::DoNotOptimize(f.renderer->Truth(0, frame++));
}

BENCHMARK(BM_RenderMidcourse)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderBoost)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderAndPng)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(6)->Arg(9)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderAndFits)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderAndHdf5Chunk)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RowNormals)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Truth)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace irtrack::render

BENCHMARK_MAIN();
