#include "ampc/studies/controllers/setting_spec.h"

#include <utility>

namespace ampc {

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

SettingSpec& SettingSpec::AtMost(double highest) {
  max = highest;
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

}  // namespace ampc
