# SPDX-License-Identifier: MIT
# The Python package's pytest suite, one CTest per file (label python): each
# compares the package with the CLI's own outputs (conftest.py).
execute_process(COMMAND ${IRTRACK_PYTHON_EXECUTABLE} -c "import pytest"
                RESULT_VARIABLE irtrack_pytest_rv OUTPUT_QUIET ERROR_QUIET)
if(NOT irtrack_pytest_rv EQUAL 0)
  message(STATUS "Python tests not registered: no pytest for ${IRTRACK_PYTHON_EXECUTABLE} "
                 "(apt-get install python3-pytest)")
  return()
endif()
foreach(name scenario render detect estimate dataset fits_wcs robustness real_data)
  add_test(NAME python/${name}
    COMMAND ${IRTRACK_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(python/${name} PROPERTIES
    LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR};IRTRACK_CLI=$<TARGET_FILE:irtrack>;IRTRACK_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
endforeach()
# The GIL test times two threads against one: alone on the machine.
set_tests_properties(python/detect PROPERTIES RUN_SERIAL TRUE)
# The quick start of docs/python.md runs as written.
add_test(NAME python/quickstart
  COMMAND ${IRTRACK_PYTHON_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/quickstart.py)
set_tests_properties(python/quickstart PROPERTIES
  LABELS python
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1"
  PASS_REGULAR_EXPRESSION "[0-9]+ frames with the target detected")
# `cmake --install` puts a package that imports from where it lands.
add_test(NAME python/install
  COMMAND sh -c "rm -rf \"$0\" && DESTDIR=\"$0\" \"$1\" --install \"$2\" --component python >/dev/null && cd / && PYTHONPATH=\"$0$3\" \"$4\" -c 'import irtrack; print(\"installed\", irtrack.__version__, irtrack.__file__)'"
          ${CMAKE_CURRENT_BINARY_DIR}/install_root ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
          ${IRTRACK_PYTHON_INSTALL_DIR} ${IRTRACK_PYTHON_EXECUTABLE})
set_tests_properties(python/install PROPERTIES
  LABELS python
  PASS_REGULAR_EXPRESSION "installed [0-9.]+ .*/install_root/.*/irtrack/__init__.py")
