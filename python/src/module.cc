// SPDX-License-Identifier: MIT
// irtrack._irtrack: the C++ stages for Python (docs/python.md). The package
// python/irtrack/__init__.py builds the user's API on it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstring>
#include <stdexcept>

#include "core/config_reader.h"
#include "core/error.h"
#include "core/version.h"
#include "python/src/convert.h"
#include "python/src/handles.h"

namespace py = pybind11;

namespace {

// A new exception class irtrack.<name> deriving from `bases` (a tuple).
PyObject* NewException(py::module_& m, const char* name, const py::tuple& bases, const char* doc) {
  const std::string qualified = std::string("irtrack.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), nullptr);
  if (type == nullptr) throw py::error_already_set();
  m.attr(name) = py::reinterpret_borrow<py::object>(type);
  return type;
}

}  // namespace

PYBIND11_MODULE(_irtrack, m) {
  m.doc() = "irtrack's C++ stages (use the package irtrack)";
  m.attr("__version__") = irtrack::kVersion;
  // The C++ errors as Python exceptions; each message names the file, the
  // line and the key path (a ConfigError) or the file (an InputError).
  static PyObject* error = NewException(m, "Error", py::make_tuple(py::handle(PyExc_Exception)),
                                        "Any error irtrack raises.");
  static PyObject* scenario_error =
      NewException(m, "ScenarioError", py::make_tuple(py::handle(error), py::handle(PyExc_ValueError)),
                   "A bad value in a scenario or option: the message names the key path.");
  static PyObject* input_error =
      NewException(m, "InputError", py::make_tuple(py::handle(error), py::handle(PyExc_ValueError)),
                   "A missing, unreadable or corrupt input file: the message names it.");
  static PyObject* runtime_failure =
      NewException(m, "RuntimeFailure", py::make_tuple(py::handle(error), py::handle(PyExc_RuntimeError)),
                   "A stage could not finish (e.g. the vehicle never lands).");
  py::register_exception_translator([](std::exception_ptr p) {
    // A message may quote bytes of a file that are not UTF-8: they are kept
    // as \x.. escapes (PyErr_SetString would lose the whole message).
    const auto raise = [](PyObject* type, const char* what) {
      PyObject* message = PyUnicode_DecodeUTF8(what, static_cast<Py_ssize_t>(std::strlen(what)), "backslashreplace");
      PyErr_SetObject(type, message);
      Py_XDECREF(message);
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const irtrack::ConfigError& e) {
      raise(scenario_error, e.what());
    } catch (const irtrack::InputError& e) {
      raise(input_error, e.what());
    } catch (const irtrack::RuntimeFailure& e) {
      raise(runtime_failure, e.what());
    } catch (const irtrack::Error& e) {
      raise(error, e.what());
    } catch (const std::logic_error& e) {
      // An internal check (IRTRACK_CHECK) that a caller's input reached.
      raise(error, e.what());
    }
  });
  irtrack::python::RegisterDtypes();
  // The dtypes of detection and track arrays (detections.csv's and
  // tracks.csv's columns), for arrays users build themselves.
  m.attr("DETECTIONS_DTYPE") = py::dtype::of<irtrack::python::DetectionRow>();
  m.attr("TRACKS_DTYPE") = py::dtype::of<irtrack::python::TrackRow>();
  m.def(
      "_load_yaml",
      [](const std::string& path) {
        // Through ConfigReader: a missing or malformed file names itself.
        return irtrack::python::ToPython(irtrack::ConfigReader::FromFile(path).node());
      },
      py::arg("path"), "A YAML file as dicts and lists (irtrack's files, e.g. estimate.yaml).");
  irtrack::python::BindScenario(m);
  irtrack::python::BindDetect(m);
  irtrack::python::BindEstimate(m);
}
