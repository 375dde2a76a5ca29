# SPDX-License-Identifier: MIT
# cmake -DIRTRACK=... -DDATASET=DIR -P formats_detect_same.cmake
# Runs `irtrack detect DIR --format F` for png, fits and hdf5 on a dataset
# holding all three and checks that each camera's detections.csv and
# tracks.csv are the same bytes for every format (issue 24).
foreach(format png fits hdf5)
  execute_process(COMMAND ${IRTRACK} detect ${DATASET} --format ${format} --quiet
                  RESULT_VARIABLE rv OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rv EQUAL 0)
    message(FATAL_ERROR "irtrack detect --format ${format} failed (${rv}): ${out}${err}")
  endif()
  foreach(camera sat1 sat2)
    foreach(file detections.csv tracks.csv)
      file(READ ${DATASET}/${camera}/${file} text)
      set(${format}_${camera}_${file} "${text}")
    endforeach()
  endforeach()
endforeach()
foreach(camera sat1 sat2)
  foreach(file detections.csv tracks.csv)
    string(LENGTH "${png_${camera}_${file}}" n)
    if(n LESS 100)
      message(FATAL_ERROR "${camera}/${file}: nearly empty (${n} bytes): nothing compared")
    endif()
    foreach(format fits hdf5)
      if(NOT "${png_${camera}_${file}}" STREQUAL "${${format}_${camera}_${file}}")
        message(FATAL_ERROR "${camera}/${file}: --format ${format} differs from --format png")
      endif()
    endforeach()
  endforeach()
endforeach()
message(STATUS "formats_detect_same: OK")
