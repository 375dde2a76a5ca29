# SPDX-License-Identifier: MIT
# Unit tests of detect/. Frames are synthesized in the tests (a test double
# of the renderer, tests/detect/synthetic_frame.h) with fixed seeds.
add_library(irtrack_detect_testing STATIC synthetic_frame.cc synthetic_dataset.cc)
target_link_libraries(irtrack_detect_testing PUBLIC irtrack_detect)
irtrack_set_common(irtrack_detect_testing)

irtrack_add_test(NAME detect/centroid_detector_test
  SRCS centroid_detector_test.cc DEPS irtrack_detect irtrack_detect_testing)
irtrack_add_test(NAME detect/psf_fit_test SRCS psf_fit_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/cramer_rao_test SRCS cramer_rao_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/background_test
  SRCS background_test.cc DEPS irtrack_detect irtrack_detect_testing)
# The same tests on the detector built for baseline x86-64 (no clones, no
# AVX-512 kernels: core/vector_clones.h), what a machine without AVX-512 or
# AVX2 runs.
irtrack_add_baseline_library(irtrack_detect_baseline irtrack_detect)
add_library(irtrack_detect_testing_baseline STATIC synthetic_frame.cc synthetic_dataset.cc)
target_link_libraries(irtrack_detect_testing_baseline PUBLIC irtrack_detect_baseline)
irtrack_set_common(irtrack_detect_testing_baseline)
foreach(name background_test centroid_detector_test)
  irtrack_add_test(NAME detect/${name}_baseline SRCS ${name}.cc
    DEPS irtrack_detect_baseline irtrack_detect_testing_baseline)
endforeach()
irtrack_add_test(NAME detect/tracker_test SRCS tracker_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/hdf5_frames_test SRCS hdf5_frames_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/burnout_test SRCS burnout_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/frame_io_test SRCS frame_io_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/limb_mask_test SRCS limb_mask_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/dataset_io_test
  SRCS dataset_io_test.cc DEPS irtrack_detect irtrack_detect_testing)
irtrack_add_test(NAME detect/scoring_test
  SRCS scoring_test.cc DEPS irtrack_detect irtrack_detect_testing)
irtrack_add_test(NAME detect/plume_fit_test
  SRCS plume_fit_test.cc DEPS irtrack_detect irtrack_detect_testing)
