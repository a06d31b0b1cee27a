#pragma once

// Key paths into a study's YAML ("plant.mass", "scenario.events.0.at": map keys and
// list indices joined by '.') and the grid helpers that the robot's sweep and the any
// plant sweep share. Private to the studies module (not installed).

#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "ampc/studies/sweeps/sweep.h"

namespace ampc::sweep_internal {

/// How SetAt treats a map key that the path names but the YAML lacks.
enum class MissingKeys { kRefuse, kAdd };

/// The segments of `key` split at '.'.
std::vector<std::string> SplitKey(const std::string& key);

/// The list index that `segment` spells (at most six digits), or nullopt.
std::optional<std::size_t> IndexOf(const std::string& segment);

/// Sets the node at `key` of `root` to `value`; false when a list index is out of range,
/// the path runs through a scalar, or (with MissingKeys::kRefuse) a map key is missing.
bool SetAt(YAML::Node root, const std::string& key, const YAML::Node& value,
           MissingKeys missing = MissingKeys::kRefuse);

/// A scalar's text, any other node in YAML flow style.
std::string FlowText(const YAML::Node& node);

/// The (key, value) pairs of grid cell `cell` (the last axis varies fastest).
std::vector<std::pair<std::string, std::string>> CellValues(
    const std::vector<SweepAxis>& grid, std::size_t cell);

/// The values of grid axis `field` as flow text; InputError when `values` is not a
/// non-empty list or lists a value twice.
std::vector<std::string> AxisValues(const YAML::Node& values, const std::string& file,
                                    const std::string& field);

}  // namespace ampc::sweep_internal
