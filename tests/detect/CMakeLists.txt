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
# The same tests on the portable kernels (detect/float_block.h), what a
# machine without AVX-512 runs.
foreach(name background_test centroid_detector_test)
  add_test(NAME detect/${name}_portable COMMAND detect_${name})
  set_tests_properties(detect/${name}_portable PROPERTIES LABELS unit
    ENVIRONMENT "IRTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR};IRTRACK_NO_AVX512=1")
endforeach()
irtrack_add_test(NAME detect/tracker_test SRCS tracker_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/burnout_test SRCS burnout_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/frame_io_test SRCS frame_io_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/limb_mask_test SRCS limb_mask_test.cc DEPS irtrack_detect)
irtrack_add_test(NAME detect/dataset_io_test
  SRCS dataset_io_test.cc DEPS irtrack_detect irtrack_detect_testing)
irtrack_add_test(NAME detect/scoring_test
  SRCS scoring_test.cc DEPS irtrack_detect irtrack_detect_testing)
