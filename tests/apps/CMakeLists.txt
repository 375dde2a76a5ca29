# SPDX-License-Identifier: MIT
# Tests of apps/: the campaign's key paths, definitions and statistics
# (unit), and whole campaigns from the command line (e2e, below).
irtrack_add_test(NAME apps/yaml_path_test SRCS yaml_path_test.cc DEPS irtrack_apps)
irtrack_add_test(NAME apps/campaign_test SRCS campaign_test.cc DEPS irtrack_apps)

# Whole campaigns on a short scenario (tests/data/campaign/short.yaml): one
# process (the reference), two shards merged, a resumed interruption, and
# under mpirun -np 2 when MPI was built and found; each must give the
# reference's runs.csv and summary.csv byte for byte.
set(IRTRACK_CAMPAIGN_WORK ${CMAKE_CURRENT_BINARY_DIR}/campaign)
function(irtrack_campaign_test mode)
  add_test(NAME apps/campaign_${mode}
    COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DIRTRACK=$<TARGET_FILE:irtrack>
            -DSCENARIO=${PROJECT_SOURCE_DIR}/tests/data/campaign/short.yaml
            -DWORK=${IRTRACK_CAMPAIGN_WORK} -DMPIEXEC=${IRTRACK_MPIEXEC}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/campaign_e2e.cmake)
  set_tests_properties(apps/campaign_${mode} PROPERTIES LABELS e2e TIMEOUT 900)
  if(mode STREQUAL "single")
    set_tests_properties(apps/campaign_${mode} PROPERTIES FIXTURES_SETUP campaign_reference)
  else()
    set_tests_properties(apps/campaign_${mode} PROPERTIES FIXTURES_REQUIRED campaign_reference)
  endif()
endfunction()
irtrack_campaign_test(single)
irtrack_campaign_test(shards)
irtrack_campaign_test(resume)
if(IRTRACK_MPIEXEC)
  irtrack_campaign_test(mpi)
endif()
