// SPDX-License-Identifier: MIT
#include "render/dataset_writer.h"

#include "core/utc_time.h"
#include "render/fits_wcs.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>


#include "core/config_reader.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/threads.h"
#include "core/output_dir.h"
#include "core/version.h"
#include "render/fits_writer.h"
#include "render/hdf5_writer.h"
#include "render/png_encoder.h"
#include "render/progress.h"
#include "sim/truth_io.h"

namespace irtrack::render {

namespace fs = std::filesystem;

namespace {

constexpr int kFrameDigits = 6;

std::string FrameName(long long frame, const char* extension) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%0*lld.%s", kFrameDigits, frame, extension);
  return buffer;
}

std::vector<FitsCard> FitsCards(const FrameRenderer& renderer, size_t camera_index,
                                const FrameTruth& truth) {
  const sim::SatelliteCamera& cam = renderer.camera(camera_index);
  const RenderConfig& c = renderer.config();
  const DetectorConfig& d = c.detector;
  std::vector<FitsCard> cards = {
      {"BUNIT", std::string("adu"), "16-bit counts (DN)"},
      {"T_S", truth.t_s, "[s] mid-exposure time since the scenario epoch"},
      {"CAMERA", cam.id, "camera id"},
      {"FRAME", truth.frame, "frame index"},
      {"EXPTIME", d.integration_time_s, "[s] integration time"},
      // EPOCH is FITS's (float) equinox: the scenario epoch has its own key.
      {"EPOCHUTC", renderer.scenario().epoch_utc, "scenario epoch (t = 0, launch), UTC"},
      {"SCENARIO", renderer.scenario().name, "scenario name"},
      {"SEED", static_cast<long long>(renderer.scenario().seed), "scenario seed"},
      {"IRTRACKV", std::string(kVersion), "irtrack version"},
      {"PIXCONV", std::string("FITS (1,1) = irtrack (u,v) = (0,0)"), "x_fits = u + 1, y_fits = v + 1"},
      {"SAT_X", cam.position_ecef.x(), "[m] satellite ECEF x"},
      {"SAT_Y", cam.position_ecef.y(), "[m] satellite ECEF y"},
      {"SAT_Z", cam.position_ecef.z(), "[m] satellite ECEF z"},
  };
  // Time of the frame (mid-exposure) and the celestial WCS at that time
  // (render/fits_wcs.h: catalog GCRS directions, TAN).
  const UtcTime mid = ParseUtc(renderer.scenario().epoch_utc, "scenario.epoch_utc").Plus(truth.t_s);
  const UtcTime start = mid.Plus(-0.5 * d.integration_time_s);
  const TanWcs wcs = FitTanWcs(cam, mid);
  const std::vector<FitsCard> time_and_wcs = {
      {"TIMESYS", std::string("UTC"), "time scale of DATE-OBS, MJD-OBS"},
      {"DATE-OBS", mid.Iso(6).substr(0, 26), "mid-exposure (= T_S after EPOCHUTC)"},
      {"MJD-OBS", mid.Mjd(), "[d] mid-exposure, MJD (UTC)"},
      {"DATE-BEG", start.Iso(6).substr(0, 26), "start of the exposure"},
      {"MJD-BEG", start.Mjd(), "[d] start of the exposure, MJD (UTC)"},
      {"DATE-AVG", mid.Iso(6).substr(0, 26), "mid-exposure"},
      {"MJD-AVG", mid.Mjd(), "[d] mid-exposure, MJD (UTC)"},
      {"WCSAXES", 2LL, "celestial WCS: catalog GCRS directions"},
      {"CTYPE1", std::string("RA---TAN"), "gnomonic"},
      {"CTYPE2", std::string("DEC--TAN"), "gnomonic"},
      {"CUNIT1", std::string("deg"), ""},
      {"CUNIT2", std::string("deg"), ""},
      {"CRPIX1", wcs.crpix1, "principal point, FITS x (= CX + 1)"},
      {"CRPIX2", wcs.crpix2, "principal point, FITS y (= CY + 1)"},
      {"CRVAL1", wcs.crval1_deg, "[deg] RA at CRPIX"},
      {"CRVAL2", wcs.crval2_deg, "[deg] Dec at CRPIX"},
      {"CD1_1", wcs.cd_deg(0, 0), "[deg/px]"},
      {"CD1_2", wcs.cd_deg(0, 1), "[deg/px]"},
      {"CD2_1", wcs.cd_deg(1, 0), "[deg/px]"},
      {"CD2_2", wcs.cd_deg(1, 1), "[deg/px]"},
      {"RADESYS", std::string("ICRS"), "GCRS axes (geocentric, ICRS-aligned)"},
      {"WCSRESPX", wcs.max_residual_px, "[px] largest TAN fit residual over the frame"},
      {"WCSEOP", std::string("UT1-UTC=0, xp=yp=0"), "Earth orientation assumed (ERFA IAU 2006/2000A)"},
  };
  cards.insert(cards.end(), time_and_wcs.begin(), time_and_wcs.end());
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      cards.push_back({"CFE" + std::to_string(i + 1) + std::to_string(j + 1), cam.cam_from_ecef(i, j),
                       "cam_from_ecef row " + std::to_string(i + 1) + " (camera axis in ECEF)"});
    }
  }
  const std::vector<FitsCard> sensor = {
      {"FX", cam.intrinsics[0], "[px] focal length, columns"},
      {"FY", cam.intrinsics[1], "[px] focal length, rows"},
      {"CX", cam.intrinsics[2], "[px] principal point u (irtrack convention)"},
      {"CY", cam.intrinsics[3], "[px] principal point v (irtrack convention)"},
      {"PSFSIG", c.optics.psf_sigma_px, "[px] Gaussian PSF sigma"},
      {"GAIN", d.gain_e_per_dn, "[e-/DN] conversion gain"},
      {"RDNOISE", d.read_noise_e, "[e-] read noise rms"},
      {"BIAS", d.bias_dn, "[DN] bias"},
      {"FULLWELL", d.full_well_e, "[e-] full well"},
      {"SATURATE", std::min<double>(d.AdcMaxDn(), std::floor(d.full_well_e / d.gain_e_per_dn + d.bias_dn)),
       "[DN] counts of a full well"},
      {"ADCBITS", static_cast<long long>(d.adc_bits), "ADC resolution [bit]"},
      {"DARKCUR", d.dark_current_e_per_s, "[e-/s] dark current"},
      {"QE", d.quantum_efficiency, "quantum efficiency"},
  };
  cards.insert(cards.end(), sensor.begin(), sensor.end());
  return cards;
}

std::string ManifestYaml(const FrameRenderer& renderer, const DatasetOptions& options,
                         const std::vector<std::vector<long long>>& frames) {
  const sim::Scenario& s = renderer.scenario();
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  out << YAML::Key << "schema_version" << YAML::Value << 1;
  out << YAML::Key << "created_by" << YAML::Value << "irtrack render";
  out << YAML::Key << "irtrack_version" << YAML::Value << kVersion;
  out << YAML::Key << "scenario_file" << YAML::Value << s.file;
  out << YAML::Key << "scenario_name" << YAML::Value << s.name;
  out << YAML::Key << "seed" << YAML::Value << s.seed;
  out << YAML::Key << "epoch_utc" << YAML::Value << s.epoch_utc;
  out << YAML::Key << "pixel_convention" << YAML::Value
      << "u = column, v = row; the centre of pixel (0,0) is at (0,0), pixel (i,j) covers "
         "u in [i-0.5, i+0.5) and v in [j-0.5, j+0.5). PNG row 0 is v = 0. FITS pixel (1,1) "
         "is (u,v) = (0,0): x_fits = u + 1, y_fits = v + 1.";
  out << YAML::Key << "time_convention" << YAML::Value
      << "t_s = seconds since the scenario epoch (launch = 0); a frame's t_s is the middle of its "
         "exposure";
  out << YAML::Key << "formats" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  if (options.write_png) out << "png";
  if (options.write_fits) out << "fits";
  if (options.write_hdf5) out << "hdf5";
  out << YAML::EndSeq;
  if (options.write_png) out << YAML::Key << "png_compression" << YAML::Value << options.png_compression;
  if (options.write_fits) {
    out << YAML::Key << "fits_compression" << YAML::Value << FitsCompressionName(options.fits_compression);
  }
  out << YAML::Key << "frames" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "first" << YAML::Value << options.first_frame;
  out << YAML::Key << "end_exclusive" << YAML::Value;
  if (options.end_frame < 0) {
    out << "last frame + 1";
  } else {
    out << options.end_frame;
  }
  out << YAML::Key << "every" << YAML::Value << options.every;
  out << YAML::EndMap;
  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (size_t i = 0; i < renderer.num_cameras(); ++i) {
    const sim::SatelliteCamera& cam = renderer.camera(i);
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << cam.id;
    out << YAML::Key << "num_frames" << YAML::Value << cam.num_frames;
    out << YAML::Key << "frames_written" << YAML::Value << static_cast<long long>(frames[i].size());
    if (!frames[i].empty()) {
      out << YAML::Key << "first_written" << YAML::Value << frames[i].front();
      out << YAML::Key << "last_written" << YAML::Value << frames[i].back();
    }
    if (options.write_png || options.write_fits) {
      out << YAML::Key << "frame_files" << YAML::Value << cam.id + "/frames/NNNNNN.{png,fits}";
    }
    if (options.write_hdf5) out << YAML::Key << "hdf5_file" << YAML::Value << cam.id + "/frames.h5";
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "truth_columns" << YAML::Value << YAML::Flow << TruthCsvHeader();
  out << YAML::Key << "peak_snr" << YAML::Value
      << "peak_e / sqrt(peak_e + background_e + read_noise_e^2 + gain^2/12 + (gain offset_rms_dn)^2 "
         "+ (prnu_rms sky_e)^2), peak_e = the largest expected target electrons in one pixel";
  out << YAML::Key << "line_of_sight" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "light_time" << YAML::Value << s.line_of_sight.light_time;
  out << YAML::Key << "aberration" << YAML::Value << s.line_of_sight.aberration;
  out << YAML::Key << "earth_margin_m" << YAML::Value << s.earth_margin_m;
  out << YAML::EndMap;
  out << YAML::Key << "flight" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "terminal_altitude_m" << YAML::Value << s.flight.terminal_altitude_m;
  out << YAML::Key << "sample_step_s" << YAML::Value << s.flight.sample_step_s;
  out << YAML::Key << "max_duration_s" << YAML::Value << s.flight.max_duration_s;
  out << YAML::EndMap;
  out << YAML::Key << "render" << YAML::Value << RenderConfigYaml(renderer.config());
  if (!s.resolved_yaml.empty()) {
    out << YAML::Key << "scenario" << YAML::Value << YAML::Load(s.resolved_yaml);
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  return values[mid];
}

struct Job {
  size_t camera = 0;
  long long frame = 0;
};

struct Result {
  FrameTruth truth;
  std::vector<std::uint8_t> hdf5_chunk;
};

Hdf5TruthRow TruthRow(const FrameTruth& t) {
  Hdf5TruthRow row;
  row.frame = t.frame;
  row.t_s = t.t_s;
  row.u_px = t.body_px.x();
  row.v_px = t.body_px.y();
  row.centroid_u_px = t.centroid_px.x();
  row.centroid_v_px = t.centroid_px.y();
  row.signal_e = t.signal_e;
  row.background_e = t.background_e;
  row.peak_snr = t.peak_snr;
  row.in_fov = t.in_fov ? 1 : 0;
  row.visible = t.visible ? 1 : 0;
  std::snprintf(row.phase, sizeof(row.phase), "%s", sim::PhaseName(t.phase));
  return row;
}

}  // namespace

const std::vector<std::string>& TruthCsvHeader() {
  static const std::vector<std::string> header = {
      "frame",       "t_s",          "u_px",      "v_px",   "centroid_u_px", "centroid_v_px",
      "signal_e",    "background_e", "peak_snr",  "in_fov", "visible",       "phase"};
  return header;
}

std::vector<long long> SelectedFrames(const sim::SatelliteCamera& camera,
                                      const DatasetOptions& options) {
  std::vector<long long> frames;
  const long long end =
      options.end_frame < 0 ? camera.num_frames : std::min(options.end_frame, camera.num_frames);
  for (long long k = std::max(0LL, options.first_frame); k < end; k += options.every) frames.push_back(k);
  return frames;
}

void ParseDatasetFormats(const std::string& spec, DatasetOptions* options) {
  options->write_png = options->write_fits = options->write_hdf5 = false;
  std::stringstream list(spec == "both" ? std::string("png,fits") : spec);
  std::string name;
  bool any = false;
  while (std::getline(list, name, ',')) {
    if (name == "png") {
      options->write_png = true;
    } else if (name == "fits") {
      options->write_fits = true;
    } else if (name == "hdf5") {
      options->write_hdf5 = true;
    } else {
      throw ConfigError("--format " + spec + ": '" + name +
                        "' is not a format (expected png, fits, hdf5, both, or a comma list of png, fits, hdf5)");
    }
    any = true;
  }
  if (!any) throw ConfigError("--format: empty (expected png, fits, hdf5, both, or a comma list)");
}

DatasetSummary WriteDataset(const FrameRenderer& renderer, const DatasetOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.write_png && !options.write_fits && !options.write_hdf5) {
    throw ConfigError("--format: choose at least one of png, fits, hdf5");
  }
  if (options.every < 1) throw ConfigError("--every: must be at least 1, got " + std::to_string(options.every));
  if (options.first_frame < 0) {
    throw ConfigError("--frames: the first frame must be >= 0, got " + std::to_string(options.first_frame));
  }
  if (options.end_frame >= 0 && options.end_frame <= options.first_frame) {
    throw ConfigError("--frames FIRST:LAST: LAST (exclusive) must be greater than FIRST, got " +
                      std::to_string(options.first_frame) + ":" + std::to_string(options.end_frame));
  }
  if (options.png_compression < 0 || options.png_compression > 9) {
    throw ConfigError("png compression must be in [0, 9], got " + std::to_string(options.png_compression));
  }
  std::vector<std::vector<long long>> frames(renderer.num_cameras());
  std::vector<Job> jobs;
  std::string counts;
  for (size_t c = 0; c < renderer.num_cameras(); ++c) {
    frames[c] = SelectedFrames(renderer.camera(c), options);
    for (long long k : frames[c]) jobs.push_back({c, k});
    counts += (counts.empty() ? "" : ", ") + renderer.camera(c).id + " has " +
              std::to_string(renderer.camera(c).num_frames);
  }
  if (jobs.empty()) throw ConfigError("--frames: the selection contains no frame (" + counts + " frames)");

  StagingDir staging(options.out_dir);
  const fs::path root = staging.path();
  std::vector<YAML::Node> sensors;
  for (size_t c = 0; c < renderer.num_cameras(); ++c) {
    YAML::Node extra;
    extra["sensor"] = renderer.SensorYaml(c);
    sensors.push_back(extra);
    fs::create_directories(root / renderer.camera(c).id / (options.write_png || options.write_fits ? "frames" : ""));
  }
  sim::WriteSimulation(root, renderer.scenario(), renderer.truth(), renderer.cameras(), sensors);
  std::vector<std::unique_ptr<Hdf5FrameWriter>> hdf5(renderer.num_cameras());
  if (options.write_hdf5) {
    const YAML::Node cameras_yaml = YAML::LoadFile((root / "cameras.yaml").string())["cameras"];
    for (size_t c = 0; c < renderer.num_cameras(); ++c) {
      if (frames[c].empty()) continue;
      const sim::SatelliteCamera& cam = renderer.camera(c);
      hdf5[c] = std::make_unique<Hdf5FrameWriter>(root / cam.id / "frames.h5", cam.height_px, cam.width_px,
                                                  static_cast<long long>(frames[c].size()),
                                                  cameras_yaml[c]);
    }
  }
  if (!renderer.scenario().resolved_yaml.empty()) {
    WriteFileAtomically(root / "scenario.yaml", renderer.scenario().resolved_yaml);
  }

  const int threads = ResolveThreads(options.threads);
  const size_t window = 2 * static_cast<size_t>(threads) + 2;
  std::mutex mutex;
  std::condition_variable ready;  // a result arrived
  std::condition_variable space;  // the writer took one
  std::map<size_t, Result> results;
  size_t written = 0;
  bool stop = false;
  std::exception_ptr error;
  std::atomic<size_t> next{0};

  auto worker = [&]() {
    try {
      while (true) {
        const size_t i = next.fetch_add(1);
        if (i >= jobs.size()) return;
        {
          std::unique_lock<std::mutex> lock(mutex);
          space.wait(lock, [&] { return stop || i < written + window; });
          if (stop) return;
        }
        Result r;
        cv::Mat1w pixels;
        renderer.RenderInto(jobs[i].camera, jobs[i].frame, &pixels, &r.truth);
        // Encoded and written by this thread: the files do not depend on
        // the order the threads finish in.
        const fs::path dir = root / renderer.camera(jobs[i].camera).id / "frames";
        if (options.write_png) {
          thread_local std::vector<std::uint8_t> png;
          EncodePng16(pixels, options.png_compression, &png);
          WriteFile(dir / FrameName(jobs[i].frame, "png"), png.data(), png.size());
        }
        if (options.write_fits) {
          WriteFitsU16(dir / FrameName(jobs[i].frame, "fits"), pixels,
                       FitsCards(renderer, jobs[i].camera, r.truth), options.fits_compression);
        }
        if (options.write_hdf5) r.hdf5_chunk = CompressFrameChunk(pixels);
        std::lock_guard<std::mutex> lock(mutex);
        results.emplace(i, std::move(r));
        ready.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
      stop = true;
      ready.notify_all();
      space.notify_all();
    }
  };
  std::vector<std::thread> pool;
  auto join_all = [&]() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stop = true;
    }
    space.notify_all();
    for (std::thread& t : pool) {
      if (t.joinable()) t.join();
    }
  };
  StartThreads(threads, worker, [&] {
    std::lock_guard<std::mutex> lock(mutex);
    stop = true;
    space.notify_all();
  }, &pool);

  DatasetSummary summary;
  std::vector<CsvWriter> truth_csv(renderer.num_cameras(), CsvWriter(TruthCsvHeader()));
  std::vector<std::vector<double>> snr(renderer.num_cameras()), signal(renderer.num_cameras()),
      background(renderer.num_cameras());
  for (size_t c = 0; c < renderer.num_cameras(); ++c) {
    summary.cameras.push_back({});
    summary.cameras[c].id = renderer.camera(c).id;
  }
  ProgressBar progress("render", static_cast<long long>(jobs.size()), options.progress);
  try {
    for (size_t i = 0; i < jobs.size(); ++i) {
      Result r;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return error != nullptr || results.count(i) > 0; });
        if (error) std::rethrow_exception(error);
        r = std::move(results.at(i));
        results.erase(i);
        written = i + 1;
      }
      space.notify_all();
      const size_t c = jobs[i].camera;
      const FrameTruth& t = r.truth;
      if (hdf5[c]) hdf5[c]->Write(t.frame, t.t_s, r.hdf5_chunk, TruthRow(t));
      CsvWriter& csv = truth_csv[c];
      csv.Add(t.frame).Add(t.t_s, 12);
      csv.Add(t.body_px.x(), 10).Add(t.body_px.y(), 10);
      csv.Add(t.centroid_px.x(), 10).Add(t.centroid_px.y(), 10);
      csv.Add(t.signal_e, 8).Add(t.background_e, 8).Add(t.peak_snr, 6);
      csv.Add(t.in_fov ? 1 : 0).Add(t.visible ? 1 : 0).Add(sim::PhaseName(t.phase));
      csv.EndRow();
      DatasetSummary::Camera& s = summary.cameras[c];
      ++s.frames_written;
      if (t.drawn) {
        ++s.frames_with_target;
        if (t.phase == sim::Phase::kMidcourse) {
          snr[c].push_back(t.peak_snr);
          signal[c].push_back(t.signal_e);
          background[c].push_back(t.background_e);
        }
        if (t.peak_e + t.background_e > renderer.config().detector.full_well_e) ++s.saturated_frames;
      }
      progress.Update(static_cast<long long>(i + 1));
    }
  } catch (...) {
    join_all();
    throw;
  }
  join_all();
  progress.Finish();
  for (std::unique_ptr<Hdf5FrameWriter>& h : hdf5) {
    if (h) h->Close();
  }
  for (size_t c = 0; c < renderer.num_cameras(); ++c) {
    WriteFileAtomically(root / renderer.camera(c).id / "truth.csv", truth_csv[c].text());
    summary.cameras[c].median_midcourse_peak_snr = Median(snr[c]);
    summary.cameras[c].median_midcourse_signal_e = Median(signal[c]);
    summary.cameras[c].median_midcourse_background_e = Median(background[c]);
  }
  WriteFileAtomically(root / "manifest.yaml", ManifestYaml(renderer, options, frames));
  staging.Commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

std::string DatasetSummaryText(const DatasetSummary& summary, const DatasetOptions& options) {
  std::ostringstream out;
  long long total = 0;
  for (const DatasetSummary::Camera& c : summary.cameras) {
    total += c.frames_written;
    out << "  camera " << c.id << ": " << c.frames_written << " frames, target drawn in "
        << c.frames_with_target << ", target peak saturated in " << c.saturated_frames;
    if (c.median_midcourse_peak_snr > 0.0) {
      out << "; midcourse median peak SNR " << FormatNumber(std::round(c.median_midcourse_peak_snr * 10) / 10)
          << " (signal " << FormatNumber(std::round(c.median_midcourse_signal_e)) << " e-, background "
          << FormatNumber(std::round(c.median_midcourse_background_e)) << " e-/px)";
    }
    out << "\n";
  }
  out << "rendered " << total << " frames in " << FormatNumber(std::round(summary.seconds * 10) / 10)
      << " s to " << options.out_dir.string() << "\n";
  return out.str();
}

}  // namespace irtrack::render
