#include "ampc/studies/engine/controller_list_internal.h"

#include <algorithm>

#include "ampc/common/input_error.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

std::vector<std::string> ParseControllerList(const YAML::Node& list,
                                             const std::string& file,
                                             bool cascades_only) {
  if (!list.IsSequence() || list.size() == 0) {
    throw InputError(file, "controllers",
                     "expected a non-empty list of controller names");
  }
  std::vector<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string field = "controllers[" + std::to_string(i) + "]";
    const std::string name =
        yaml::As<std::string>(list[i], file, field, "a controller name");
    try {
      const auto row = GetController(name, field);
      if (cascades_only) RequireCascadeController(*row, file, field);
    } catch (const InputError& e) {
      throw InputError(file, e.field(), e.problem());
    }
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw InputError(file, "controllers", "controller '" + name + "' is listed twice");
    }
    names.push_back(name);
  }
  return names;
}

}  // namespace ampc
