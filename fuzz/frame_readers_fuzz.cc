// SPDX-License-Identifier: MIT
// libFuzzer target: the frame readers (PNG, plain and tile-compressed FITS,
// HDF5).
#include <cstddef>
#include <cstdint>

#include "detect/frame_io.h"
#include "detect/hdf5_frames.h"
#include "fuzz/fuzz_util.h"

// Each reader gets the whole input (the seeds are frames of each format).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace irtrack;
  using fuzz::Refused;
  Refused([&] { detect::ReadFrame(fuzz::WriteInput("frame.png", data, size)); });
  Refused([&] { detect::ReadFrame(fuzz::WriteInput("frame.fits", data, size)); });
  const auto path = fuzz::WriteInput("frames.h5", data, size);
  Refused([&] {
    const detect::Hdf5FrameList list = detect::ListHdf5Frames(path);
    if (!list.frame.empty()) detect::ReadHdf5Frame(path, 0);
  });
  detect::CloseHdf5Frames();  // the reader keeps a file open per path
  return 0;
}
