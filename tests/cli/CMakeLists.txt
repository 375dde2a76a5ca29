# SPDX-License-Identifier: MIT
# Command-line tests of `irtrack simulate`, as GeographicLib tests its tools:
# each runs the real executable through run_cli.cmake, which checks the exit
# code, the one-line error naming the key (or the file), and that a failed
# run writes nothing. Inputs: tests/data/sim/*.yaml (paper.yaml with one
# defect each).
set(IRTRACK_CLI_DATA ${PROJECT_SOURCE_DIR}/tests/data/sim)
set(IRTRACK_CLI_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)

# irtrack_cli_test(NAME name SCENARIO file EXIT code [STDERR re] [STDOUT re]
#                  [FILES a|b] [EXISTING_OUT])
function(irtrack_cli_test)
  cmake_parse_arguments(ARG "EXISTING_OUT" "NAME;SCENARIO;EXIT;STDERR;STDOUT;FILES" "" ${ARGN})
  set(args -DIRTRACK=$<TARGET_FILE:irtrack> -DSCENARIO=${ARG_SCENARIO}
           -DOUT=${IRTRACK_CLI_OUT}/${ARG_NAME} -DEXPECT_EXIT=${ARG_EXIT})
  if(DEFINED ARG_STDERR)
    list(APPEND args "-DSTDERR_REGEX=${ARG_STDERR}")
  endif()
  if(DEFINED ARG_STDOUT)
    list(APPEND args "-DSTDOUT_REGEX=${ARG_STDOUT}")
  endif()
  if(DEFINED ARG_FILES)
    list(APPEND args "-DEXPECT_FILES=${ARG_FILES}")
  endif()
  if(ARG_EXISTING_OUT)
    list(APPEND args -DEXISTING_OUT=1)
  endif()
  add_test(NAME cli/${ARG_NAME}
           COMMAND ${CMAKE_COMMAND} ${args} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_cli.cmake)
  set_tests_properties(cli/${ARG_NAME} PROPERTIES LABELS "cli" TIMEOUT 60)
endfunction()

# Bad input: exit code 2 (configuration error), one line naming file:line
# and the key path, nothing written. The line numbers are those of the
# defect in each file (a missing key: the first line of its map; malformed
# YAML: where yaml-cpp gives up, the defect's line or the next).
irtrack_cli_test(NAME simulate_rejects_missing_key EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/missing_key.yaml
  STDERR "missing_key\\.yaml:18: vehicle\\.thrust_vac_n: is required but missing")
irtrack_cli_test(NAME simulate_rejects_unknown_key EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/unknown_key.yaml
  STDERR "unknown_key\\.yaml:40: line_of_sight\\.aberation: unknown key")
irtrack_cli_test(NAME simulate_rejects_duplicate_key EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/duplicate_key.yaml
  STDERR "duplicate_key\\.yaml:66: satellites\\[0\\]\\.camera\\.frame_rate_hz: duplicate key \\(first given at line 64")
irtrack_cli_test(NAME simulate_names_the_nearest_key EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/unknown_key.yaml
  STDERR "aberation: unknown key; did you mean 'aberration'\\?")
irtrack_cli_test(NAME simulate_rejects_wrong_type EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/wrong_type.yaml
  STDERR "wrong_type\\.yaml:51: satellites\\[0\\]\\.camera\\.frame_rate_hz: must be a number, got 'fast'")
irtrack_cli_test(NAME simulate_rejects_negative_fov EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/negative_fov.yaml
  STDERR "negative_fov\\.yaml:63: satellites\\[1\\]\\.camera\\.fov_deg\\[0\\]: must be in \\[0\\.0001, 179\\], got -2\\.0")
irtrack_cli_test(NAME simulate_rejects_satellite_below_ground EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/satellite_below_ground.yaml
  STDERR "satellite_below_ground\\.yaml:46: satellites\\[0\\]\\.altitude_m: must be in \\[100000, [0-9e+]+\\], got -500\\.0")
irtrack_cli_test(NAME simulate_rejects_malformed_yaml EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/malformed.yaml
  STDERR "malformed\\.yaml:5[12]: malformed YAML")
irtrack_cli_test(NAME simulate_rejects_missing_file EXIT 2
  SCENARIO ${IRTRACK_CLI_DATA}/does_not_exist.yaml
  STDERR "does_not_exist\\.yaml: cannot open")

# An existing --out is refused and left as it was.
irtrack_cli_test(NAME simulate_refuses_existing_out EXIT nonzero EXISTING_OUT
  SCENARIO ${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml
  STDERR "simulate_refuses_existing_out: output directory already exists")

# The reference scenario: the summary and every file of the dataset.
irtrack_cli_test(NAME simulate_paper EXIT 0
  SCENARIO ${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml
  STDOUT "ground range +[0-9.]+ km.*apogee +[0-9.]+ km.*burn-out +t = [0-9.]+ s.*impact +t = [0-9.]+ s.*camera sat1: [0-9]+ frames at 10 Hz, target visible in 100\\.0 % of frames, [0-9]+ m/px.*camera sat2: [0-9]+ frames at 10 Hz, target visible in 100\\.0 % of frames"
  FILES "truth/trajectory.csv|truth/events.yaml|cameras.yaml|sat1/track.csv|sat2/track.csv")

# A camera that never sees the target is not an error, but said plainly.
irtrack_cli_test(NAME simulate_reports_camera_that_never_sees EXIT 0
  SCENARIO ${IRTRACK_CLI_DATA}/pointed_away.yaml
  STDOUT "camera sat1: [^\n]*target visible in 100\\.0 %.*camera sat2: [^\n]*NEVER SEES THE TARGET"
  FILES "cameras.yaml|sat2/track.csv")

# Option values that would mean "not given" (0, NaN, negative, empty) and
# thread counts past the cap are refused before any work (issue 21).
function(irtrack_cli_error NAME REGEX)
  add_test(NAME cli/${NAME}
           COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack> "-DARGS=${ARGN}" -DEXPECT_EXIT=2
                   "-DREGEX=${REGEX}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
  set_tests_properties(cli/${NAME} PROPERTIES LABELS "cli" TIMEOUT 60)
endfunction()
set(paper ${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml)
irtrack_cli_error(detect_rejects_zero_psf_sigma "--psf-sigma-px: must be > 0, got 0"
  detect ${IRTRACK_CLI_OUT}/none --psf-sigma-px 0)
irtrack_cli_error(detect_rejects_nan_gain "--gain-e-per-dn: 'nan' is not a finite number"
  detect ${IRTRACK_CLI_OUT}/none --gain-e-per-dn nan)
irtrack_cli_error(estimate_rejects_negative_burnout "--burnout-s: must be > 0, got -5"
  estimate ${IRTRACK_CLI_OUT}/none --burnout-s -5)
# (CMake drops the empty argument: CLI11 then reports the value missing.)
irtrack_cli_error(run_rejects_empty_out "--out: (must not be empty|1 required)" run ${paper} --out "")
irtrack_cli_error(run_rejects_too_many_threads "--threads: Value 100000 not in range 0 to 1024"
  run ${paper} --threads 100000)
irtrack_cli_error(render_rejects_too_many_threads "--threads: Value 5000 not in range 0 to 1024"
  render ${paper} --out ${IRTRACK_CLI_OUT}/threads --threads 5000)
irtrack_cli_error(unknown_command_is_named "unknown command 'rnu'; did you mean 'run'\\?" rnu ${paper})
irtrack_cli_error(campaign_rejects_zero_runs "--runs: must be > 0, got 0"
  campaign ${paper} --runs 0 --out ${IRTRACK_CLI_OUT}/campaign_zero)
