# SPDX-License-Identifier: MIT
# Unit tests of core/: one binary per header.
irtrack_add_test(NAME core/config_reader_test SRCS config_reader_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/csv_test SRCS csv_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/output_dir_test SRCS output_dir_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/error_test SRCS error_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/units_test SRCS units_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/utc_time_test SRCS utc_time_test.cc DEPS irtrack_core)
irtrack_add_test(NAME core/scalar_test SRCS scalar_test.cc DEPS irtrack_core Ceres::ceres)
irtrack_add_test(NAME core/detection_test SRCS detection_test.cc DEPS irtrack_core Eigen3::Eigen)
irtrack_add_test(NAME core/threads_test SRCS threads_test.cc DEPS irtrack_core Threads::Threads)
