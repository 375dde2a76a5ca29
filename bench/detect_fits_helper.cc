// SPDX-License-Identifier: MIT
// Helper for bench/compare_sep_sextractor.py.
//
//   detect_fits_helper generate OUT_DIR [--frames N] [--sigma PX] [--snr X]
//                      [--seed K] [--sources M]
//     writes N 1280x960 FITS frames (smooth clutter, shot and read noise,
//     M point sources each on a random subpixel position, CRLB-SNR X) and
//     OUT_DIR/truth.csv (file,u_px,v_px,flux_e,crlb_u_px,crlb_v_px) and
//     OUT_DIR/sensor.csv (psf_sigma_px,gain_e_per_dn,saturation_dn).
//   detect_fits_helper detect --sigma PX --gain G FILE...
//     prints file,u_px,v_px,sigma_u_px,sigma_v_px,flux_e,snr,flags for every
//     detection and, last, "# ms_per_frame T" and "# ms_per_frame_mean T":
//     the median and the mean over the frames of the thread CPU time of the
//     per-frame step alone (file reading excluded), on one thread.
//   detect_fits_helper dataset DIR [--threads N]
//     irtrack detect + irtrack score on a dataset of irtrack render (the
//     detect library alone, without the rest of the irtrack command).
//   Both take --set NAME=VALUE for the detector options curvature_box_bins,
//   threshold_snr, min_snr, shape_chi2_sigma, calibrate_snr (experiments).
#include <opencv2/core.hpp>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "detect/centroid_detector.h"
#include "detect/cramer_rao.h"
#include "detect/dataset_io.h"
#include "detect/frame_io.h"
#include "detect/scoring.h"
#include "tests/detect/synthetic_frame.h"

namespace {

using irtrack::detect::testing::SyntheticFrameSpec;

// Sources keep this far from the border and from each other [px].
constexpr double kMarginPx = 40.0;

// CPU time of this thread [s]: the figure that does not depend on what
// else the machine runs.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double Arg(int argc, char** argv, const std::string& name, double fallback) {
  for (int i = 0; i + 1 < argc; ++i) {
    if (argv[i] == name) return std::atof(argv[i + 1]);
  }
  return fallback;
}

SyntheticFrameSpec Spec(double sigma) {
  SyntheticFrameSpec spec;
  spec.width_px = 1280;
  spec.height_px = 960;
  spec.psf_sigma_px = sigma;
  spec.background_e = 20000.0;
  spec.clutter_e = 1000.0;
  spec.clutter_scale_px = 400.0;
  spec.read_noise_e = 30.0;
  spec.gain_e_per_dn = 4.0;
  spec.bias_dn = 200.0;
  spec.full_well_e = 60000.0;
  spec.adc_bits = 14;
  return spec;
}

int Generate(const std::filesystem::path& out, int argc, char** argv) {
  const int frames = static_cast<int>(Arg(argc, argv, "--frames", 10));
  const double sigma = Arg(argc, argv, "--sigma", 1.0);
  const double snr = Arg(argc, argv, "--snr", 20.0);
  const int sources = static_cast<int>(Arg(argc, argv, "--sources", 20));
  std::mt19937_64 rng(static_cast<unsigned>(Arg(argc, argv, "--seed", 1)));
  std::filesystem::create_directories(out);
  SyntheticFrameSpec spec = Spec(sigma);
  const double flux = irtrack::detect::testing::FluxForSnr(spec, snr);
  std::ofstream truth(out / "truth.csv");
  truth << "file,u_px,v_px,flux_e,crlb_u_px,crlb_v_px\n";
  std::ofstream(out / "sensor.csv") << "psf_sigma_px,gain_e_per_dn,saturation_dn\n"
                                    << sigma << "," << spec.gain_e_per_dn << ","
                                    << spec.bias_dn + spec.full_well_e / spec.gain_e_per_dn << "\n";
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int f = 0; f < frames; ++f) {
    // Sources on a jittered grid, so they never blend.
    spec.sources.clear();
    const int cols = 5, rows = (sources + cols - 1) / cols;
    for (int k = 0; k < sources; ++k) {
      const double cell_w = (spec.width_px - 2 * kMarginPx) / cols;
      const double cell_h = (spec.height_px - 2 * kMarginPx) / rows;
      const double u = kMarginPx + (k % cols + 0.3 + 0.4 * unit(rng)) * cell_w;
      const double v = kMarginPx + (k / cols + 0.3 + 0.4 * unit(rng)) * cell_h;
      spec.sources.push_back({u, v, flux});
    }
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.fits", f);
    irtrack::detect::WriteFits16(out / name, irtrack::detect::testing::RenderSyntheticFrame(spec, rng),
                                 f * 0.1, "bench", f);
    for (const auto& s : spec.sources) {
      const auto b = irtrack::detect::PointSourceCramerRao(
          s.u_px, s.v_px, irtrack::detect::testing::NoiseModelOf(spec, flux));
      char line[256];
      std::snprintf(line, sizeof(line), "%s,%.6f,%.6f,%.3f,%.6f,%.6f\n", name, s.u_px, s.v_px,
                    flux, b.sigma_u_px, b.sigma_v_px);
      truth << line;
    }
  }
  return 0;
}

// --set NAME=VALUE overrides of the detector options.
irtrack::detect::DetectOptions OptionsFrom(int argc, char** argv) {
  irtrack::detect::DetectOptions o;
  for (int i = 0; i + 1 < argc; ++i) {
    if (std::string(argv[i]) != "--set") continue;
    const std::string kv = argv[i + 1];
    const size_t eq = kv.find('=');
    if (eq == std::string::npos) throw std::runtime_error("--set NAME=VALUE, got " + kv);
    const std::string name = kv.substr(0, eq);
    const double value = std::atof(kv.c_str() + eq + 1);
    if (name == "curvature_box_bins") o.curvature_box_bins = static_cast<int>(value);
    else if (name == "threshold_snr") o.threshold_snr = value;
    else if (name == "min_snr") o.min_snr = value;
    else if (name == "shape_chi2_sigma") o.shape_chi2_sigma = value;
    else if (name == "calibrate_snr") o.calibrate_snr = value != 0.0;
    else throw std::runtime_error("--set: unknown option " + name);
  }
  o.Validate();
  return o;
}

int Dataset(const std::filesystem::path& dir, int argc, char** argv) {
  irtrack::detect::DetectRunOptions options;
  options.detect = OptionsFrom(argc, argv);
  options.threads = static_cast<int>(Arg(argc, argv, "--threads", 0));
  options.quiet = true;
  for (const auto& c : irtrack::detect::DetectDataset(dir, options)) {
    std::printf("camera %s: %lld frames, %lld detections, %lld tracks, %.1f s\n",
                c.camera_id.c_str(), c.frames, c.detections, c.tracks, c.wall_s);
  }
  std::printf("%s", irtrack::detect::ScoreAndWriteReport(dir, irtrack::detect::ScoreOptions{}).c_str());
  return 0;
}

int Detect(int argc, char** argv) {
  cv::setNumThreads(1);
  irtrack::detect::FrameInfo info;
  info.camera_id = "bench";
  info.psf_sigma_px = Arg(argc, argv, "--sigma", 1.0);
  info.gain_e_per_dn = Arg(argc, argv, "--gain", 0.0);
  info.saturation_dn = Arg(argc, argv, "--saturation", 65535.0);
  irtrack::detect::CentroidDetector detector{OptionsFrom(argc, argv)};
  std::printf("file,u_px,v_px,sigma_u_px,sigma_v_px,flux_e,snr,flags\n");
  std::vector<double> seconds;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.rfind("--", 0) == 0) {
      ++i;
      continue;
    }
    const auto frame = irtrack::detect::ReadFrame(arg);
    const double start = ThreadCpuSeconds();
    const auto detections = detector.Detect(frame.image, info);
    seconds.push_back(ThreadCpuSeconds() - start);
    const std::string name = std::filesystem::path(arg).filename().string();
    for (const auto& d : detections) {
      std::printf("%s,%.6f,%.6f,%.6f,%.6f,%.3f,%.3f,%u\n", name.c_str(), d.pixel.x(), d.pixel.y(),
                  std::sqrt(d.pixel_covariance(0, 0)), std::sqrt(d.pixel_covariance(1, 1)),
                  d.flux_e, d.snr, d.flags);
    }
  }
  double median = 0.0, mean = 0.0;
  for (const double t : seconds) mean += t / static_cast<double>(seconds.size());
  if (!seconds.empty()) {
    std::nth_element(seconds.begin(), seconds.begin() + seconds.size() / 2, seconds.end());
    median = seconds[seconds.size() / 2];
  }
  std::printf("# ms_per_frame %.4f\n", 1e3 * median);
  std::printf("# ms_per_frame_mean %.4f\n", 1e3 * mean);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 3 && std::string(argv[1]) == "generate") return Generate(argv[2], argc, argv);
    if (argc >= 2 && std::string(argv[1]) == "detect") return Detect(argc, argv);
    if (argc >= 3 && std::string(argv[1]) == "dataset") return Dataset(argv[2], argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "detect_fits_helper: error: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: detect_fits_helper generate OUT_DIR [--frames N] [--sigma PX] [--snr X] "
               "[--seed K] [--sources M]\n"
               "       detect_fits_helper detect --sigma PX --gain G [--saturation DN] [--set K=V] FILE...\n"
               "       detect_fits_helper dataset DIR [--threads N] [--set K=V]\n");
  return 2;
}
