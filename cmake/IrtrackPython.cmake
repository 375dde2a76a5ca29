# SPDX-License-Identifier: MIT
# irtrack_find_python(out_var): sets out_var ON when a Python 3 interpreter
# that imports NumPy is found together with its headers and pybind11, and
# then sets IRTRACK_PYTHON_EXECUTABLE (the interpreter the tests run) and
# IRTRACK_PYTHON_SITEARCH (the interpreter's own platlib, which it searches
# without PYTHONPATH: the default of IRTRACK_PYTHON_INSTALL_DIR, where
# `cmake --install` puts the package).
# A macro: pybind11's and FindPython's variables stay in the caller's scope.
macro(irtrack_find_python out_var)
  set(${out_var} OFF)
  find_program(irtrack_path_python3 python3)
  set(irtrack_py_chosen "")
  foreach(irtrack_py_candidate ${Python3_EXECUTABLE} /usr/bin/python3 ${irtrack_path_python3})
    if(irtrack_py_candidate AND NOT irtrack_py_chosen AND EXISTS ${irtrack_py_candidate})
      execute_process(COMMAND ${irtrack_py_candidate} -c
                        "import numpy, sysconfig; print(sysconfig.get_paths()['include'])"
                      RESULT_VARIABLE irtrack_py_rv OUTPUT_VARIABLE irtrack_py_include
                      OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      if(irtrack_py_rv EQUAL 0 AND EXISTS ${irtrack_py_include}/Python.h)
        set(irtrack_py_chosen ${irtrack_py_candidate})
      endif()
    endif()
  endforeach()
  if(NOT irtrack_py_chosen)
    message(STATUS "Python package not built: no python3 with NumPy and its headers "
                   "(apt-get install python3-dev python3-numpy)")
  else()
    set(Python_EXECUTABLE ${irtrack_py_chosen})
    find_package(Python COMPONENTS Interpreter Development.Module QUIET)
    set(PYBIND11_FINDPYTHON ON)
    if(Python_FOUND)
      find_package(pybind11 2.6 CONFIG QUIET)
    endif()
    if(NOT Python_FOUND)
      message(STATUS "Python package not built: no Python development module for ${irtrack_py_chosen}")
    elseif(NOT pybind11_FOUND)
      message(STATUS "Python package not built: no pybind11 (apt-get install pybind11-dev)")
    else()
      execute_process(COMMAND ${irtrack_py_chosen} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                      OUTPUT_VARIABLE IRTRACK_PYTHON_SITEARCH OUTPUT_STRIP_TRAILING_WHITESPACE)
      set(IRTRACK_PYTHON_EXECUTABLE ${irtrack_py_chosen})
      set(IRTRACK_PYTHON_INSTALL_DIR ${IRTRACK_PYTHON_SITEARCH} CACHE PATH
          "Where cmake --install puts the Python package irtrack (default: the interpreter's platlib)")
      message(STATUS "Python package: ${irtrack_py_chosen} (pybind11 ${pybind11_VERSION}), "
                     "installs to ${IRTRACK_PYTHON_SITEARCH}")
      set(${out_var} ON)
    endif()
  endif()
endmacro()
