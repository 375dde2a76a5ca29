# SPDX-License-Identifier: MIT
# Runs `irtrack run SCENARIO --out OUT` and checks the printed table and the files.
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${IRTRACK} run ${SCENARIO} --out ${OUT} --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "irtrack run exited ${rc}: ${err}")
endif()
foreach(pattern "impact error \\[km\\]" "irtrack subpixel" "irtrack paper" "paper \\(published\\)" "34.001")
  if(NOT out MATCHES "${pattern}")
    message(FATAL_ERROR "output lacks '${pattern}'")
  endif()
endforeach()
foreach(f scenario.yaml cameras.yaml truth/trajectory.csv truth/events.yaml estimate.yaml estimate_paper.yaml
          report.yaml report_paper.yaml run_summary.txt sat1/tracks.csv sat1/detections.csv sat1/burnout.yaml
          sat2/tracks.csv)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
file(REMOVE_RECURSE ${OUT})
