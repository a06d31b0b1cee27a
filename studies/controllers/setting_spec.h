#pragma once

/// @file
/// The setting specs of the controller table (registry.h): what one field of a
/// controller's configuration section holds, its default, what is valid, and whether
/// and within what bounds it is tuned.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/controllers/parameter_space.h"

namespace ampc {

/// What a field of a controller section holds.
enum class SettingKind {
  kNumber,   ///< A finite number.
  kInteger,  ///< A whole number.
  kFlag,     ///< true or false.
  kText,     ///< A word (one of `choices`, when given).
  kNumbers,  ///< A list of numbers (a scalar in a file applies to every entry).
};

/// One field of a controller's configuration section. Make them with the functions
/// below (NumberSetting, ...) and the modifiers, as the built-in rows do.
struct SettingSpec {
  std::string key;                          ///< Key path in the section: "k", "inner.kp".
  SettingKind kind = SettingKind::kNumber;  ///< What it holds.
  std::string doc;                          ///< What it is, with its unit.
  /// The default (the member of its kind).
  ///@{
  double number = 0.0;
  bool flag = false;
  std::string text;
  std::vector<double> numbers;
  ///@}
  // What is valid.
  double min = -std::numeric_limits<double>::infinity();  ///< Numbers: lowest valid.
  double max = std::numeric_limits<double>::infinity();   ///< Numbers: highest valid.
  bool min_exclusive = false;                             ///< min itself is invalid.
  std::vector<std::string> choices;  ///< kText: the valid words (empty: any word).
  bool fixed_length = true;   ///< kNumbers: exactly as many entries as the default.
  bool may_be_empty = false;  ///< kText: the empty word is valid (an unset option).
  /// kText: a file path; a relative one in a configuration file is taken from that
  /// file's folder (made absolute when read).
  bool is_path = false;
  /// Numbers (each entry of a list): tuned within these bounds (none: not tuned).
  std::optional<Parameter> search;

  /// Tuned within [lower, upper] (log: on log|x|).
  SettingSpec& Search(double lower, double upper, bool log_scale = false);
  SettingSpec& Positive();              ///< Valid when > 0.
  SettingSpec& NonNegative();           ///< Valid when ≥ 0.
  SettingSpec& AtLeast(double lowest);  ///< Valid when ≥ lowest.
  SettingSpec& AtMost(double highest);  ///< Valid when ≤ highest (a resource limit).
  SettingSpec& AnyLength();             ///< kNumbers: any non-empty length.
  SettingSpec& MayBeEmpty();            ///< kText: "" is valid (the option is unset).
  SettingSpec& FilePath();              ///< kText: a file path (see is_path).
};

/// A field `key` of each kind with its default `value` and `doc` (what it is, with its
/// unit); TextSetting's `choices` are the valid words (empty: any word).
///@{
SettingSpec NumberSetting(std::string key, double value, std::string doc);
SettingSpec IntegerSetting(std::string key, int value, std::string doc);
SettingSpec FlagSetting(std::string key, bool value, std::string doc);
SettingSpec TextSetting(std::string key, std::string value,
                        std::vector<std::string> choices, std::string doc);
SettingSpec NumbersSetting(std::string key, std::vector<double> value, std::string doc);
///@}

}  // namespace ampc
