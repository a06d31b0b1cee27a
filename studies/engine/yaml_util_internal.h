#pragma once

// Helpers for reading YAML configuration with errors that name the file and the field
// (InputError, exit status 2). Private to the studies module.

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "ampc/common/input_error.h"

namespace ampc::yaml {

/// Loads a YAML file; InputError when it cannot be read or parsed.
YAML::Node LoadFile(const std::string& path);

/// Parses YAML text; InputError naming `origin` when it is not valid YAML.
YAML::Node LoadText(const std::string& text, const std::string& origin);

/// Reads node as T; InputError(file, field, "expected ...") when it is not convertible.
template <typename T>
T As(const YAML::Node& node, const std::string& file, const std::string& field,
     const char* expected) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(file, field, std::string("expected ") + expected);
  }
}

/// A finite number.
double Number(const YAML::Node& node, const std::string& file, const std::string& field);

/// A list of [a, b] pairs of numbers.
std::vector<std::pair<double, double>> Pairs(const YAML::Node& node,
                                             const std::string& file,
                                             const std::string& field);

/// Throws InputError for any key of `map` not in `known` (a typo is not silently
/// ignored).
void RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known,
                       const std::string& file, const std::string& section);

}  // namespace ampc::yaml
