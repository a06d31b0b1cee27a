// ampc.export: a study's controller as dependency-free C99 (docs/export.md).

#include <filesystem>
#include <string>
#include <vector>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "ampc/studies/export/export_controller.h"
#include "bindings_internal.h"

namespace ampc::python {

void BindExport(py::module_& m) {
  m.def(
      "export",
      [](const StudyConfig& config, const std::string& controller,
         const std::filesystem::path& out, const std::string& precision) {
        const CPrecision p = ParseCPrecision(precision, "precision");
        py::gil_scoped_release release;
        return ExportController(config, controller, p, out);
      },
      py::arg("config"), py::arg("controller"), py::arg("out"),
      py::arg("precision") = "double",
      "Writes controller `controller` of the StudyConfig `config` (its section, tuned "
      "values included) as C99 sources to the folder `out`, whole or not at all, as "
      "`ampc export` does; `precision` is 'double' or 'float'. Returns the file names; "
      "ValueError for a controller that cannot be exported.");
}

}  // namespace ampc::python
