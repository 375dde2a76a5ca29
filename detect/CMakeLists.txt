# SPDX-License-Identifier: MIT
# irtrack_detect: background, matched filter, PSF-fit centroids, tracks,
# burn-out from the signature, dataset IO and scoring. Depends on core,
# OpenCV, Ceres, cfitsio and HDF5 only: never on sim/ or render/ (the detector sees
# pixels and a static camera description, never the truth).
irtrack_add_library(NAME irtrack_detect
  SRCS
    background.cc
    burnout.cc
    burnout_subframe.cc
    centroid_detector.cc
    cramer_rao.cc
    dataset_io.cc
    frame_io.cc
    hdf5_frames.cc
    limb_mask.cc
    plume_fit.cc
    psf_fit.cc
    scoring.cc
    tracker.cc
  DEPS irtrack_core opencv_core opencv_imgproc opencv_imgcodecs Ceres::ceres Eigen3::Eigen
       PkgConfig::CFITSIO PkgConfig::HDF5 PkgConfig::ZLIB Threads::Threads)
# The hot loops carry "#pragma omp simd reduction" so float sums vectorize;
# this enables only that pragma (no OpenMP runtime). On x86-64 the
# x86-64-v4 clones (core/vector_clones.h) use 512-bit vectors, which GCC's
# generic tuning would otherwise split in two.
target_compile_options(irtrack_detect PRIVATE -fopenmp-simd)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(irtrack_detect PRIVATE -mprefer-vector-width=512)
endif()
