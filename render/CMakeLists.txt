# SPDX-License-Identifier: MIT
# render: IR signature, PSF and pixel integration, smear, background and
# clutter, sensor noise and quantization, dataset writing (PNG16, FITS, HDF5).
irtrack_add_library(NAME irtrack_render
  SRCS atmosphere_transmission.cc clutter.cc dataset_writer.cc deflate_huffman.cc fits_wcs.cc fits_writer.cc rice_coder.cc
       fixed_pattern.cc frame_renderer.cc hdf5_writer.cc noise.cc png_encoder.cc progress.cc psf.cc
       radiometry.cc render_config.cc
  DEPS irtrack_core irtrack_sim opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::CFITSIO
       PkgConfig::HDF5 PkgConfig::LIBDEFLATE PkgConfig::ZLIB PkgConfig::ERFA Threads::Threads yaml-cpp)
# The noise kernels are compiled for several instruction sets
# (render/noise.cc); no floating-point contraction keeps their bytes equal,
# and sqrt without errno lets the loops vectorize.
target_compile_options(irtrack_render PRIVATE -ffp-contract=off -fno-math-errno)
