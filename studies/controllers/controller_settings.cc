#include "ampc/studies/controllers/controller_settings.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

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

const std::string& ControllerSettings::name() const { return definition_->name; }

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
  if (v.size() > kMaxSettingListLength) {
    throw InputError("", std::string(key),
                     "has " + std::to_string(v.size()) + " numbers: at most " +
                         std::to_string(kMaxSettingListLength) + " (the list limit)");
  }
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
  RequireCascadeController(*definition_, "", "controller " + definition_->name);
  try {
    return definition_->build(*this, context);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw DesignError(definition_->name, e.what(), ParametersText());
  }
}

std::unique_ptr<SystemController> ControllerSettings::BuildSystem(
    const SystemContext& context) const {
  Validate();
  if (!definition_->build_system) {
    throw InputError("", "controller " + definition_->name,
                     "runs on the robot's cascade loop only (it has no controller for "
                     "other plants)");
  }
  try {
    return definition_->build_system(*this, context);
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
