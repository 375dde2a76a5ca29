# SPDX-License-Identifier: MIT
# apps: the irtrack command line. The library part (irtrack_apps) holds the
# command implementations so tests can call them; irtrack_main.cc is only
# argument parsing and exit codes.
irtrack_add_library(NAME irtrack_apps
  SRCS dataset_inputs.cc detect_command.cc estimate_command.cc pipeline.cc render_command.cc run_command.cc
       scenario_file.cc simulate_command.cc
  DEPS irtrack_core irtrack_sim irtrack_render irtrack_detect irtrack_estimate CLI11::CLI11)

add_executable(irtrack irtrack_main.cc)
target_link_libraries(irtrack PRIVATE irtrack_apps)
irtrack_set_common(irtrack)
install(TARGETS irtrack RUNTIME DESTINATION bin)
