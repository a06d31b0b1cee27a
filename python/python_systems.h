#pragma once

// Plants and controllers written in Python, as rows of the toolkit's tables (not
// installed): PythonPlant is a Plant whose dynamics, outputs, equilibrium and failure
// call a Python object under the GIL (Jacobians by central finite differences), and
// PythonController a SystemController calling an object's reset() and step(). Every
// call checks what Python returns (shape, finiteness) and turns a wrong value or a
// Python exception into a PythonCallError naming the plant or controller and the call.

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/pybind11.h>

#include "ampc/models/plants/plant.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc::python {

namespace py = pybind11;

/// A Python plant or controller returned a wrong value (`value_error`: a ValueError in
/// Python) or raised (a RuntimeError); the message names the row and the call.
class PythonCallError : public std::runtime_error {
 public:
  /// `message` as Python shows it; `value_error` chooses ValueError over RuntimeError.
  PythonCallError(const std::string& message, bool value_error)
      : std::runtime_error(message), value_error_(value_error) {}
  /// Whether Python sees a ValueError (else a RuntimeError).
  bool value_error() const { return value_error_; }

 private:
  bool value_error_;
};

/// The first PythonCallError since ClearPythonCallErrors (any thread): the engine may
/// record a run that threw as data; run_study raises it in Python instead.
///@{
void ClearPythonCallErrors();
std::optional<PythonCallError> FirstPythonCallError();
///@}

/// A Python object kept alive by C++ (a table row outlives any Python frame): released
/// under the GIL, and never after the interpreter has finalized (then leaked).
using PyHandle = std::shared_ptr<py::object>;
/// Holds `object` (the caller holds the GIL).
PyHandle HoldPython(py::object object);

/// A plant row from a Python object (see docs/python.md, "Plants and controllers in
/// Python"). @throws PythonCallError (a ValueError) for missing or malformed attributes.
std::shared_ptr<const Plant> MakePythonPlant(const std::string& name,
                                             const py::object& object);

/// A Python controller row's factory: builds `factory(plant_name, settings)` for a
/// context. `settings` is the dict handed over (the row's fields and "context").
std::unique_ptr<SystemController> MakePythonController(const std::string& name,
                                                       const PyHandle& factory,
                                                       const SystemContext& context,
                                                       py::dict settings);

}  // namespace ampc::python
