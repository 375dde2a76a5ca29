// SPDX-License-Identifier: MIT
// irtrack render SCENARIO.yaml --out DIR [--format png|fits|hdf5|both|LIST]
//     [--png-compression 0-9] [--fits-compression [none|rice|gzip]]
//     [--frames FIRST:LAST] [--every N] [--quiet] [--threads N]
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/commands.h"
#include "apps/scenario_file.h"
#include "core/error.h"
#include "core/threads.h"
#include "render/dataset_writer.h"
#include "render/frame_renderer.h"
#include "render/progress.h"
#include "sim/scenario.h"

namespace irtrack::apps {

namespace {

long long ParseFrameIndex(const std::string& text, const std::string& spec) {
  size_t used = 0;
  long long value = -1;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || value < 0) {
    throw ConfigError("--frames " + spec + ": '" + text + "' is not a frame index (a whole number >= 0)");
  }
  return value;
}

// FIRST:LAST (LAST exclusive), FIRST: (to the end), :LAST, or a single FRAME.
void ParseFrames(const std::string& spec, render::DatasetOptions* options) {
  if (spec.empty()) return;
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) {
    options->first_frame = ParseFrameIndex(spec, spec);
    options->end_frame = options->first_frame + 1;
    return;
  }
  const std::string first = spec.substr(0, colon);
  const std::string last = spec.substr(colon + 1);
  options->first_frame = first.empty() ? 0 : ParseFrameIndex(first, spec);
  options->end_frame = last.empty() ? -1 : ParseFrameIndex(last, spec);
}

}  // namespace

void AddRenderCommand(CLI::App& app) {
  struct Args {
    std::string scenario;
    std::string out;
    std::string format = "png";
    std::string frames;
    long long every = 1;
    bool quiet = false;
    int threads = 0;
    int png_compression = render::kDefaultPngCompression;
    std::string fits_compression = "none";
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render the scenario's IR frames (16-bit PNG, FITS and/or HDF5) with their truth");
  cmd->add_option("scenario", args->scenario, "scenario YAML file (with a render: section)")->required();
  cmd->add_option("--out", args->out, "output directory (must not exist)")->required()->check(NonEmpty());
  cmd->add_option("--format", args->format,
                  "image formats: png, fits, hdf5, both (png and fits) or a comma list such as png,hdf5 "
                  "(default png)");
  cmd->add_option("--png-compression", args->png_compression,
                  "PNG compression 0-9: 0 none, 1 Huffman-only (default: fastest, within 1 % of zlib's "
                  "level 1 size), 2-9 zlib's levels (at most 8 % smaller, 4-160x slower)")
      ->check(CLI::Range(0, 9));
  // Given without a value: rice, the usual compressed form.
  cmd->add_option("--fits-compression", args->fits_compression,
                  "FITS tile compression: none (default), rice (lossless, ~3x smaller; what a bare "
                  "--fits-compression means) or gzip")
      ->expected(0, 1)
      ->default_str("rice")
      ->check(CLI::IsMember({"none", "rice", "gzip"}))
      // What --help shows: the default when the flag is absent.
      ->option_text("[none|rice|gzip]=none");
  cmd->add_option("--frames", args->frames,
                  "frames FIRST:LAST (LAST exclusive; FIRST: or :LAST open-ended, or one FRAME); "
                  "default: all");
  cmd->add_option("--every", args->every, "write every N-th frame (default 1)");
  cmd->add_flag("--quiet", args->quiet, "no progress bar and no summary");
  cmd->add_option("--threads", args->threads, "render threads (default: all cores)")
      ->check(CLI::Range(0, kMaxThreads));
  cmd->callback([args]() {
    const ConfigReader root = ConfigReader::FromFile(args->scenario);
    const ScenarioFile file = ParseScenarioFile(root);
    if (!file.render) root.Fail("render", "is required by irtrack render but missing");
    render::DatasetOptions options;
    options.out_dir = args->out;
    render::ParseDatasetFormats(args->format, &options);
    options.png_compression = args->png_compression;
    options.fits_compression = render::ParseFitsCompression(args->fits_compression);
    if (options.fits_compression != render::FitsCompression::kNone && !options.write_fits) {
      throw ConfigError("--fits-compression " + args->fits_compression + ": needs --format fits (or both)");
    }
    ParseFrames(args->frames, &options);
    options.every = args->every;
    options.threads = args->threads;
    options.progress = !args->quiet && render::StderrIsTerminal();
    // Fail before the flight is simulated rather than after.
    std::error_code ec;
    if (std::filesystem::exists(options.out_dir, ec)) {
      throw InputError(options.out_dir.string() +
                       ": output directory already exists (choose another --out or remove it)");
    }
    const sim::TruthTrajectory truth = sim::SimulateScenario(file.sim);
    const std::vector<sim::SatelliteCamera> cameras = sim::BuildCameras(file.sim, truth);
    const render::FrameRenderer renderer(*file.render, file.sim, truth, cameras);
    const render::DatasetSummary summary = render::WriteDataset(renderer, options);
    if (!args->quiet) std::cout << render::DatasetSummaryText(summary, options);
  });
}

}  // namespace irtrack::apps
