#include "ampc/studies/controllers/registry.h"

#include <stdexcept>
#include <utility>

#include "ampc/common/input_error.h"
#include "ampc/common/name_table.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_system_adapter.h"

namespace ampc {

// --- The table ----------------------------------------------------------------------

namespace {

// The built-in rows, in the order tables and figures list them.
std::vector<ControllerDefinition> BuiltInControllers() {
  std::vector<ControllerDefinition> rows = {
      PidPidController(),      LqgLqgController(),      FblLqgController(),
      AmpcLqgController(),     MpcLqgController(),      AmpcEstLqgController(),
      NmpcLqgController(),     GenericLqgController(),  GenericMpcController(),
      GenericAmpcController(), GenericNmpcController(), GenericPidController()};
  rows.push_back(ExportedCascadeController());  // runs an `ampc export` folder
  return rows;
}

void CheckDefinition(const ControllerDefinition& d) {
  if (d.name.empty()) throw std::invalid_argument("a controller needs a name");
  if (!d.build && !d.build_system) {
    throw std::invalid_argument("controller '" + d.name + "' has no factory");
  }
  for (std::size_t i = 0; i < d.settings.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (d.settings[i].key == d.settings[j].key) {
        throw std::invalid_argument("controller '" + d.name + "': field '" +
                                    d.settings[i].key + "' is listed twice");
      }
    }
  }
  (void)d.parameter_space();  // bounds hold the defaults
  // Every default is a valid value: setting it again must pass the checks.
  auto shared = std::make_shared<const ControllerDefinition>(d);
  ControllerSettings s(shared);
  try {
    for (const SettingSpec& f : d.settings) {
      switch (f.kind) {
        case SettingKind::kNumber:
        case SettingKind::kInteger:
          s.SetNumber(f.key, f.number);
          break;
        case SettingKind::kFlag:
          s.SetFlag(f.key, f.flag);
          break;
        case SettingKind::kText:
          s.SetText(f.key, f.text);
          break;
        case SettingKind::kNumbers:
          s.SetNumbers(f.key, f.numbers);
          break;
      }
    }
    s.Validate();
  } catch (const InputError& e) {
    throw std::invalid_argument("controller '" + d.name + "': default " + e.what());
  }
}

// A cascade runs on the plant row robot through the any-plant interface too.
ControllerDefinition WithSystemForm(ControllerDefinition d) {
  if (d.build && !d.build_system) d.build_system = BuildCascadeOnRobot;
  return d;
}

using Registry = NameTable<ControllerDefinition>;

Registry& TheRegistry() {
  static Registry registry("controller", CheckDefinition, [] {
    std::vector<ControllerDefinition> rows;
    for (ControllerDefinition& d : BuiltInControllers()) {
      rows.push_back(WithSystemForm(std::move(d)));
    }
    return rows;
  }());
  return registry;
}

}  // namespace

void RegisterController(ControllerDefinition definition) {
  TheRegistry().Add(WithSystemForm(std::move(definition)));
}

void ReplaceController(ControllerDefinition definition) {
  TheRegistry().Replace(std::move(definition));
}

std::shared_ptr<const ControllerDefinition> FindController(std::string_view name) {
  return TheRegistry().Find(name);
}

std::shared_ptr<const ControllerDefinition> GetController(std::string_view name,
                                                          const std::string& field) {
  if (auto d = FindController(name)) return d;
  throw InputError("", field,
                   UnknownNameText("controller", std::string(name),
                                   RegisteredControllers(), /*suggest=*/false));
}

std::vector<std::string> RegisteredControllers() { return TheRegistry().Names(); }

std::string ControllerLabel(std::string_view name) {
  const auto d = FindController(name);
  return d ? d->label : std::string(name);
}

void RequireCascadeController(const ControllerDefinition& definition,
                              const std::string& file, const std::string& field) {
  if (definition.build) return;
  throw InputError(file, field,
                   "controller '" + definition.name +
                       "' runs on the plants of the plant table only (ampc study run "
                       "with a plant: section), not on the robot's cascade loop");
}

ControllerSettings DefaultSettings(std::string_view name) {
  return ControllerSettings(GetController(name, "controller"));
}

ParameterSpace ControllerDefinition::parameter_space() const {
  std::vector<Parameter> parameters;
  for (const SettingSpec& f : settings) {
    if (!f.search) continue;
    if (f.kind == SettingKind::kNumbers) {
      for (std::size_t i = 0; i < f.numbers.size(); ++i) {
        Parameter p = *f.search;
        p.name = f.key + "." + std::to_string(i);
        p.default_value = f.numbers[i];
        parameters.push_back(p);
      }
    } else {
      Parameter p = *f.search;
      p.name = f.key;
      p.default_value = f.number;
      parameters.push_back(p);
    }
  }
  try {
    return ParameterSpace(std::move(parameters));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("controller '" + name + "': " + e.what());
  }
}

}  // namespace ampc
