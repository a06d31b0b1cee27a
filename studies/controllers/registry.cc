#include "ampc/studies/controllers/registry.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"

namespace ampc {

// --- The table ----------------------------------------------------------------------

namespace {

// The built-in rows, in the order tables and figures list them.
std::vector<ControllerDefinition> BuiltInControllers() {
  return {PidPidController(),  LqgLqgController(), FblLqgController(),
          AmpcLqgController(), MpcLqgController(), AmpcEstLqgController(),
          NmpcLqgController()};
}

void CheckDefinition(const ControllerDefinition& d) {
  if (d.name.empty()) throw std::invalid_argument("a controller needs a name");
  if (!d.build) throw std::invalid_argument("controller '" + d.name + "' has no factory");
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
  }

  void Add(ControllerDefinition d) {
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
};

Registry& TheRegistry() {
  static Registry registry;
  return registry;
}

}  // namespace

void RegisterController(ControllerDefinition definition) {
  TheRegistry().Add(std::move(definition));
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

ControllerSettings DefaultSettings(std::string_view name) {
  return ControllerSettings(GetController(name, "controller"));
}

// --- Fields -------------------------------------------------------------------------

SettingSpec& SettingSpec::Search(double lower, double upper, bool log_scale) {
  Parameter p;
  p.name = key;
  p.lower = lower;
  p.upper = upper;
  p.log_scale = log_scale;
  p.integer = kind == SettingKind::kInteger;
  search = p;
  return *this;
}

SettingSpec& SettingSpec::Positive() {
  min = 0.0;
  min_exclusive = true;
  return *this;
}

SettingSpec& SettingSpec::NonNegative() { return AtLeast(0.0); }

SettingSpec& SettingSpec::AtLeast(double lowest) {
  min = lowest;
  min_exclusive = false;
  return *this;
}

SettingSpec& SettingSpec::AnyLength() {
  fixed_length = false;
  return *this;
}

SettingSpec& SettingSpec::MayBeEmpty() {
  may_be_empty = true;
  return *this;
}

SettingSpec& SettingSpec::FilePath() {
  is_path = true;
  return *this;
}

SettingSpec NumberSetting(std::string key, double value, std::string doc) {
  SettingSpec s;
  s.key = std::move(key);
  s.kind = SettingKind::kNumber;
  s.number = value;
  s.doc = std::move(doc);
  return s;
}

SettingSpec IntegerSetting(std::string key, int value, std::string doc) {
  SettingSpec s = NumberSetting(std::move(key), value, std::move(doc));
  s.kind = SettingKind::kInteger;
  return s;
}

SettingSpec FlagSetting(std::string key, bool value, std::string doc) {
  SettingSpec s;
  s.key = std::move(key);
  s.kind = SettingKind::kFlag;
  s.flag = value;
  s.doc = std::move(doc);
  return s;
}

SettingSpec TextSetting(std::string key, std::string value,
                        std::vector<std::string> choices, std::string doc) {
  SettingSpec s;
  s.key = std::move(key);
  s.kind = SettingKind::kText;
  s.text = std::move(value);
  s.choices = std::move(choices);
  s.doc = std::move(doc);
  return s;
}

SettingSpec NumbersSetting(std::string key, std::vector<double> value, std::string doc) {
  SettingSpec s;
  s.key = std::move(key);
  s.kind = SettingKind::kNumbers;
  s.numbers = std::move(value);
  s.doc = std::move(doc);
  return s;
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

// --- Values -------------------------------------------------------------------------

namespace {

const char* KindName(SettingKind kind) {
  switch (kind) {
    case SettingKind::kNumber:
      return "a number";
    case SettingKind::kInteger:
      return "an integer";
    case SettingKind::kFlag:
      return "true or false";
    case SettingKind::kText:
      return "a word";
    case SettingKind::kNumbers:
      return "a list of numbers";
  }
  return "a value";
}

void CheckNumber(const SettingSpec& f, const std::string& key, double v) {
  if (!std::isfinite(v)) throw InputError("", key, "must be a finite number");
  if (f.kind == SettingKind::kInteger && v != std::round(v)) {
    throw InputError("", key, "must be an integer");
  }
  const auto text = [](double x) {
    std::string s = std::to_string(x);
    while (s.size() > 1 && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  if (f.min_exclusive ? !(v > f.min) : !(v >= f.min)) {
    throw InputError(
        "", key,
        std::string("must be ") + (f.min_exclusive ? "> " : ">= ") + text(f.min));
  }
  if (!(v <= f.max)) throw InputError("", key, "must be <= " + text(f.max));
}

}  // namespace

ControllerSettings::ControllerSettings(
    std::shared_ptr<const ControllerDefinition> definition)
    : definition_(std::move(definition)) {
  if (!definition_) throw std::invalid_argument("ControllerSettings: no definition");
  values_.reserve(definition_->settings.size());
  for (const SettingSpec& f : definition_->settings) {
    values_.push_back(Value{f.number, f.flag, f.text, f.numbers});
  }
}

std::size_t ControllerSettings::Index(std::string_view key) const {
  const auto& fields = definition_->settings;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].key == key) return i;
  }
  throw InputError("", std::string(key),
                   "is not a setting of controller '" + definition_->name + "'");
}

std::size_t ControllerSettings::Index(std::string_view key, SettingKind kind) const {
  const std::size_t i = Index(key);
  const SettingKind k = definition_->settings[i].kind;
  const bool numeric = (k == SettingKind::kNumber || k == SettingKind::kInteger) &&
                       (kind == SettingKind::kNumber || kind == SettingKind::kInteger);
  if (k != kind && !numeric) {
    throw InputError("", std::string(key), std::string("holds ") + KindName(k));
  }
  return i;
}

const SettingSpec& ControllerSettings::Spec(std::string_view key) const {
  return definition_->settings[Index(key)];
}

double ControllerSettings::Number(std::string_view key) const {
  return values_[Index(key, SettingKind::kNumber)].number;
}

int ControllerSettings::Integer(std::string_view key) const {
  return static_cast<int>(values_[Index(key, SettingKind::kInteger)].number);
}

bool ControllerSettings::Flag(std::string_view key) const {
  return values_[Index(key, SettingKind::kFlag)].flag;
}

const std::string& ControllerSettings::Text(std::string_view key) const {
  return values_[Index(key, SettingKind::kText)].text;
}

const std::vector<double>& ControllerSettings::Numbers(std::string_view key) const {
  return values_[Index(key, SettingKind::kNumbers)].numbers;
}

Eigen::VectorXd ControllerSettings::Vector(std::string_view key) const {
  const std::vector<double>& v = Numbers(key);
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

void ControllerSettings::SetNumber(std::string_view key, double value) {
  const std::size_t i = Index(key, SettingKind::kNumber);
  CheckNumber(definition_->settings[i], std::string(key), value);
  values_[i].number = value;
}

void ControllerSettings::SetFlag(std::string_view key, bool value) {
  values_[Index(key, SettingKind::kFlag)].flag = value;
}

void ControllerSettings::SetText(std::string_view key, const std::string& value) {
  const std::size_t i = Index(key, SettingKind::kText);
  const SettingSpec& f = definition_->settings[i];
  if (value.empty() && !f.may_be_empty) {
    throw InputError("", std::string(key), "must not be empty");
  }
  if (!value.empty() && !f.choices.empty() &&
      std::find(f.choices.begin(), f.choices.end(), value) == f.choices.end()) {
    std::string list;
    for (const std::string& c : f.choices) list += (list.empty() ? "" : ", ") + c;
    throw InputError("", std::string(key),
                     "'" + value + "' is not one of the choices (" + list + ")");
  }
  values_[i].text = value;
}

void ControllerSettings::SetNumbers(std::string_view key,
                                    const std::vector<double>& value) {
  const std::size_t i = Index(key, SettingKind::kNumbers);
  const SettingSpec& f = definition_->settings[i];
  std::vector<double> v = value;
  if (f.fixed_length && v.size() == 1 && f.numbers.size() > 1) {
    v.assign(f.numbers.size(), value.front());  // one value for every entry
  }
  if (v.empty()) throw InputError("", std::string(key), "must not be empty");
  if (f.fixed_length && v.size() != f.numbers.size()) {
    throw InputError(
        "", std::string(key),
        "expected " + std::to_string(f.numbers.size()) + " numbers (or one)");
  }
  for (double x : v) CheckNumber(f, std::string(key), x);
  values_[i].numbers = std::move(v);
}

std::vector<std::string> ControllerSettings::ParameterOrder(
    const std::vector<std::string>& names) const {
  const ParameterSpace all = definition_->parameter_space();
  std::vector<std::string> order = names;
  if (order.empty()) {
    for (const Parameter& p : all.parameters()) order.push_back(p.name);
  }
  for (const std::string& n : order) {
    if (!all.IndexOf(n)) {
      throw InputError("", n,
                       "is not a tunable parameter of controller '" + name() + "'");
    }
  }
  return order;
}

std::pair<std::size_t, int> ControllerSettings::Locate(
    const std::string& parameter) const {
  const auto& fields = definition_->settings;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (fields[i].key == parameter) return {i, -1};
  }
  // "key.i": entry i of a list.
  const auto dot = parameter.rfind('.');
  const std::string key = parameter.substr(0, dot);
  return {Index(key, SettingKind::kNumbers), std::stoi(parameter.substr(dot + 1))};
}

Eigen::VectorXd ControllerSettings::Parameters(
    const std::vector<std::string>& names) const {
  const std::vector<std::string> order = ParameterOrder(names);
  Eigen::VectorXd v(static_cast<Eigen::Index>(order.size()));
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto [i, entry] = Locate(order[k]);
    v(static_cast<Eigen::Index>(k)) =
        entry < 0 ? values_[i].number
                  : values_[i].numbers[static_cast<std::size_t>(entry)];
  }
  return v;
}

void ControllerSettings::SetParameters(const std::vector<std::string>& names,
                                       const Eigen::VectorXd& values) {
  const std::vector<std::string> order = ParameterOrder(names);
  if (values.size() != static_cast<Eigen::Index>(order.size())) {
    throw InputError("", "parameters",
                     "expected " + std::to_string(order.size()) + " values, got " +
                         std::to_string(values.size()));
  }
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto [i, entry] = Locate(order[k]);
    const SettingSpec& f = definition_->settings[i];
    double x = values(static_cast<Eigen::Index>(k));
    if (f.kind == SettingKind::kInteger) x = std::round(x);
    if (entry < 0) {
      SetNumber(f.key, x);
    } else {
      std::vector<double> list = values_[i].numbers;
      list[static_cast<std::size_t>(entry)] = x;
      SetNumbers(f.key, list);
    }
  }
}

void ControllerSettings::Validate() const {
  if (definition_->validate) definition_->validate(*this);
}

std::unique_ptr<CascadeController> ControllerSettings::Build(
    const ControllerContext& context) const {
  Validate();
  try {
    return definition_->build(*this, context);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw DesignError(definition_->name, e.what(), ParametersText());
  }
}

std::string ControllerSettings::ParametersText() const {
  const ParameterSpace space = definition_->parameter_space();
  if (space.size() == 0) return "none tunable";
  const Eigen::VectorXd v = Parameters();
  std::string s;
  for (std::size_t i = 0; i < space.size(); ++i) {
    s += (i ? ", " : "") + space.parameters()[i].name + " = " +
         NumberText(v(static_cast<Eigen::Index>(i)));
  }
  return s;
}

bool ControllerSettings::operator==(const ControllerSettings& other) const {
  return definition_->name == other.definition_->name && values_ == other.values_;
}

}  // namespace ampc
