# SPDX-License-Identifier: MIT
# The Python package irtrack: the extension module irtrack._irtrack
# (pybind11) and the pure-Python layer python/irtrack/. In the build tree
# it is build/python/irtrack, so PYTHONPATH=build/python finds it;
# `cmake --install` puts it in the interpreter's platlib.
pybind11_add_module(_irtrack
  src/module.cc
  src/convert.cc
  src/bind_scenario.cc
  src/bind_detect.cc
  src/bind_estimate.cc)
target_link_libraries(_irtrack PRIVATE irtrack_apps irtrack_estimate irtrack_detect irtrack_render irtrack_sim
                                       irtrack_core)
target_include_directories(_irtrack PRIVATE ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/generated)
target_compile_options(_irtrack PRIVATE ${IRTRACK_WARNINGS})
set_target_properties(_irtrack PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/irtrack)

set(irtrack_python_sources irtrack/__init__.py irtrack/_dataset.py irtrack/_irtrack.pyi irtrack/py.typed)
foreach(source ${irtrack_python_sources})
  configure_file(${source} ${CMAKE_CURRENT_BINARY_DIR}/${source} COPYONLY)
endforeach()

install(TARGETS _irtrack LIBRARY DESTINATION ${IRTRACK_PYTHON_INSTALL_DIR}/irtrack COMPONENT python)
foreach(source ${irtrack_python_sources})
  install(FILES ${source} DESTINATION ${IRTRACK_PYTHON_INSTALL_DIR}/irtrack COMPONENT python)
endforeach()
