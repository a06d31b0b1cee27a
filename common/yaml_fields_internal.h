#pragma once

// Reading YAML fields with errors that name the file and the field (InputError, exit
// status 2): the one set of helpers the study configuration, the sweep file, the plant
// parameters and the LPV model files read with. Private to ampc's modules (not
// installed: ampc's public headers do not include yaml-cpp).

#include <cstdint>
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

/// A list of finite numbers (items named field[i] in errors).
std::vector<double> Numbers(const YAML::Node& node, const std::string& file,
                            const std::string& field);

/// A scalar as text.
std::string Text(const YAML::Node& node, const std::string& file,
                 const std::string& field);

/// parent[key]; InputError(file, field, "missing") when it is absent.
YAML::Node Required(const YAML::Node& parent, const std::string& key,
                    const std::string& file, const std::string& field);

/// A list of [a, b] pairs of numbers.
std::vector<std::pair<double, double>> Pairs(const YAML::Node& node,
                                             const std::string& file,
                                             const std::string& field);

/// A non-empty list of distinct noise seeds at `field`.
std::vector<std::uint64_t> SeedList(const YAML::Node& node, const std::string& file,
                                    const std::string& field);

/// Throws InputError for any key of `map` not in `known` (a typo is not silently
/// ignored).
void RejectUnknownKeys(const YAML::Node& map, const std::vector<std::string>& known,
                       const std::string& file, const std::string& section);

}  // namespace ampc::yaml
