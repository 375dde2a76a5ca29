# SPDX-License-Identifier: MIT
# apps: the irtrack command line. The library part (irtrack_apps) holds the
# command implementations so tests can call them; irtrack_main.cc is only
# argument parsing and exit codes.
irtrack_add_library(NAME irtrack_apps
  SRCS dataset_inputs.cc detect_command.cc estimate_command.cc estimate_exports.cc pipeline.cc render_command.cc
       run_command.cc
       scenario_file.cc simulate_command.cc
  DEPS irtrack_core irtrack_sim irtrack_render irtrack_detect irtrack_estimate CLI11::CLI11)

# irtrack campaign / campaign-merge (apps/campaign.h). MPI is optional: with
# it, `mpirun -np K irtrack campaign ...` splits the jobs over the ranks.
target_sources(irtrack_apps PRIVATE campaign.cc campaign_tables.cc campaign_command.cc campaign_mpi.cc yaml_path.cc)
# The project enables only CXX, so MPI is found as its CXX component; only
# the C API is used (no deprecated C++ bindings).
set(IRTRACK_WITH_MPI AUTO CACHE STRING "Build irtrack campaign with MPI: ON, OFF or AUTO (ON when found)")
set(IRTRACK_MPIEXEC "" CACHE INTERNAL "mpirun for the campaign tests; empty without MPI")
if(IRTRACK_WITH_MPI STREQUAL "AUTO" OR IRTRACK_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX QUIET)
  if(NOT MPI_CXX_FOUND AND NOT IRTRACK_WITH_MPI STREQUAL "AUTO")
    message(FATAL_ERROR "IRTRACK_WITH_MPI=${IRTRACK_WITH_MPI} but no MPI found (apt-get install libopenmpi-dev openmpi-bin)")
  endif()
  if(MPI_CXX_FOUND)
    message(STATUS "irtrack campaign: with MPI ${MPI_CXX_VERSION} (${MPIEXEC_EXECUTABLE})")
    set_source_files_properties(campaign_mpi.cc PROPERTIES COMPILE_DEFINITIONS IRTRACK_WITH_MPI=1)
    target_link_libraries(irtrack_apps PRIVATE MPI::MPI_CXX)
    set(IRTRACK_MPIEXEC "${MPIEXEC_EXECUTABLE}" CACHE INTERNAL "mpirun for the campaign tests; empty without MPI")
  endif()
endif()

add_executable(irtrack irtrack_main.cc)
target_link_libraries(irtrack PRIVATE irtrack_apps)
# irtrack report (report/, which reads what apps/ writes).
target_link_libraries(irtrack PRIVATE irtrack_report)
irtrack_set_common(irtrack)
install(TARGETS irtrack RUNTIME DESTINATION bin)
