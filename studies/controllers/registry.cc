#include "ampc/studies/controllers/registry.h"

#include <mutex>
#include <stdexcept>
#include <utility>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_system_adapter.h"

namespace ampc {

// --- The table ----------------------------------------------------------------------

namespace {

// The built-in rows, in the order tables and figures list them.
std::vector<ControllerDefinition> BuiltInControllers() {
  return {PidPidController(),      LqgLqgController(),      FblLqgController(),
          AmpcLqgController(),     MpcLqgController(),      AmpcEstLqgController(),
          NmpcLqgController(),     GenericLqgController(),  GenericMpcController(),
          GenericAmpcController(), GenericNmpcController(), GenericPidController()};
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

class Registry {
 public:
  Registry() {
    for (ControllerDefinition& d : BuiltInControllers()) Add(std::move(d));
    builtin_count_ = rows_.size();
  }

  void Replace(ControllerDefinition d) {
    CheckDefinition(d);
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      if (rows_[i]->name != d.name) continue;
      if (i < builtin_count_) {
        throw std::invalid_argument("controller '" + d.name +
                                    "' is built in and cannot be replaced");
      }
      rows_[i] = std::make_shared<const ControllerDefinition>(std::move(d));
      return;
    }
    rows_.push_back(std::make_shared<const ControllerDefinition>(std::move(d)));
  }

  void Add(ControllerDefinition d) {
    // A cascade runs on the plant row robot through the any-plant interface too.
    if (d.build && !d.build_system) d.build_system = BuildCascadeOnRobot;
    CheckDefinition(d);
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& row : rows_) {
      if (row->name == d.name) {
        throw std::invalid_argument("controller '" + d.name + "' is already registered");
      }
    }
    rows_.push_back(std::make_shared<const ControllerDefinition>(std::move(d)));
  }

  std::shared_ptr<const ControllerDefinition> Find(std::string_view name) const {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& row : rows_) {
      if (row->name == name) return row;
    }
    return nullptr;
  }

  std::vector<std::string> Names() const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<std::string> names;
    for (const auto& row : rows_) names.push_back(row->name);
    return names;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const ControllerDefinition>> rows_;
  std::size_t builtin_count_ = 0;
};

Registry& TheRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

void RegisterController(ControllerDefinition definition) {
  TheRegistry().Add(std::move(definition));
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
  std::string known;
  for (const std::string& n : RegisteredControllers())
    known += (known.empty() ? "" : ", ") + n;
  throw InputError(
      "", field, "unknown controller '" + std::string(name) + "' (known: " + known + ")");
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
