// SPDX-License-Identifier: MIT
// Synthetic datasets: every selected frame of every camera rendered and
// written to disk, with the truth beside it.
//
// Layout of DIR (written under DIR.partial-<pid>, renamed to DIR when
// complete, so an interrupted run never leaves a directory that looks done):
//   manifest.yaml                  version, seed, pixel convention, formats,
//                                  frame selection, resolved configuration,
//                                  the scenario file as parsed
//   scenario.yaml                  the scenario file as parsed
//   cameras.yaml                   sim::CamerasYaml + a `sensor:` block per camera
//   truth/trajectory.csv, truth/events.yaml    as `irtrack simulate`
//   <camera_id>/track.csv          as `irtrack simulate` (every frame)
//   <camera_id>/truth.csv          one row per written frame:
//     frame,t_s,u_px,v_px,centroid_u_px,centroid_v_px,signal_e,background_e,
//     peak_snr,in_fov,visible,phase          (see FrameTruth)
//   <camera_id>/frames/NNNNNN.png  16-bit grey PNG, frame index zero-padded to 6
//   <camera_id>/frames/NNNNNN.fits 16-bit FITS (BITPIX 16, BZERO 32768), same counts;
//                                  tile-compressed (Rice or gzip) with fits_compression
//   <camera_id>/frames.h5          all the camera's frames, their times and truth
//                                  (render/hdf5_writer.h)
//
// Frames render on `threads` workers (each RenderInto is independent); the
// thread that rendered a frame also encodes it (PNG, FITS and the HDF5
// chunk) and writes its PNG and FITS files. A bounded window of
// 2 x threads + 2 finished frames waits for the writer (the calling
// thread), which appends the truth rows and the HDF5 chunks in order, so
// memory does not grow with the number of frames and the bytes do not
// depend on the thread count.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <string>
#include <vector>

#include "render/fits_writer.h"
#include "render/frame_renderer.h"
#include "render/png_encoder.h"

namespace irtrack::render {

struct DatasetOptions {
  std::filesystem::path out_dir;  // must not exist
  bool write_png = true;
  bool write_fits = false;
  bool write_hdf5 = false;
  long long first_frame = 0;    // first frame index written
  long long end_frame = -1;     // one past the last; < 0: to each camera's last frame
  long long every = 1;          // write every N-th frame from first_frame
  int threads = 0;              // render workers; 0: all hardware threads
  bool progress = false;        // progress bar on stderr (the caller checks isatty)
  int png_compression = kDefaultPngCompression;  // 0-9 (render/png_encoder.h)
  FitsCompression fits_compression = FitsCompression::kNone;
};

struct DatasetSummary {
  struct Camera {
    std::string id;
    long long frames_written = 0;
    long long frames_with_target = 0;  // some target signal drawn
    double median_midcourse_peak_snr = 0.0;  // over written midcourse frames with a target
    double median_midcourse_signal_e = 0.0;
    double median_midcourse_background_e = 0.0;
    long long saturated_frames = 0;    // frames whose target peak exceeds the full well
  };
  std::vector<Camera> cameras;
  double seconds = 0.0;  // wall time
};

// The truth.csv header (the contract with detect/ and the scoring).
const std::vector<std::string>& TruthCsvHeader();

// Parses --format: png, fits, hdf5, both (png and fits) or a comma list of
// png, fits, hdf5. Throws ConfigError naming the option.
void ParseDatasetFormats(const std::string& spec, DatasetOptions* options);

// The frames of `camera` that `options` selects.
std::vector<long long> SelectedFrames(const sim::SatelliteCamera& camera,
                                      const DatasetOptions& options);

// Renders and writes the dataset. Throws ConfigError for a bad selection
// (no frame selected, every < 1, no format) and InputError if the directory
// exists or cannot be written; nothing is left at out_dir then.
DatasetSummary WriteDataset(const FrameRenderer& renderer, const DatasetOptions& options);

// The human summary printed by `irtrack render`.
std::string DatasetSummaryText(const DatasetSummary& summary, const DatasetOptions& options);

}  // namespace irtrack::render
