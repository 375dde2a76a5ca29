# SPDX-License-Identifier: MIT

# detect: ms per 1280x960 frame of the per-frame step (issue 4).
if(TARGET irtrack_detect)
  add_executable(detect_bench detect_bench.cc ${PROJECT_SOURCE_DIR}/tests/detect/synthetic_frame.cc)
  target_link_libraries(detect_bench PRIVATE irtrack_detect benchmark::benchmark)
  irtrack_set_common(detect_bench)
  # The reference frames are drawn by the renderer in-process (bench only:
  # detect/ itself never depends on render/).
  if(TARGET irtrack_render)
    target_link_libraries(detect_bench PRIVATE irtrack_render)
    target_compile_definitions(detect_bench PRIVATE IRTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
  # Helper of bench/compare_sep_sextractor.py: writes FITS frames, prints detections.
  add_executable(detect_fits_helper detect_fits_helper.cc
    ${PROJECT_SOURCE_DIR}/tests/detect/synthetic_frame.cc)
  target_link_libraries(detect_fits_helper PRIVATE irtrack_detect)
  irtrack_set_common(detect_fits_helper)
endif()

# render: ms per 1280x960 frame, rendering alone and render + PNG write (issue 3).
if(TARGET irtrack_render)
  add_executable(render_bench render_bench.cc)
  target_link_libraries(render_bench PRIVATE irtrack_render benchmark::benchmark)
  target_compile_definitions(render_bench PRIVATE IRTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  irtrack_set_common(render_bench)
endif()

# estimate: tracks -> estimate + impact on the reference scenario (issue 5).
if(TARGET irtrack_estimate)
  add_executable(estimate_bench estimate_bench.cc)
  target_link_libraries(estimate_bench PRIVATE irtrack_estimate irtrack_apps benchmark::benchmark)
  target_compile_definitions(estimate_bench PRIVATE IRTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  irtrack_set_common(estimate_bench)
endif()
