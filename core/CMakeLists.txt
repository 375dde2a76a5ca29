# SPDX-License-Identifier: MIT
irtrack_add_library(NAME irtrack_core
  SRCS config_reader.cc csv.cc markup.cc output_dir.cc strings.cc utc_time.cc
  DEPS yaml-cpp Eigen3::Eigen)
