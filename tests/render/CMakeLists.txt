# SPDX-License-Identifier: MIT
# Tests of render/: unit and property tests (GoogleTest), CLI tests of
# `irtrack render` (PASS_REGULAR_EXPRESSION), and the FITS check with astropy
# (and SExtractor) when Python 3 with astropy is installed.
add_library(irtrack_render_testing STATIC render_testing.cc)
target_link_libraries(irtrack_render_testing PUBLIC irtrack_render irtrack_testutil)
irtrack_set_common(irtrack_render_testing)

foreach(name counter_rng noise psf clutter fixed_pattern radiometry atmosphere_transmission
             render_config frame_renderer fits_writer progress dataset_writer deflate_huffman
             png_encoder)
  irtrack_add_test(NAME render/${name}_test SRCS ${name}_test.cc
    DEPS irtrack_render irtrack_render_testing)
endforeach()
# The celestial WCS against the reference cameras (estimate's fixture loads paper.yaml).
irtrack_add_test(NAME render/fits_wcs_test SRCS fits_wcs_test.cc DEPS irtrack_render irtrack_apps irtrack_testutil)
# The dataset's files are read back with the detector's readers.
target_link_libraries(render_dataset_writer_test PRIVATE irtrack_detect)

# Same bytes on every instruction set: the renderer built with its
# multi-versioned kernels (this CPU's best) and built for baseline x86-64.
irtrack_add_baseline_library(irtrack_render_baseline irtrack_render)
add_executable(render_frame_hash frame_hash_main.cc)
target_link_libraries(render_frame_hash PRIVATE irtrack_render)
add_executable(render_frame_hash_baseline frame_hash_main.cc)
target_link_libraries(render_frame_hash_baseline PRIVATE irtrack_render_baseline)
add_test(NAME render/same_bytes_on_every_isa
  COMMAND ${CMAKE_COMMAND} -DA=$<TARGET_FILE:render_frame_hash> -DB=$<TARGET_FILE:render_frame_hash_baseline>
          -DARG=${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_outputs.cmake)
set_tests_properties(render/same_bytes_on_every_isa PROPERTIES LABELS unit)

# CLI: a fresh output directory per CTest run (render/cli_setup empties it).
set(cli_out ${CMAKE_CURRENT_BINARY_DIR}/cli)
set(paper ${PROJECT_SOURCE_DIR}/data/scenarios/paper.yaml)
add_test(NAME render/cli_setup COMMAND ${CMAKE_COMMAND} -E rm -rf ${cli_out})
set_tests_properties(render/cli_setup PROPERTIES FIXTURES_SETUP render_cli LABELS cli)

add_test(NAME render/cli_frames
  COMMAND irtrack render ${paper} --out ${cli_out}/paper --frames 0:3 --format both)
set_tests_properties(render/cli_frames PROPERTIES
  FIXTURES_REQUIRED render_cli FIXTURES_SETUP render_cli_dataset LABELS cli
  PASS_REGULAR_EXPRESSION "rendered 6 frames in [0-9.]+ s to ")

# Every format at once, the compressed FITS (a bare --fits-compression:
# Rice, which check_hdf5.py checks) and HDF5 included: the detector gives the
# same detections from each (issue 24).
add_test(NAME render/cli_all_formats
  COMMAND irtrack render ${paper} --out ${cli_out}/formats --frames 600:606 --fits-compression
          --format png,fits,hdf5)
set_tests_properties(render/cli_all_formats PROPERTIES
  FIXTURES_REQUIRED render_cli FIXTURES_SETUP render_cli_formats LABELS cli
  PASS_REGULAR_EXPRESSION "rendered 12 frames in [0-9.]+ s to ")
add_test(NAME render/cli_formats_detect_same
  COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack> -DDATASET=${cli_out}/formats
          -P ${CMAKE_CURRENT_SOURCE_DIR}/formats_detect_same.cmake)
set_tests_properties(render/cli_formats_detect_same PROPERTIES
  FIXTURES_REQUIRED render_cli_formats LABELS cli)
# And plain FITS against PNG.
add_test(NAME render/cli_plain_formats
  COMMAND irtrack render ${paper} --out ${cli_out}/plain_formats --frames 600:606 --format both)
set_tests_properties(render/cli_plain_formats PROPERTIES
  FIXTURES_REQUIRED render_cli FIXTURES_SETUP render_cli_plain_formats LABELS cli
  PASS_REGULAR_EXPRESSION "rendered 12 frames in [0-9.]+ s to ")
add_test(NAME render/cli_plain_formats_detect_same
  COMMAND ${CMAKE_COMMAND} -DIRTRACK=$<TARGET_FILE:irtrack> -DDATASET=${cli_out}/plain_formats
          -DFORMATS=png,fits -P ${CMAKE_CURRENT_SOURCE_DIR}/formats_detect_same.cmake)
set_tests_properties(render/cli_plain_formats_detect_same PROPERTIES
  FIXTURES_REQUIRED render_cli_plain_formats LABELS cli)
add_test(NAME render/cli_bad_fits_compression
  COMMAND irtrack render ${paper} --out ${cli_out}/bad --frames 0:1 --format png --fits-compression rice)
set_tests_properties(render/cli_bad_fits_compression PROPERTIES
  FIXTURES_REQUIRED render_cli LABELS cli
  PASS_REGULAR_EXPRESSION "--fits-compression rice: needs --format fits")
add_test(NAME render/cli_bad_format
  COMMAND irtrack render ${paper} --out ${cli_out}/bad --frames 0:1 --format png,tiff)
set_tests_properties(render/cli_bad_format PROPERTIES
  FIXTURES_REQUIRED render_cli LABELS cli
  PASS_REGULAR_EXPRESSION "--format png,tiff: 'tiff' is not a format")

add_test(NAME render/cli_existing_dir
  COMMAND irtrack render ${paper} --out ${cli_out}/paper --frames 0:1)
set_tests_properties(render/cli_existing_dir PROPERTIES
  FIXTURES_REQUIRED render_cli_dataset LABELS cli
  PASS_REGULAR_EXPRESSION "paper: output directory already exists")

add_test(NAME render/cli_bad_psf_sigma
  COMMAND irtrack render ${PROJECT_SOURCE_DIR}/tests/data/render/bad_psf_sigma.yaml
          --out ${cli_out}/bad --frames 0:1)
set_tests_properties(render/cli_bad_psf_sigma PROPERTIES
  FIXTURES_REQUIRED render_cli LABELS cli
  PASS_REGULAR_EXPRESSION "bad_psf_sigma\\.yaml:[0-9]+: render\\.optics\\.psf_sigma_px: must be in \\[0\\.05, 50\\], got 0")

add_test(NAME render/cli_bad_frames
  COMMAND irtrack render ${paper} --out ${cli_out}/bad --frames 3:x)
set_tests_properties(render/cli_bad_frames PROPERTIES
  FIXTURES_REQUIRED render_cli LABELS cli
  PASS_REGULAR_EXPRESSION "--frames 3:x: 'x' is not a frame index")

# The failed runs above left nothing (no bad/, no bad.partial-*).
add_test(NAME render/cli_nothing_half_written
  COMMAND ${CMAKE_COMMAND} -DDIR=${cli_out} -DPATTERN=bad* -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_absent.cmake)
set_tests_properties(render/cli_nothing_half_written PROPERTIES
  FIXTURES_REQUIRED render_cli LABELS cli
  DEPENDS "render/cli_bad_psf_sigma;render/cli_bad_frames;render/cli_bad_fits_compression;render/cli_bad_format")

# FITS vs PNG in Python (astropy; OpenCV's cv2 or a small PNG reader), and
# SExtractor on the FITS frames when `source-extractor` is installed.
find_package(Python3 COMPONENTS Interpreter QUIET)
set(irtrack_astropy_python "")
foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
  if(candidate AND NOT irtrack_astropy_python)
    execute_process(COMMAND ${candidate} -c "import astropy.io.fits, numpy"
                    RESULT_VARIABLE rv OUTPUT_QUIET ERROR_QUIET)
    if(rv EQUAL 0)
      set(irtrack_astropy_python ${candidate})
    endif()
  endif()
endforeach()
if(irtrack_astropy_python)
  add_test(NAME render/check_fits
    COMMAND ${irtrack_astropy_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_fits.py ${cli_out}/paper)
  set_tests_properties(render/check_fits PROPERTIES
    FIXTURES_REQUIRED render_cli_dataset LABELS cli
    PASS_REGULAR_EXPRESSION "check_fits: OK")
  execute_process(COMMAND ${irtrack_astropy_python} -c "import h5py"
                  RESULT_VARIABLE rv_h5py OUTPUT_QUIET ERROR_QUIET)
  if(rv_h5py EQUAL 0)
    add_test(NAME render/check_hdf5
      COMMAND ${irtrack_astropy_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_hdf5.py ${cli_out}/formats)
    set_tests_properties(render/check_hdf5 PROPERTIES
      FIXTURES_REQUIRED render_cli_formats LABELS cli
      PASS_REGULAR_EXPRESSION "check_hdf5: OK")
  else()
    message(STATUS "render/check_hdf5 not registered: no h5py (apt-get install python3-h5py)")
  endif()
else()
  message(STATUS "render/check_fits not registered: no python3 with astropy (apt-get install python3-astropy)")
endif()
